#include "stereo_terrain_mapping/core/terrain/terrain_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace stm {

namespace {

// The true height of each cell: at its centre, and the highest of 3x3 samples spread over it; in the grid's
// frame (the grid's z is the scene's up to a small tilt).
void truthAtCells(const std::function<double(double, double)>& truth, const Eigen::Isometry3d& T_scene_grid,
                  const cv::Size& size, const Eigen::Vector2d& origin, double res, cv::Mat* centre, cv::Mat* highest) {
  centre->create(size, CV_32FC1);
  highest->create(size, CV_32FC1);
  const Eigen::Isometry3d T_grid_scene = T_scene_grid.inverse();
  auto sample = [&](double x, double y) {
    const Eigen::Vector3d p = T_scene_grid * Eigen::Vector3d(x, y, 0.0);
    return (T_grid_scene * Eigen::Vector3d(p.x(), p.y(), truth(p.x(), p.y()))).z();
  };
  for (int iy = 0; iy < size.height; ++iy)
    for (int ix = 0; ix < size.width; ++ix) {
      const double x = origin.x() + (ix + 0.5) * res, y = origin.y() + (iy + 0.5) * res;
      double hi = -std::numeric_limits<double>::infinity();
      for (int j = -1; j <= 1; ++j)
        for (int i = -1; i <= 1; ++i) hi = std::max(hi, sample(x + i * 0.4 * res, y + j * 0.4 * res));
      centre->at<float>(iy, ix) = static_cast<float>(sample(x, y));
      highest->at<float>(iy, ix) = static_cast<float>(hi);
    }
}

// Where a profile crosses `level` between samples i and i + 1 (linear), as a fraction of a cell.
bool crossing(const float* h, int n, int stride, int i0, int i1, float level, double* at) {
  for (int i = std::max(0, i0); i < std::min(n - 1, i1); ++i) {
    const float a = h[i * stride], b = h[(i + 1) * stride];
    if (std::isnan(a) || std::isnan(b)) return false;  // a hole near the edge: no placement to judge
    if ((a - level) * (b - level) <= 0.0f && a != b) {
      *at = i + (level - a) / (b - a);
      return true;
    }
  }
  return false;
}

}  // namespace

double trueHeightRange(const std::function<double(double, double)>& truth, const Eigen::Isometry3d& T_scene_grid,
                       const Eigen::Vector2d& xy_grid, double radius_m) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  const int n = 8;
  for (int j = -n; j <= n; ++j)
    for (int i = -n; i <= n; ++i) {
      const Eigen::Vector2d d(i * radius_m / n, j * radius_m / n);
      if (d.norm() > radius_m) continue;
      const Eigen::Vector3d p = T_scene_grid * Eigen::Vector3d(xy_grid.x() + d.x(), xy_grid.y() + d.y(), 0.0);
      const double h = truth(p.x(), p.y());
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  return hi - lo;
}

