#include "stereo_terrain_mapping/core/terrain/cost_map.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "src/core/terrain/cost_kernels.h"

namespace stm {

CostMapConfig repairCostMapConfig(CostMapConfig c) {
  c.free_slope = std::max(0.0, c.free_slope);
  c.gradient_step_m = std::max(0.0, c.gradient_step_m);
  c.max_slope = std::max(c.free_slope + 1e-3, c.max_slope);
  c.along_weight = std::max(0.0, c.along_weight);
  c.across_weight = std::max(0.0, c.across_weight);
  c.foot_radius_m = std::max(0.0, c.foot_radius_m);
  c.falloff_sigma_m = std::max(0.0, c.falloff_sigma_m);
  c.edge_weight = std::max(0.0, c.edge_weight);
  c.height_weight = std::max(0.0, c.height_weight);
  c.unknown_cost = std::min(100.0, std::max(0.0, c.unknown_cost));
  c.frontier_cost = std::min(100.0, std::max(0.0, c.frontier_cost));
  return c;
}

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// One difference along an axis over +-k cells: central where both ends are known, one-sided next to an
// unknown cell or the border, none (zero) when neither end is known (cost_kernels' AxisDiff, one cell).
float axisDiff(float prev, float centre, float next, const cost_kernels::EdgeTerms& t) {
  const bool p = prev == prev, n = next == next;
  if (p && n) return (next - prev) * t.half;
  if (n) return (next - centre) * t.one;
  if (p) return (centre - prev) * t.one;
  return 0.0f;
}

// The edge cost of one cell from its neighbours' heights (NaN: unknown). The frontier test reads a
// neighbour beyond the border as known (the border is no frontier), the differences as unknown.
float edgeCell(float h, float prev_x, float next_x, float prev_y, float next_y, float left, float right, float above,
               float below, const cost_kernels::EdgeTerms& t) {
  if (h != h) return 0.0f;
  const float gx = axisDiff(prev_x, h, next_x, t), gy = axisDiff(prev_y, h, next_y, t);
  const float slope = std::sqrt(std::max(0.0f, t.qa * gx * gx + 2.0f * t.qb * gx * gy + t.qc * gy * gy));
  float e = std::min(100.0f, std::max(0.0f, (slope - t.free_slope) * t.gain));
  const bool frontier = left != left || right != right || above != above || below != below;
  return frontier ? std::max(e, t.frontier_cost) : e;
}

// Row y of edgeCost: the interior a vector at a time, the border columns and rows one cell at a time.
void edgeCostRow(const cv::Mat& heights, int y, int k, const cost_kernels::EdgeTerms& t, float* out) {
  const int rows = heights.rows, cols = heights.cols;
  const float* row = heights.ptr<float>(y);
  const float* up = y > 0 ? heights.ptr<float>(y - 1) : nullptr;
  const float* down = y + 1 < rows ? heights.ptr<float>(y + 1) : nullptr;
  const float* up_k = y - k >= 0 ? heights.ptr<float>(y - k) : nullptr;
  const float* down_k = y + k < rows ? heights.ptr<float>(y + k) : nullptr;
  auto general = [&](int x) {
    return edgeCell(row[x], x - k >= 0 ? row[x - k] : kNaN, x + k < cols ? row[x + k] : kNaN, up_k ? up_k[x] : kNaN,
                    down_k ? down_k[x] : kNaN, x > 0 ? row[x - 1] : 0.0f, x + 1 < cols ? row[x + 1] : 0.0f,
                    up ? up[x] : 0.0f, down ? down[x] : 0.0f, t);
  };
  if (!(up && down && up_k && down_k)) {
    for (int x = 0; x < cols; ++x) out[x] = general(x);
    return;
  }
  const int lo = std::min(cols, k), hi = std::max(lo, cols - k);
  for (int x = 0; x < lo; ++x) out[x] = general(x);
  int x = cost_kernels::edgeCostInterior(row, up, down, up_k, down_k, k, lo, hi, t, out);
  for (; x < cols; ++x) out[x] = general(x);
}

float costCell(float h, float edge, const cost_kernels::CostTerms& t) {
  return h == h ? std::min(100.0f, t.edge_weight * edge + t.height_weight * std::fabs(h - t.ground)) : t.unknown;
}

}  // namespace

void edgeCost(const cv::Mat& heights, double resolution_m, double heading_rad, const CostMapConfig& config,
              cv::Mat* edge) {
  CV_Assert(heights.type() == CV_32FC1);
  edge->create(heights.size(), CV_32FC1);
  // The gradient in the robot's axes: g_along = gx cos + gy sin, g_across = -gx sin + gy cos, then the
  // weighted magnitude. Folded into one quadratic form a gx^2 + 2 b gx gy + c gy^2.
  const double ca = std::cos(heading_rad), sa = std::sin(heading_rad);
  const double wa2 = config.along_weight * config.along_weight, wc2 = config.across_weight * config.across_weight;
  // One difference per axis over +-k cells.
  const int k = std::max(1, static_cast<int>(std::lround(config.gradient_step_m / resolution_m)));
  const float one = static_cast<float>(1.0 / (resolution_m * k));
  cost_kernels::EdgeTerms t;
  t.half = 0.5f * one;
  t.one = one;
  t.qa = static_cast<float>(wa2 * ca * ca + wc2 * sa * sa);
  t.qb = static_cast<float>((wa2 - wc2) * ca * sa);
  t.qc = static_cast<float>(wa2 * sa * sa + wc2 * ca * ca);
  t.free_slope = static_cast<float>(config.free_slope);
  t.gain = static_cast<float>(100.0 / (config.max_slope - config.free_slope));
  t.frontier_cost = static_cast<float>(config.frontier_cost);
  cv::parallel_for_(cv::Range(0, heights.rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) edgeCostRow(heights, y, k, t, edge->ptr<float>(y));
  });
}

