#include "stereo_terrain_mapping/core/fusion/depth_pyramid.h"

#include "src/core/fusion/fusion_kernels.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/bilateral_filter.h"

namespace stm {

namespace {
const float kNaN = std::numeric_limits<float>::quiet_NaN();

inline bool isValidVertex(const cv::Vec3f& v) { return !std::isnan(v[0]); }

// body(y) for rows 0..rows-1 on all cores (OpenCV's pool). The pyramid's passes are each 0.1-0.4 ms of
// memory-bound work a 640x480 frame; together on one core they were a third of the preprocessing.
template <typename Body>
void parallelRows(int rows, const Body& body) {
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) body(y);
  });
}

// The difference along one image axis at c: central (next - previous) where both neighbours are within the
// edge length and neither is more than twice as far as the other, else one-sided towards the nearer one
// (across a depth edge, the neighbour on c's own surface); false when neither qualifies.
//
// Why central: the forward difference (KinFu's) is the normal half a pixel right of and below c. Along a
// stair's edge that put the tread's normal on the riser's pixels on one side only, a bias that moved ICP
// steadily sideways: the synthetic stairs drifted 2.7 mm in 60 frames (0.5 mm central), and 6.1 mm with
// the model ray cast at half resolution, where the half pixel is twice as long (0.6 mm central).
bool axisDifference(const cv::Vec3f& prev, const cv::Vec3f& c, const cv::Vec3f& next, float max_edge_sq,
                    cv::Vec3f* d) {
  const cv::Vec3f back = c - prev, ahead = next - c;
  const float b2 = isValidVertex(prev) ? back.dot(back) : std::numeric_limits<float>::infinity();
  const float a2 = isValidVertex(next) ? ahead.dot(ahead) : std::numeric_limits<float>::infinity();
  const bool b_ok = b2 <= max_edge_sq, a_ok = a2 <= max_edge_sq;
  if (b_ok && a_ok && a2 <= 4.0f * b2 && b2 <= 4.0f * a2) {
    *d = next - prev;
    return true;
  }
  if (b_ok && (!a_ok || b2 < a2)) {
    *d = back;
    return true;
  }
  if (a_ok) {
    *d = ahead;
    return true;
  }
  return false;
}
}  // namespace

void sanitizeDepth(const cv::Mat& depth_m, double min_depth_m, double max_depth_m, cv::Mat* clean_m) {
  CV_Assert(depth_m.type() == CV_32FC1);
  clean_m->create(depth_m.size(), CV_32FC1);
  const float lo = static_cast<float>(min_depth_m), hi = static_cast<float>(max_depth_m);
  const int cols = depth_m.cols;
  parallelRows(depth_m.rows, [&, cols, lo, hi](int y) {
    const float* in = depth_m.ptr<float>(y);
    float* out = clean_m->ptr<float>(y);
    // NaN fails both comparisons, so it lands on 0 too. Written for the compiler's vectoriser: with the
    // bounds and the row length read through the lambda's references (which a store might change), it was
    // a branch a pixel (2 % of stm_fusion_benchmark's samples). In place is fine: each pixel is read, then
    // written.
    for (int x = 0; x < cols; ++x) {
      const float d = in[x];
      out[x] = (d >= lo) & (d <= hi) ? d : 0.0f;
    }
  });
}

void bilateralFilterDepth(const cv::Mat& depth_m, int radius_px, double sigma_space_px, double sigma_depth_m,
                          cv::Mat* filtered_m) {
  // 0 is "no measurement"; every valid depth is farther than three sigmas from it (repairFusionConfig keeps
  // sigma below min_depth / 3), so the biweight alone would already give missing neighbours no weight.
  bilateralFilterMissing(depth_m, 0.0f, radius_px, sigma_space_px, sigma_depth_m, filtered_m);
}

void downsampleDepth(const cv::Mat& depth_m, double sigma_depth_m, cv::Mat* half_m) {
  CV_Assert(depth_m.type() == CV_32FC1);
  half_m->create(depth_m.rows / 2, depth_m.cols / 2, CV_32FC1);
  const float gate = static_cast<float>(3.0 * sigma_depth_m);
  parallelRows(half_m->rows, [&](int y) {
    const float* r0 = depth_m.ptr<float>(2 * y);
    const float* r1 = depth_m.ptr<float>(2 * y + 1);
    float* out = half_m->ptr<float>(y);
    for (int x = fusion_kernels::downsampleDepthRow(r0, r1, half_m->cols, gate, out); x < half_m->cols; ++x) {
      const float block[4] = {r0[2 * x], r0[2 * x + 1], r1[2 * x], r1[2 * x + 1]};
      float ref = 0.0f, sum = 0.0f;
      int n = 0;
      for (float d : block) {
        if (d <= 0.0f) continue;
        if (n == 0) ref = d;
        if (std::fabs(d - ref) > gate) continue;
        sum += d;
        ++n;
      }
      out[x] = n ? sum / n : 0.0f;
    }
  });
}

