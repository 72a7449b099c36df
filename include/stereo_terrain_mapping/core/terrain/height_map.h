// The robot-centric height map of the terrain stage: a grid of cells in a gravity-aligned frame, each with
// a height, its variance and the number of observations (elevation_mapping keeps height and variance; so
// do we). It rolls with the robot by an index offset (grid_map's circular buffer), never by copying cells:
// moving clears only the rows and columns that enter.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/fast_math.h"

namespace stm {

struct HeightMapConfig {
  double resolution_m = 0.005;  // the paper's 5 mm cells
  int cells_x = 400;            // 2 m along x at 5 mm
  int cells_y = 400;
  // Measurement model of one point: variance sigma0^2 + (k * range)^2, range from the sensor (metres).
  double sigma0_m = 0.002;
  double sigma_per_m = 0.002;
  double min_variance_m2 = 1e-8;  // floor, so a cell seen many times can still follow a change
  // A point farther than this many sigmas above or below the cell's estimate restarts the cell when it
  // is higher (something appeared), and is dropped when it is lower (a mixed pixel, seen under an edge)...
  double gate_sigmas = 4.0;
  // ...unless the cell keeps seeing lower points: when it drops some in this many frames in a row with
  // none accepted since, the lower surface is real (something was removed) and the cell restarts. Counted
  // in frames, not points: a cell straddling an edge sees both sides in one frame and must not flip.
  int max_rejections = 3;
};

class HeightMap {
 public:
  explicit HeightMap(const HeightMapConfig& config = HeightMapConfig());

  const HeightMapConfig& config() const { return config_; }
  // Takes the measurement model and gate of `config` (everything but the grid's geometry, which only a
  // new map can change), keeping the cells.
  void setFusionParameters(const HeightMapConfig& config);
  int cellsX() const { return config_.cells_x; }
  int cellsY() const { return config_.cells_y; }
  double resolutionM() const { return config_.resolution_m; }
  // World (x, y) of the map's corner: cell (0, 0) spans [origin, origin + resolution).
  Eigen::Vector2d origin() const { return corner_.cast<double>() * config_.resolution_m; }

  // Places the map so that the cell holding `centre_xy` is in its middle. Moves by whole cells; cells
  // that leave are forgotten, cells that enter start unknown. Returns the number of cells cleared.
  int moveTo(const Eigen::Vector2d& centre_xy);
  void clear();

  // Fuses points in the map's frame (x, y on the grid, z up). sensor_xyz is where they were seen from
  // (for the range-dependent variance). Points outside the grid or not finite are skipped; returns the
  // number fused.
  int addPoints(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& sensor_xyz);
  int addPoint(const Eigen::Vector3f& p, float variance_m2);

  // The same in two steps, for callers that split the work: where a point lands in storage (-1 outside),
  // then the fusion of one height into one storage cell (returns 1 when fused, 0 when gated out). Cells
  // in different storage rows are independent, so threads may fuse disjoint row bands concurrently.
  long storageIndexOf(float x, float y) const {
    const int ix = fastFloor(x * inv_resolution_f_) - corner_.x(), iy = fastFloor(y * inv_resolution_f_) - corner_.y();
    if (ix < 0 || iy < 0 || ix >= config_.cells_x || iy >= config_.cells_y) return -1;
    return static_cast<long>(storage(ix, iy));
  }
  // What storageIndexOf reads, as plain values, for callers that compute it themselves a vector of points
  // at a time (the terrain mapper's point kernel).
  struct StorageLayout {
    float inv_resolution;  // cells per metre
    int corner_x, corner_y;  // global cell of logical cell (0, 0)
    int cells_x, cells_y;
    int storage_x0, storage_y0;  // storage column and row of logical cell (0, 0)
  };
  StorageLayout storageLayout() const {
    return {inv_resolution_f_, corner_.x(), corner_.y(), config_.cells_x, config_.cells_y, storage_x0_, storage_y0_};
  }
  int fuseAt(size_t s, float z, float variance_m2);
  // Marks the start of a frame's points (for the rejection count). addPoints calls it.
  void beginFrame() { ++frame_; }

