#include "stereo_terrain_mapping/core/terrain/height_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "stereo_terrain_mapping/core/common/fast_math.h"

namespace stm {

namespace {
const float kNaN = std::numeric_limits<float>::quiet_NaN();
}

HeightMap::HeightMap(const HeightMapConfig& config) : config_(config) {
  if (config_.cells_x < 1 || config_.cells_y < 1 || !(config_.resolution_m > 0.0))
    throw std::invalid_argument("HeightMap: cells and resolution must be positive");
  const size_t n = static_cast<size_t>(config_.cells_x) * config_.cells_y;
  height_.assign(n, kNaN);
  variance_.assign(n, kNaN);
  count_.assign(n, 0);
}

void HeightMap::clearCell(size_t s) {
  height_[s] = kNaN;
  variance_[s] = kNaN;
  count_[s] = 0;
}

void HeightMap::clear() {
  std::fill(height_.begin(), height_.end(), kNaN);
  std::fill(variance_.begin(), variance_.end(), kNaN);
  std::fill(count_.begin(), count_.end(), uint16_t{0});
}

int HeightMap::moveTo(const Eigen::Vector2d& centre_xy) {
  const Eigen::Vector2i target(fastFloor(centre_xy.x() / config_.resolution_m) - config_.cells_x / 2,
                               fastFloor(centre_xy.y() / config_.resolution_m) - config_.cells_y / 2);
  const Eigen::Vector2i shift = target - corner_;
  if (shift.isZero()) return 0;
  const int nx = config_.cells_x, ny = config_.cells_y;
  int cleared = 0;
  if (std::abs(shift.x()) >= nx || std::abs(shift.y()) >= ny) {
    clear();
    corner_ = target;
    return nx * ny;
  }
  // Columns entering along x: global columns in the new window and not in the old one. Their storage
  // columns are the ones the leaving columns held.
  for (int k = 0; k < std::abs(shift.x()); ++k) {
    const int g = shift.x() > 0 ? corner_.x() + nx + k : target.x() + k;
    const int sx = wrap(g, nx);
    for (int sy = 0; sy < ny; ++sy) clearCell(static_cast<size_t>(sy) * nx + sx);
    cleared += ny;
  }
  for (int k = 0; k < std::abs(shift.y()); ++k) {
    const int g = shift.y() > 0 ? corner_.y() + ny + k : target.y() + k;
    const int sy = wrap(g, ny);
    for (int sx = 0; sx < nx; ++sx) clearCell(static_cast<size_t>(sy) * nx + sx);
    cleared += nx;
  }
  corner_ = target;
  return cleared;
}

bool HeightMap::cellOf(double x, double y, int* ix, int* iy) const {
  *ix = fastFloor(x / config_.resolution_m) - corner_.x();
  *iy = fastFloor(y / config_.resolution_m) - corner_.y();
  return *ix >= 0 && *iy >= 0 && *ix < config_.cells_x && *iy < config_.cells_y;
}

int HeightMap::addPoint(const Eigen::Vector3f& p, float variance_m2) {
  if (!p.allFinite() || !(variance_m2 > 0.0f)) return 0;
  int ix, iy;
  if (!cellOf(p.x(), p.y(), &ix, &iy)) return 0;
  const size_t s = storage(ix, iy);
  float& h = height_[s];
  float& var = variance_[s];
  if (count_[s] == 0) {
    h = p.z();
    var = variance_m2;
    count_[s] = 1;
    return 1;
  }
  const float diff = p.z() - h;
  const float gate = static_cast<float>(config_.gate_sigmas) * std::sqrt(var + variance_m2);
  if (diff > gate) {
    // Higher than the estimate allows: the terrain changed (or the cell saw only a lower edge). Restart.
    h = p.z();
    var = variance_m2;
    count_[s] = 1;
    return 1;
  }
  if (diff < -gate) return 0;
  // One-dimensional Kalman update of the height.
  const float k = var / (var + variance_m2);
  h += k * diff;
  var = std::max(static_cast<float>(config_.min_variance_m2), (1.0f - k) * var);
  if (count_[s] < 0xFFFF) ++count_[s];
  return 1;
}

int HeightMap::addPoints(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& sensor_xyz) {
  int fused = 0;
  const float s0 = static_cast<float>(config_.sigma0_m), k = static_cast<float>(config_.sigma_per_m);
  for (const Eigen::Vector3f& p : points) {
    const float range = (p - sensor_xyz).norm();
    fused += addPoint(p, s0 * s0 + (k * range) * (k * range));
  }
  return fused;
}

void HeightMap::copyHeights(cv::Mat* heights) const {
  heights->create(config_.cells_y, config_.cells_x, CV_32FC1);
  for (int iy = 0; iy < config_.cells_y; ++iy) {
    float* row = heights->ptr<float>(iy);
    for (int ix = 0; ix < config_.cells_x; ++ix) row[ix] = height(ix, iy);
  }
}

void HeightMap::copyVariances(cv::Mat* variances) const {
  variances->create(config_.cells_y, config_.cells_x, CV_32FC1);
  for (int iy = 0; iy < config_.cells_y; ++iy) {
    float* row = variances->ptr<float>(iy);
    for (int ix = 0; ix < config_.cells_x; ++ix) row[ix] = variance(ix, iy);
  }
}

}  // namespace stm