void computeVertexMap(const cv::Mat& depth_m, const PinholeCamera& camera, cv::Mat* vertices) {
  vertices->create(depth_m.size(), CV_32FC3);
  const float ifx = static_cast<float>(1.0 / camera.fx), ify = static_cast<float>(1.0 / camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  parallelRows(depth_m.rows, [&](int y) {
    const float* d = depth_m.ptr<float>(y);
    cv::Vec3f* v = vertices->ptr<cv::Vec3f>(y);
    const float ry = (y - cy) * ify;
    for (int x = fusion_kernels::vertexRow(d, depth_m.cols, ifx, cx, ry, reinterpret_cast<float*>(v)); x < depth_m.cols;
         ++x) {
      if (d[x] > 0.0f)
        v[x] = cv::Vec3f((x - cx) * ifx * d[x], ry * d[x], d[x]);
      else
        v[x] = cv::Vec3f(kNaN, kNaN, kNaN);
    }
  });
}

void computeNormalMap(const cv::Mat& vertices, const Eigen::Vector3f& viewpoint, float max_edge_m,
                      cv::Mat* normals, const SampleGrid& rows_sampled) {
  CV_Assert(vertices.type() == CV_32FC3);
  normals->create(vertices.size(), CV_32FC3);
  const float max_edge_sq = max_edge_m * max_edge_m;
  const float view[3] = {viewpoint.x(), viewpoint.y(), viewpoint.z()};
  const int rows = vertices.rows, cols = vertices.cols;
  const cv::Vec3f none(kNaN, kNaN, kNaN);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      if (!rows_sampled.samplesRow(y)) {
        // As floats: filled a Vec3f at a time the rows no stage reads took a third of this loop's samples.
        std::fill_n(normals->ptr<float>(y), 3 * cols, kNaN);
        continue;
      }
      const cv::Vec3f* v = vertices.ptr<cv::Vec3f>(y);
      const cv::Vec3f* v_up = y > 0 ? vertices.ptr<cv::Vec3f>(y - 1) : nullptr;
      const cv::Vec3f* v_down = y + 1 < rows ? vertices.ptr<cv::Vec3f>(y + 1) : nullptr;
      cv::Vec3f* n = normals->ptr<cv::Vec3f>(y);
      // Whole vectors by the kernel (the same arithmetic) from pixel 1 on inside the image; here pixel 0,
      // the row's last pixels, and the first and last rows.
      int vector_end = 0;
      if (v_up && v_down)
        vector_end = fusion_kernels::normalRow(v_up[0].val, v[0].val, v_down[0].val, cols, view, max_edge_sq, n[0].val);
      for (int x = 0; x < cols; x = (x == 0 && vector_end > 1) ? vector_end : x + 1) {
        n[x] = none;
        const cv::Vec3f& c = v[x];
        if (!isValidVertex(c)) continue;
        cv::Vec3f a, b;
        if (!axisDifference(x > 0 ? v[x - 1] : none, c, x + 1 < cols ? v[x + 1] : none, max_edge_sq, &a)) continue;
        if (!axisDifference(v_up ? v_up[x] : none, c, v_down ? v_down[x] : none, max_edge_sq, &b)) continue;
        cv::Vec3f nn = a.cross(b);
        const float len = std::sqrt(nn.dot(nn));
        if (len <= 0.0f) continue;
        nn *= 1.0f / len;
        const cv::Vec3f to_view(viewpoint.x() - c[0], viewpoint.y() - c[1], viewpoint.z() - c[2]);
        if (nn.dot(to_view) < 0.0f) nn = -nn;
        n[x] = nn;
      }
    }
  });
}

void downsampleVertexMap(const cv::Mat& vertices, cv::Mat* half) {
  half->create(vertices.rows / 2, vertices.cols / 2, CV_32FC3);
  // On all cores: the model's coarsest levels are built from the ray cast each frame (vertices and
  // normals), one core's 0.3 % of stm_fusion_benchmark's samples each, on the frame's critical path.
  parallelRows(half->rows, [&](int y) {
    const cv::Vec3f* r0 = vertices.ptr<cv::Vec3f>(2 * y);
    const cv::Vec3f* r1 = vertices.ptr<cv::Vec3f>(2 * y + 1);
    cv::Vec3f* out = half->ptr<cv::Vec3f>(y);
    for (int x = fusion_kernels::downsampleVertexRow(r0[0].val, r1[0].val, half->cols, out[0].val); x < half->cols;
         ++x) {
      const cv::Vec3f* block[4] = {&r0[2 * x], &r0[2 * x + 1], &r1[2 * x], &r1[2 * x + 1]};
      cv::Vec3f sum(0, 0, 0);
      int n = 0;
      for (const cv::Vec3f* v : block) {
        if (!isValidVertex(*v)) continue;
        sum += *v;
        ++n;
      }
      out[x] = n ? sum * (1.0f / n) : cv::Vec3f(kNaN, kNaN, kNaN);
    }
  });
}

