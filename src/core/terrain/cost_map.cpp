#include "stereo_terrain_mapping/core/terrain/cost_map.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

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

void edgeCost(const cv::Mat& heights, double resolution_m, double heading_rad, const CostMapConfig& config,
              cv::Mat* edge) {
  CV_Assert(heights.type() == CV_32FC1);
  edge->create(heights.size(), CV_32FC1);
  const int rows = heights.rows, cols = heights.cols;
  // The gradient in the robot's axes: g_along = gx cos + gy sin, g_across = -gx sin + gy cos, then the
  // weighted magnitude. Folded into one quadratic form a gx^2 + 2 b gx gy + c gy^2.
  const double ca = std::cos(heading_rad), sa = std::sin(heading_rad);
  const double wa2 = config.along_weight * config.along_weight, wc2 = config.across_weight * config.across_weight;
  const float qa = static_cast<float>(wa2 * ca * ca + wc2 * sa * sa);
  const float qb = static_cast<float>((wa2 - wc2) * ca * sa);
  const float qc = static_cast<float>(wa2 * sa * sa + wc2 * ca * ca);
  const float inv_res = static_cast<float>(1.0 / resolution_m);
  const float s0 = static_cast<float>(config.free_slope);
  const float gain = static_cast<float>(100.0 / (config.max_slope - config.free_slope));
  const float frontier_cost = static_cast<float>(config.frontier_cost);
  // One difference per axis over +-k cells: central where both ends are known, one-sided next to an
  // unknown cell or the border, none (zero) when neither end is known.
  const int k = std::max(1, static_cast<int>(std::lround(config.gradient_step_m / resolution_m)));
  const float inv_k = 1.0f / static_cast<float>(k);
  auto diff = [inv_res, inv_k](float prev, float centre, float next) {
    const bool p = !std::isnan(prev), n = !std::isnan(next);
    if (p && n) return 0.5f * (next - prev) * inv_res * inv_k;
    if (n) return (next - centre) * inv_res * inv_k;
    if (p) return (centre - prev) * inv_res * inv_k;
    return 0.0f;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
  for (int y = band.start; y < band.end; ++y) {
    const float* up = y > 0 ? heights.ptr<float>(y - 1) : nullptr;
    const float* row = heights.ptr<float>(y);
    const float* down = y + 1 < rows ? heights.ptr<float>(y + 1) : nullptr;
    const float* up_k = y - k >= 0 ? heights.ptr<float>(y - k) : nullptr;
    const float* down_k = y + k < rows ? heights.ptr<float>(y + k) : nullptr;
    float* out = edge->ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      const float h = row[x];
      if (std::isnan(h)) {
        out[x] = 0.0f;
        continue;
      }
      const float gx = diff(x - k >= 0 ? row[x - k] : nan, h, x + k < cols ? row[x + k] : nan);
      const float gy = diff(up_k ? up_k[x] : nan, h, down_k ? down_k[x] : nan);
      const float slope = std::sqrt(std::max(0.0f, qa * gx * gx + 2.0f * qb * gx * gy + qc * gy * gy));
      float e = std::min(100.0f, std::max(0.0f, (slope - s0) * gain));
      const bool frontier = (x > 0 && std::isnan(row[x - 1])) || (x + 1 < cols && std::isnan(row[x + 1])) ||
                            (up && std::isnan(up[x])) || (down && std::isnan(down[x]));
      if (frontier) e = std::max(e, frontier_cost);
      out[x] = e;
    }
  }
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
  if (coarse) {
    b->spread.create(heights.size(), CV_32FC1);
    const cv::Mat* spread_from = edges;
    cv::parallel_for_(cv::Range(0, heights.rows), [&](const cv::Range& band) {
      for (int y = band.start; y < band.end; ++y) {
        const float* c = spread_from->ptr<float>(y / 2);
        const float* e = b->edge.ptr<float>(y);
        float* out = b->spread.ptr<float>(y);
        for (int x = 0; x < heights.cols; ++x) out[x] = std::max(c[x / 2], e[x]);
      }
    });
    edges = &b->spread;
  }
  cost->create(heights.size(), CV_32FC1);
  const float we = static_cast<float>(config.edge_weight), wh = static_cast<float>(config.height_weight);
  const float ground = static_cast<float>(ground_level_m), unknown = static_cast<float>(config.unknown_cost);
  cv::parallel_for_(cv::Range(0, heights.rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const float* h = heights.ptr<float>(y);
      const float* e = edges->ptr<float>(y);
      float* c = cost->ptr<float>(y);
      for (int x = 0; x < heights.cols; ++x)
        c[x] = std::isnan(h[x]) ? unknown : std::min(100.0f, we * e[x] + wh * std::fabs(h[x] - ground));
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