void computeCostMap(const cv::Mat& heights, double resolution_m, double heading_rad, double ground_level_m,
                    const CostMapConfig& config, CostMapBuffers* b, cv::Mat* cost) {
  edgeCost(heights, resolution_m, heading_rad, config, &b->edge);
  // Dilation by the foot's radius (a disc), then the fall-off: the larger of the dilated cost and its
  // Gaussian blur, so that cells within a foot's radius of an edge keep the edge's full cost and the cost
  // decays beyond. Both spread the cost over centimetres, so they run on a half-resolution image (2x2
  // max-pooled: no edge is lost) and come back by nearest neighbour, then the full-resolution edges are
  // laid over it: the same within one cell, on the safe side, for a quarter of the work (the 13x13 disc
  // and the 25-tap blur were most of the cost map's time at 5 mm).
  const bool coarse = config.coarse_spread && heights.rows >= 4 && heights.cols >= 4;
  const double res = coarse ? 2.0 * resolution_m : resolution_m;
  const cv::Mat* edges = &b->edge;
  if (coarse) {
    const int rows = (heights.rows + 1) / 2, cols = (heights.cols + 1) / 2;
    b->coarse.create(rows, cols, CV_32FC1);
    cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
      for (int y = band.start; y < band.end; ++y) {
        const float* a = b->edge.ptr<float>(2 * y);
        const float* c = b->edge.ptr<float>(std::min(2 * y + 1, heights.rows - 1));
        float* out = b->coarse.ptr<float>(y);
        for (int x = 0; x < cols; ++x) {
          const int x1 = std::min(2 * x + 1, heights.cols - 1);
          out[x] = std::max(std::max(a[2 * x], a[x1]), std::max(c[2 * x], c[x1]));
        }
      }
    });
    edges = &b->coarse;
  }
  // Rounded up: on the coarse grid a radius of r fine cells is ceil(r / 2) coarse ones.
  const int r = static_cast<int>(std::ceil(config.foot_radius_m / res - 1e-6));
  if (r != b->kernel_radius) {
    b->kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
    b->kernel_radius = r;
  }
  if (r > 0) {
    cv::dilate(*edges, b->dilated, b->kernel);
    edges = &b->dilated;
  }
  const double sigma = config.falloff_sigma_m / res;
  if (sigma > 0.3) {
    const int k = 2 * static_cast<int>(std::ceil(3.0 * sigma)) + 1;
    cv::GaussianBlur(*edges, b->blurred, cv::Size(k, k), sigma, sigma, cv::BORDER_REPLICATE);
    cv::max(b->blurred, *edges, b->blurred);
    edges = &b->blurred;
  }
  // The cost, and on the coarse grid its way back in the same pass: the larger of the spread coarse cost
  // (nearest neighbour) and the cell's own edge cost.
  cost->create(heights.size(), CV_32FC1);
  const cost_kernels::CostTerms terms{static_cast<float>(config.edge_weight), static_cast<float>(config.height_weight),
                                      static_cast<float>(ground_level_m), static_cast<float>(config.unknown_cost)};
  cv::parallel_for_(cv::Range(0, heights.rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const float* h = heights.ptr<float>(y);
      const float* e = coarse ? b->edge.ptr<float>(y) : edges->ptr<float>(y);
      const float* spread = coarse ? edges->ptr<float>(y / 2) : nullptr;
      float* out = cost->ptr<float>(y);
      for (int x = cost_kernels::costRow(h, e, spread, heights.cols, terms, out); x < heights.cols; ++x)
        out[x] = costCell(h[x], spread ? std::max(spread[x / 2], e[x]) : e[x], terms);
    }
  });
}

void occupancyFromCost(const cv::Mat& cost, const cv::Mat& heights, std::vector<int8_t>* out) {
  CV_Assert(cost.type() == CV_32FC1 && heights.type() == CV_32FC1 && cost.size() == heights.size());
  out->resize(static_cast<size_t>(cost.rows) * static_cast<size_t>(cost.cols));
  for (int y = 0; y < cost.rows; ++y) {
    const float* c = cost.ptr<float>(y);
    const float* h = heights.ptr<float>(y);
    int8_t* o = out->data() + static_cast<size_t>(y) * static_cast<size_t>(cost.cols);
    for (int x = 0; x < cost.cols; ++x)
      o[x] = std::isfinite(h[x]) ? static_cast<int8_t>(std::lround(std::min(100.0f, std::max(0.0f, c[x])))) : int8_t{-1};
  }
}

}  // namespace stm
