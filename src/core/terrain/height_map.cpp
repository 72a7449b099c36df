#include "stereo_terrain_mapping/core/terrain/height_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/fast_math.h"

namespace stm {

namespace {
const float kNaN = std::numeric_limits<float>::quiet_NaN();
}

HeightMap::HeightMap(const HeightMapConfig& config) : config_(config) {
  if (config_.cells_x < 1 || config_.cells_y < 1 || !(config_.resolution_m > 0.0))
    throw std::invalid_argument("HeightMap: cells and resolution must be positive");
  const size_t n = static_cast<size_t>(config_.cells_x) * config_.cells_y;
  cells_.assign(n, Cell{kNaN, kNaN, 0, 0, 0});
  filtered_.assign(n, kNaN);
  inv_resolution_ = 1.0 / config_.resolution_m;
  inv_resolution_f_ = static_cast<float>(inv_resolution_);
}

void HeightMap::setFusionParameters(const HeightMapConfig& config) {
  const HeightMapConfig geometry = config_;
  config_ = config;
  config_.resolution_m = geometry.resolution_m;
  config_.cells_x = geometry.cells_x;
  config_.cells_y = geometry.cells_y;
}

void HeightMap::setCorner(const Eigen::Vector2i& corner) {
  corner_ = corner;
  storage_x0_ = wrap(corner.x(), config_.cells_x);
  storage_y0_ = wrap(corner.y(), config_.cells_y);
}

void HeightMap::clearCell(size_t s) {
  cells_[s] = Cell{kNaN, kNaN, 0, 0, 0};
  filtered_[s] = kNaN;
}

void HeightMap::clear() {
  std::fill(cells_.begin(), cells_.end(), Cell{kNaN, kNaN, 0, 0, 0});
  std::fill(filtered_.begin(), filtered_.end(), kNaN);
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
    setCorner(target);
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
  setCorner(target);
  return cleared;
}

bool HeightMap::cellOf(double x, double y, int* ix, int* iy) const {
  *ix = fastFloor(x * inv_resolution_) - corner_.x();
  *iy = fastFloor(y * inv_resolution_) - corner_.y();
  return *ix >= 0 && *iy >= 0 && *ix < config_.cells_x && *iy < config_.cells_y;
}

int HeightMap::addPoint(const Eigen::Vector3f& p, float variance_m2) {
  if (!p.allFinite() || !(variance_m2 > 0.0f)) return 0;
  int ix, iy;
  if (!cellOf(p.x(), p.y(), &ix, &iy)) return 0;
  return fuseAt(storage(ix, iy), p.z(), variance_m2);
}

int HeightMap::addPoints(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& sensor_xyz) {
  beginFrame();
  int fused = 0;
  const float s0 = static_cast<float>(config_.sigma0_m), k = static_cast<float>(config_.sigma_per_m);
  for (const Eigen::Vector3f& p : points) {
    const float range = (p - sensor_xyz).norm();
    fused += addPoint(p, s0 * s0 + (k * range) * (k * range));
  }
  return fused;
}

// Logical row iy is storage row wrap(iy + corner.y); within it, logical columns start at storage column
// wrap(corner.x): two contiguous spans per row. Rows on all cores: at 400x400 cells one core took 0.18 ms
// for the heights (a strided read out of the 12-byte cells), a tenth of the whole filtering.
template <typename Get>
void HeightMap::copyLayer(const Get& get, cv::Mat* image, cv::Mat* also) const {
  const int nx = config_.cells_x, ny = config_.cells_y;
  image->create(ny, nx, CV_32FC1);
  if (also) also->create(ny, nx, CV_32FC1);
  const int sx0 = wrap(corner_.x(), nx);
  cv::parallel_for_(cv::Range(0, ny), [&](const cv::Range& rows) {
    for (int iy = rows.start; iy < rows.end; ++iy) {
      const size_t base = static_cast<size_t>(wrap(iy + corner_.y(), ny)) * nx;
      float* dst = image->ptr<float>(iy);
      for (int sx = sx0; sx < nx; ++sx) *dst++ = get(base + sx);
      for (int sx = 0; sx < sx0; ++sx) *dst++ = get(base + sx);
      if (also) std::copy_n(image->ptr<float>(iy), nx, also->ptr<float>(iy));  // the row is still in L1
    }
  });
}

void HeightMap::copyHeights(cv::Mat* heights, cv::Mat* also) const {
  copyLayer([this](size_t s) { return cells_[s].height; }, heights, also);
}
void HeightMap::copyVariances(cv::Mat* variances) const {
  copyLayer([this](size_t s) { return cells_[s].variance; }, variances);
}
void HeightMap::copyFiltered(cv::Mat* filtered) const {
  copyLayer([this](size_t s) { return filtered_[s]; }, filtered);
}

void HeightMap::storeFiltered(const cv::Mat& filtered) {
  const int nx = config_.cells_x, ny = config_.cells_y;
  CV_Assert(filtered.type() == CV_32FC1 && filtered.rows == ny && filtered.cols == nx);
  const int sx0 = wrap(corner_.x(), nx);
  cv::parallel_for_(cv::Range(0, ny), [&](const cv::Range& rows) {
    for (int iy = rows.start; iy < rows.end; ++iy) {
      float* dst = filtered_.data() + static_cast<size_t>(wrap(iy + corner_.y(), ny)) * nx;
      const float* src = filtered.ptr<float>(iy);
      std::copy(src, src + (nx - sx0), dst + sx0);
      std::copy(src + (nx - sx0), src + nx, dst);
    }
  });
}

}  // namespace stm