std::array<int, kPyramidLevels> icpStrides(const FusionConfig& config) {
  return {{std::max(1, config.icp_fine_stride), std::max(1, config.icp_mid_stride), 1}};
}

std::array<SampleGrid, kPyramidLevels> icpSampleGrids(const FusionConfig& config) {
  const std::array<int, kPyramidLevels> strides = icpStrides(config);
  std::array<SampleGrid, kPyramidLevels> grids;
  for (int i = 0; i < kPyramidLevels; ++i) grids[i] = SampleGrid{strides[i], config.icp_balanced_samples};
  return grids;
}

void packSurface(const SurfaceLevel& level, const SampleGrid& grid_in, PackedSurface* out) {
  SampleGrid grid = grid_in;
  grid.step = std::max(1, grid.step);
  const int stride = grid.step;
  const int rows = level.vertices.rows, cols = level.vertices.cols;
  const int capacity = ((rows + stride - 1) / stride) * ((cols + stride - 1) / stride);
  out->grid = grid;
  out->padded = capacity + fusion_kernels::kIcpBatchPadding;
  out->data.resize(static_cast<size_t>(6) * out->padded);
  float* p[6];
  for (int i = 0; i < 6; ++i) p[i] = out->data.data() + static_cast<size_t>(i) * out->padded;
  // Two passes on all cores: each sampled row's count of pixels with a normal, then each row writes from
  // the sum of the counts before it (the same order as one pass row by row).
  const int sampled_rows = (rows + stride - 1) / stride;
  std::vector<int> start(sampled_rows + 1, 0);
  // Grid row r's samples from column grid.offset(r) on: the kernels see the row from there.
  auto row = [&](const cv::Mat& m, int r) { return m.ptr<float>(grid.row(r)) + 3 * grid.offset(r); };
  auto sampled = [&](int r) { return grid.row(r) < rows && grid.offset(r) < cols; };
  parallelRows(sampled_rows, [&](int r) {
    if (sampled(r)) start[r + 1] = fusion_kernels::countSurfaceRow(row(level.normals, r), cols - grid.offset(r), stride);
  });
  for (int r = 0; r < sampled_rows; ++r) start[r + 1] += start[r];
  parallelRows(sampled_rows, [&](int r) {
    if (!sampled(r)) return;
    float* const row_out[6] = {p[0] + start[r], p[1] + start[r], p[2] + start[r],
                               p[3] + start[r], p[4] + start[r], p[5] + start[r]};
    fusion_kernels::packSurfaceRow(row(level.vertices, r), row(level.normals, r), cols - grid.offset(r), stride,
                                   start[r + 1] - start[r], row_out);
  });
  const int n = start[sampled_rows];
  out->count = n;
  for (int i = n; i < n + fusion_kernels::kIcpBatchPadding; ++i)
    for (int c = 0; c < 6; ++c) p[c][i] = c == 3 ? kNaN : 0.0f;
}

void DepthPyramid::build(const cv::Mat& depth_m, const PinholeCamera& camera, const FusionConfig& config) {
  sanitizeDepth(depth_m, config.min_depth_m, config.max_depth_m, &raw_);
  bilateralFilterDepth(raw_, config.bilateral_radius_px, config.bilateral_sigma_space_px,
                       config.bilateral_sigma_depth_m, &depth_[0]);
  for (int i = 1; i < kPyramidLevels; ++i)
    downsampleDepth(depth_[i - 1], config.bilateral_sigma_depth_m, &depth_[i]);
  valid_count_ = 0;
  const std::array<SampleGrid, kPyramidLevels> grids = icpSampleGrids(config);
  for (int i = 0; i < kPyramidLevels; ++i) {
    SurfaceLevel& level = levels_[i];
    level.camera = camera.scaled(std::ldexp(1.0, -i));
    computeVertexMap(depth_[i], level.camera, &level.vertices);
    // The normals only on the rows ICP samples, where at the finest level half of them went to rows no
    // stage read (the normal kernel's share of stm_fusion_benchmark's samples: 2.7 -> 2.0 %, AVX2).
    computeNormalMap(level.vertices, Eigen::Vector3f::Zero(), 0.1f * (1 << i), &level.normals, grids[i]);
  }
  // FusionConfig::icp_vertices_from_raw_depth: ICP's finest points unfiltered, their normals filtered.
  if (config.icp_vertices_from_raw_depth) computeVertexMap(raw_, levels_[0].camera, &levels_[0].vertices);
  const cv::Mat& n0 = levels_[0].normals;
  const int row_step = grids[0].step;
  std::vector<int> valid_in(n0.rows, 0);
  parallelRows(n0.rows, [&](int y) {
    if (!grids[0].samplesRow(y)) return;
    valid_in[y] = fusion_kernels::countSurfaceRow(n0.ptr<float>(y), n0.cols, 1) * row_step;
  });
  for (int c : valid_in) valid_count_ += c;
  for (int i = 0; i < kPyramidLevels; ++i) packSurface(levels_[i], grids[i], &packed_[i]);
}

}  // namespace stm