TerrainMetrics evaluateTerrain(const std::function<double(double, double)>& truth, const Eigen::Isometry3d& T_scene_grid,
                               const cv::Mat& observed, const cv::Mat& heights, const cv::Mat& cost,
                               const Eigen::Vector2d& origin, double res, const Eigen::Vector2d& camera_xy,
                               const TerrainMetricsConfig& config, cv::Mat* errors) {
  CV_Assert(observed.size() == heights.size() && cost.size() == heights.size());
  TerrainMetrics m;
  if (errors) {
    errors->create(heights.size(), CV_32FC1);
    errors->setTo(std::numeric_limits<float>::quiet_NaN());
  }
  cv::Mat gt, gt_highest;
  truthAtCells(truth, T_scene_grid, heights.size(), origin, res, &gt, &gt_highest);
  cv::Mat unseen_near;  // 1 where some cell within the tread clearance is unknown in the estimate
  {
    cv::Mat unseen(heights.size(), CV_8UC1);
    for (int iy = 0; iy < heights.rows; ++iy)
      for (int ix = 0; ix < heights.cols; ++ix) unseen.at<uint8_t>(iy, ix) = std::isnan(heights.at<float>(iy, ix)) ? 1 : 0;
    const int r = static_cast<int>(std::ceil(config.tread_clearance_m / res));
    cv::dilate(unseen, unseen_near, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
  }
  auto inRange = [&](int ix, int iy) {
    return (Eigen::Vector2d(origin.x() + (ix + 0.5) * res, origin.y() + (iy + 0.5) * res) - camera_xy).norm() <=
           config.max_range_m;
  };
  // Edge cells: the truth changes by more than edge_jump within the 3x3 neighbourhood. Tread cells: it
  // changes by less than tread_flatness within tread_clearance.
  cv::Mat hi3, lo3, hiT, loT;
  cv::dilate(gt, hi3, cv::Mat());
  cv::erode(gt, lo3, cv::Mat());
  const int rt = static_cast<int>(std::ceil(config.tread_clearance_m / res));
  const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * rt + 1, 2 * rt + 1));
  cv::dilate(gt, hiT, disc);
  cv::erode(gt, loT, disc);
  cv::Mat near_edge;  // within edge_band of a true jump
  {
    cv::Mat jump = (hi3 - lo3) > config.edge_jump_m;
    const int rb = static_cast<int>(std::lround(config.edge_band_m / res));
    cv::dilate(jump, near_edge, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * rb + 1, 2 * rb + 1)));
  }
  double sum2 = 0.0, sum2_centre = 0.0, sum2_off = 0.0, sum_signed = 0.0;
  int edge80 = 0, tread20 = 0;
  for (int iy = 0; iy < heights.rows; ++iy)
    for (int ix = 0; ix < heights.cols; ++ix) {
      if (!inRange(ix, iy)) continue;
      const bool seen = !std::isnan(observed.at<float>(iy, ix));
      const float h = heights.at<float>(iy, ix), c = cost.at<float>(iy, ix);
      if (seen && !std::isnan(h)) {
        sum2 += (h - gt_highest.at<float>(iy, ix)) * (h - gt_highest.at<float>(iy, ix));
        if (errors) errors->at<float>(iy, ix) = h - gt_highest.at<float>(iy, ix);
        sum_signed += h - gt_highest.at<float>(iy, ix);
        sum2_centre += (h - gt.at<float>(iy, ix)) * (h - gt.at<float>(iy, ix));
        if (!near_edge.at<uint8_t>(iy, ix)) {
          sum2_off += (h - gt_highest.at<float>(iy, ix)) * (h - gt_highest.at<float>(iy, ix));
          ++m.off_edge_cells;
        }
        ++m.observed_cells;
      }
      if (!seen) continue;  // costs are judged where the terrain was seen
      if (hi3.at<float>(iy, ix) - lo3.at<float>(iy, ix) > config.edge_jump_m) {
        ++m.edge_cells;
        m.edge_min_cost = std::min<double>(m.edge_min_cost, c);
        edge80 += c >= 80.0f;
      } else if (hiT.at<float>(iy, ix) - loT.at<float>(iy, ix) < config.tread_flatness_m && !std::isnan(h) &&
                 !unseen_near.at<uint8_t>(iy, ix)) {
        ++m.tread_cells;
        m.tread_max_cost = std::max<double>(m.tread_max_cost, c);
        tread20 += c < 20.0f;
      }
    }
  m.height_rmse_m = m.observed_cells ? std::sqrt(sum2 / m.observed_cells) : 0.0;
  m.height_bias_m = m.observed_cells ? sum_signed / m.observed_cells : 0.0;
  m.height_rmse_centre_m = m.observed_cells ? std::sqrt(sum2_centre / m.observed_cells) : 0.0;
  m.height_rmse_off_edges_m = m.off_edge_cells ? std::sqrt(sum2_off / m.off_edge_cells) : 0.0;
  m.edge_cost_fraction_80 = m.edge_cells ? static_cast<double>(edge80) / m.edge_cells : 1.0;
  m.tread_cost_fraction_20 = m.tread_cells ? static_cast<double>(tread20) / m.tread_cells : 1.0;

  // Edge placement, along rows (edges across x) and columns (edges across y): at each true jump between
  // neighbouring cell centres, the true crossing of the mid level (found on the fine truth) against the
  // estimate's crossing of the same level within edge_search.
  const int search = static_cast<int>(std::ceil(config.edge_search_m / res));
  double sum_err = 0.0;
  auto placeEdges = [&](bool along_x) {
    const int lines = along_x ? heights.rows : heights.cols, n = along_x ? heights.cols : heights.rows;
    for (int l = 0; l < lines; ++l) {
      const float* g = along_x ? gt.ptr<float>(l) : gt.ptr<float>(0) + l;
      const float* e = along_x ? heights.ptr<float>(l) : heights.ptr<float>(0) + l;
      const int stride = along_x ? 1 : static_cast<int>(heights.step1());
      for (int i = search; i + 1 < n - search; ++i) {
        const float a = g[i * stride], b = g[(i + 1) * stride];
        if (std::fabs(b - a) <= config.edge_jump_m) continue;
        const int ix = along_x ? i : l, iy = along_x ? l : i;
        if (!inRange(ix, iy)) continue;
        // The flat levels on either side, a few cells away, define the edge; skip sloped (rock) crossings.
        const float lo_side = g[(i - search + 1) * stride], hi_side = g[(i + search) * stride];
        if (std::fabs(lo_side - a) > 0.005f || std::fabs(hi_side - b) > 0.005f) continue;
        const float level = 0.5f * (a + b);
        // True crossing on the fine truth between the two centres.
        double t0 = 0.0, t1 = 1.0;
        auto fine = [&](double t) {
          const double u = i + 0.5 + t;
          const Eigen::Vector2d xy = along_x ? Eigen::Vector2d(origin.x() + u * res, origin.y() + (l + 0.5) * res)
                                             : Eigen::Vector2d(origin.x() + (l + 0.5) * res, origin.y() + u * res);
          const Eigen::Vector3d p = T_scene_grid * Eigen::Vector3d(xy.x(), xy.y(), 0.0);
          return truth(p.x(), p.y());
        };
        for (int it = 0; it < 20; ++it) {
          const double tm = 0.5 * (t0 + t1);
          if ((fine(tm) - level) * (b - a) < 0.0) t0 = tm; else t1 = tm;
        }
        const double true_at = i + 0.5 * (t0 + t1);
        double est_at;
        if (!crossing(e, n, stride, i - search, i + search + 1, level, &est_at)) continue;
        const double err = std::fabs(est_at - true_at) * res;
        sum_err += err;
        m.edge_max_error_m = std::max(m.edge_max_error_m, err);
        ++m.edge_samples;
      }
    }
  };
  placeEdges(true);
  placeEdges(false);
  m.edge_mean_error_m = m.edge_samples ? sum_err / m.edge_samples : 0.0;
  return m;
}

}  // namespace stm