  // Logical cell (ix along x, iy along y) from a world point; false outside.
  bool cellOf(double x, double y, int* ix, int* iy) const;
  // Cell values by logical index; height NaN where unknown.
  float height(int ix, int iy) const { return cells_[storage(ix, iy)].height; }
  float variance(int ix, int iy) const { return cells_[storage(ix, iy)].variance; }
  uint16_t count(int ix, int iy) const { return cells_[storage(ix, iy)].count; }

  // The grid in logical order as images (row = iy, column = ix), written into caller buffers that are
  // reused from call to call: CV_32FC1 heights (NaN unknown) and variances. `also` (may be null) gets the
  // heights too, from the same pass (cheaper than copying the first image).
  void copyHeights(cv::Mat* heights, cv::Mat* also = nullptr) const;
  void copyVariances(cv::Mat* variances) const;

  // A second layer rolled with the map: the last filtered heights, which the hole filler reads as its
  // "previous frame" (it must stay in the same logical order as the cells it fills). Written from and read
  // into logical-order images of the grid's size.
  void storeFiltered(const cv::Mat& filtered);
  void copyFiltered(cv::Mat* filtered) const;

 private:
  // For logical indices inside the grid: one conditional subtraction per axis, no division (this runs for
  // every fused point).
  size_t storage(int ix, int iy) const {
    int sx = ix + storage_x0_, sy = iy + storage_y0_;
    if (sx >= config_.cells_x) sx -= config_.cells_x;
    if (sy >= config_.cells_y) sy -= config_.cells_y;
    return static_cast<size_t>(sy) * config_.cells_x + sx;
  }
  void setCorner(const Eigen::Vector2i& corner);
  static int wrap(int i, int n) { return ((i % n) + n) % n; }
  void clearCell(size_t s);
  template <typename Get>
  void copyLayer(const Get& get, cv::Mat* image, cv::Mat* also = nullptr) const;

  HeightMapConfig config_;
  Eigen::Vector2i corner_ = Eigen::Vector2i::Zero();  // global cell index of logical cell (0, 0)
  int storage_x0_ = 0, storage_y0_ = 0;               // its storage column and row: wrap(corner_)
  double inv_resolution_ = 200.0;
  float inv_resolution_f_ = 200.0f;
  // One cell's state in one 12-byte record: fusing a point touches one cache line, not five arrays.
  struct Cell {
    float height;
    float variance;
    uint16_t count;
    uint8_t rejections;       // frames in a row with lower points dropped
    uint8_t rejection_frame;  // the frame (mod 256) of the last count
  };
  std::vector<Cell> cells_;
  std::vector<float> filtered_;
  uint8_t frame_ = 0;
};

// Inline: called once per fused point (300k a frame).
inline int HeightMap::fuseAt(size_t s, float z, float variance_m2) {
  Cell& c = cells_[s];
  if (c.count == 0) {
    c.height = z;
    c.variance = variance_m2;
    c.count = 1;
    return 1;
  }
  const float diff = z - c.height;
  // The gate |diff| > g sqrt(var + v), squared: no square root per point.
  const float g = static_cast<float>(config_.gate_sigmas);
  if (diff * diff > g * g * (c.variance + variance_m2)) {
    if (diff < 0.0f) {
      if (c.rejection_frame != frame_ || c.rejections == 0) {
        c.rejection_frame = frame_;
        ++c.rejections;
      }
      if (c.rejections < config_.max_rejections) return 0;
    }
    // Higher than the estimate allows (or lower, frame after frame): the terrain changed, or the cell saw
    // only one side of an edge. Restart.
    c.height = z;
    c.variance = variance_m2;
    c.count = 1;
    c.rejections = 0;
    return 1;
  }
  c.rejections = 0;
  // One-dimensional Kalman update of the height.
  const float k = c.variance / (c.variance + variance_m2);
  c.height += k * diff;
  c.variance = std::max(static_cast<float>(config_.min_variance_m2), (1.0f - k) * c.variance);
  if (c.count < 0xFFFF) ++c.count;
  return 1;
}

}  // namespace stm
