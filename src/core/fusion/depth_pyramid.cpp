#include "stereo_terrain_mapping/core/fusion/depth_pyramid.h"

#include "src/core/fusion/fusion_kernels.h"

#include <cmath>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/bilateral_filter.h"

namespace stm {

namespace {
const float kNaN = std::numeric_limits<float>::quiet_NaN();

inline bool isValidVertex(const cv::Vec3f& v) { return !std::isnan(v[0]); }
}  // namespace

void sanitizeDepth(const cv::Mat& depth_m, double min_depth_m, double max_depth_m, cv::Mat* clean_m) {
  CV_Assert(depth_m.type() == CV_32FC1);
  clean_m->create(depth_m.size(), CV_32FC1);
  const float lo = static_cast<float>(min_depth_m), hi = static_cast<float>(max_depth_m);
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* in = depth_m.ptr<float>(y);
    float* out = clean_m->ptr<float>(y);
    // NaN fails both comparisons, so it lands on 0 too.
    for (int x = 0; x < depth_m.cols; ++x) out[x] = (in[x] >= lo && in[x] <= hi) ? in[x] : 0.0f;
  }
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
  for (int y = 0; y < half_m->rows; ++y) {
    const float* r0 = depth_m.ptr<float>(2 * y);
    const float* r1 = depth_m.ptr<float>(2 * y + 1);
    float* out = half_m->ptr<float>(y);
    for (int x = 0; x < half_m->cols; ++x) {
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
  }
}

void computeVertexMap(const cv::Mat& depth_m, const PinholeCamera& camera, cv::Mat* vertices) {
  vertices->create(depth_m.size(), CV_32FC3);
  const float ifx = static_cast<float>(1.0 / camera.fx), ify = static_cast<float>(1.0 / camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* d = depth_m.ptr<float>(y);
    cv::Vec3f* v = vertices->ptr<cv::Vec3f>(y);
    const float ry = (y - cy) * ify;
    for (int x = 0; x < depth_m.cols; ++x) {
      if (d[x] > 0.0f)
        v[x] = cv::Vec3f((x - cx) * ifx * d[x], ry * d[x], d[x]);
      else
        v[x] = cv::Vec3f(kNaN, kNaN, kNaN);
    }
  }
}

void computeNormalMap(const cv::Mat& vertices, const Eigen::Vector3f& viewpoint, float max_edge_m,
                      cv::Mat* normals) {
  CV_Assert(vertices.type() == CV_32FC3);
  normals->create(vertices.size(), CV_32FC3);
  const float max_edge_sq = max_edge_m * max_edge_m;
  const float view[3] = {viewpoint.x(), viewpoint.y(), viewpoint.z()};
  const int rows = vertices.rows, cols = vertices.cols;
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const cv::Vec3f* v = vertices.ptr<cv::Vec3f>(y);
      const cv::Vec3f* v_down = vertices.ptr<cv::Vec3f>(std::min(y + 1, rows - 1));
      cv::Vec3f* n = normals->ptr<cv::Vec3f>(y);
      // Whole vectors by the kernel (the same arithmetic), the row's last pixels here.
      int x = 0;
      if (y + 1 < rows) x = fusion_kernels::normalRow(v[0].val, v_down[0].val, cols, view, max_edge_sq, n[0].val);
      for (; x < cols; ++x) {
        n[x] = cv::Vec3f(kNaN, kNaN, kNaN);
        if (x + 1 >= cols || y + 1 >= rows) continue;
        const cv::Vec3f& c = v[x];
        const cv::Vec3f& r = v[x + 1];
        const cv::Vec3f& d = v_down[x];
        if (!isValidVertex(c) || !isValidVertex(r) || !isValidVertex(d)) continue;
        const cv::Vec3f a = r - c, b = d - c;
        if (a.dot(a) > max_edge_sq || b.dot(b) > max_edge_sq) continue;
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
  for (int y = 0; y < half->rows; ++y) {
    const cv::Vec3f* r0 = vertices.ptr<cv::Vec3f>(2 * y);
    const cv::Vec3f* r1 = vertices.ptr<cv::Vec3f>(2 * y + 1);
    cv::Vec3f* out = half->ptr<cv::Vec3f>(y);
    for (int x = 0; x < half->cols; ++x) {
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
  }
}

void DepthPyramid::build(const cv::Mat& depth_m, const PinholeCamera& camera, const FusionConfig& config) {
  sanitizeDepth(depth_m, config.min_depth_m, config.max_depth_m, &raw_);
  bilateralFilterDepth(raw_, config.bilateral_radius_px, config.bilateral_sigma_space_px,
                       config.bilateral_sigma_depth_m, &depth_[0]);
  for (int i = 1; i < kPyramidLevels; ++i)
    downsampleDepth(depth_[i - 1], config.bilateral_sigma_depth_m, &depth_[i]);
  valid_count_ = 0;
  for (int i = 0; i < kPyramidLevels; ++i) {
    SurfaceLevel& level = levels_[i];
    level.camera = camera.scaled(std::ldexp(1.0, -i));
    computeVertexMap(depth_[i], level.camera, &level.vertices);
    computeNormalMap(level.vertices, Eigen::Vector3f::Zero(), 0.1f * (1 << i), &level.normals);
  }
  const cv::Mat& n0 = levels_[0].normals;
  for (int y = 0; y < n0.rows; ++y) {
    const cv::Vec3f* n = n0.ptr<cv::Vec3f>(y);
    for (int x = 0; x < n0.cols; ++x) valid_count_ += isValidVertex(n[x]);
  }
}

}  // namespace stm
