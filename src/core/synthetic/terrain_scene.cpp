#include "stereo_terrain_mapping/core/synthetic/terrain_scene.h"

#include "stereo_terrain_mapping/core/common/fast_math.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include <opencv2/core/utility.hpp>

namespace stm {

SceneType sceneTypeFromString(const std::string& name) {
  if (name == "flat") return SceneType::kFlat;
  if (name == "stairs") return SceneType::kStairs;
  if (name == "stepping_stones" || name == "stones") return SceneType::kSteppingStones;
  if (name == "rocks") return SceneType::kRocks;
  throw std::invalid_argument("unknown scene '" + name + "' (expected flat, stairs, stepping_stones or rocks)");
}

std::string toString(SceneType type) {
  switch (type) {
    case SceneType::kFlat: return "flat";
    case SceneType::kStairs: return "stairs";
    case SceneType::kSteppingStones: return "stepping_stones";
    case SceneType::kRocks: return "rocks";
  }
  return "unknown";
}

TerrainScene::TerrainScene(const SceneConfig& config) : config_(config), noise_(config.seed * 7919U + 13U) {
  if (config_.cell_m <= 0.0 || config_.x_max_m <= config_.x_min_m || config_.y_max_m <= config_.y_min_m)
    throw std::invalid_argument("SceneConfig: empty extent or non-positive cell size");
  inv_cell_ = 1.0 / config_.cell_m;
  nx_ = static_cast<int>(std::ceil((config_.x_max_m - config_.x_min_m) / config_.cell_m)) + 1;
  ny_ = static_cast<int>(std::ceil((config_.y_max_m - config_.y_min_m) / config_.cell_m)) + 1;
  h_.assign(static_cast<size_t>(nx_) * ny_, 0.0f);
  build();
  buildBlocks();
  buildTexture();
}

void TerrainScene::buildTexture() {
  const int margin = static_cast<int>(std::ceil(kTextureMarginM * inv_cell_));
  tnx_ = nx_ + margin;
  tny_ = ny_ + margin;
  albedo_.resize(static_cast<size_t>(tnx_) * tny_);
  const double x0 = config_.x_min_m, y0 = config_.y_min_m, cell = config_.cell_m;
  const int nx = tnx_, ny = tny_;
  cv::parallel_for_(cv::Range(0, nx), [&](const cv::Range& r) {
    for (int ix = r.start; ix < r.end; ++ix)
      for (int iy = 0; iy < ny; ++iy)
        albedo_[static_cast<size_t>(ix) * ny + iy] = noise_.albedo(x0 + ix * cell, y0 + iy * cell);
  });
}

float TerrainScene::albedo(double x, double y, double z) const {
  const double gx = (x + 0.71 * z - config_.x_min_m) * inv_cell_, gy = (y + 0.37 * z - config_.y_min_m) * inv_cell_;
  const int ix = std::clamp(fastFloor(gx), 0, tnx_ - 2), iy = std::clamp(fastFloor(gy), 0, tny_ - 2);
  const float tx = static_cast<float>(std::clamp(gx - ix, 0.0, 1.0)), ty = static_cast<float>(std::clamp(gy - iy, 0.0, 1.0));
  const float* c0 = &albedo_[static_cast<size_t>(ix) * tny_ + iy];
  const float* c1 = c0 + tny_;
  const float a = c0[0] + (c1[0] - c0[0]) * tx;
  const float b = c0[1] + (c1[1] - c0[1]) * tx;
  return a + (b - a) * ty;
}

void TerrainScene::addRocks(std::mt19937& rng, int count, const std::function<bool(double, double)>& allowed) {
  const SceneConfig& c = config_;
  auto at = [this](int ix, int iy) -> float& { return h_[static_cast<size_t>(ix) * ny_ + iy]; };
  auto x_of = [&c](int ix) { return c.x_min_m + ix * c.cell_m; };
  auto y_of = [&c](int iy) { return c.y_min_m + iy * c.cell_m; };
  auto ix_of = [&](double x) { return std::clamp(static_cast<int>(std::lround((x - c.x_min_m) / c.cell_m)), 0, nx_ - 1); };
  auto iy_of = [&](double y) { return std::clamp(static_cast<int>(std::lround((y - c.y_min_m) / c.cell_m)), 0, ny_ - 1); };
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    const double xc = 0.6 + (c.x_max_m - 1.0 - 0.6) * u01(rng);
    const double yc = -2.0 + 4.0 * u01(rng);
    const double sigma = 0.04 + 0.10 * u01(rng);
    const double amp = c.rocks_height_max_m * (u01(rng) < 0.8 ? (0.3 + 0.7 * u01(rng)) : -0.5 * u01(rng));
    if (!allowed(xc, yc)) continue;
    const int x0 = ix_of(xc - 3 * sigma), x1 = ix_of(xc + 3 * sigma);
    const int y0 = iy_of(yc - 3 * sigma), y1 = iy_of(yc + 3 * sigma);
    const double inv2s2 = 1.0 / (2 * sigma * sigma);
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        const double dx = x_of(ix) - xc, dy = y_of(iy) - yc;
        at(ix, iy) += static_cast<float>(amp * std::exp(-(dx * dx + dy * dy) * inv2s2));
      }
  }
}

void TerrainScene::build() {
  const SceneConfig& c = config_;
  std::mt19937 rng(c.seed);
  auto at = [this](int ix, int iy) -> float& { return h_[static_cast<size_t>(ix) * ny_ + iy]; };
  auto x_of = [&c](int ix) { return c.x_min_m + ix * c.cell_m; };
  auto y_of = [&c](int iy) { return c.y_min_m + iy * c.cell_m; };
  auto ix_of = [&](double x) { return std::clamp(static_cast<int>(std::lround((x - c.x_min_m) / c.cell_m)), 0, nx_ - 1); };
  auto iy_of = [&](double y) { return std::clamp(static_cast<int>(std::lround((y - c.y_min_m) / c.cell_m)), 0, ny_ - 1); };

  switch (c.type) {
    case SceneType::kFlat:
      break;
    case SceneType::kStairs: {
      for (int ix = 0; ix < nx_; ++ix) {
        const double x = x_of(ix);
        const double k = x < c.stairs_start_m ? 0.0 : std::floor((x - c.stairs_start_m) / c.stairs_tread_m) + 1.0;
        const float z = static_cast<float>(std::min<double>(k, c.stairs_steps) * c.stairs_rise_m);
        for (int iy = 0; iy < ny_; ++iy) at(ix, iy) = std::fabs(y_of(iy)) <= 0.5 * c.stairs_width_m ? z : 0.0f;
      }
      // Rocks on the ground beside the flight and on the plateau a landing beyond its top, none on the flight
      // or the landing: terrain, not a lone staircase in a plane (whose top, a ridge along x, would leave
      // depth-only tracking nothing to measure forward motion against).
      const double top_end = c.stairs_start_m + c.stairs_steps * c.stairs_tread_m + c.stairs_landing_m;
      addRocks(rng, c.stairs_side_rocks, [&c, top_end](double x, double y) {
        return std::fabs(y) > 0.5 * c.stairs_width_m + 0.1 || x > top_end;
      });
      break;
    }
    case SceneType::kSteppingStones: {
      std::uniform_real_distribution<double> u01(0.0, 1.0);
      const double pitch = 0.36;
      for (double xc = c.stones_start_m; xc < c.x_max_m - 0.5; xc += pitch) {
        for (double yc = -1.26; yc <= 1.27; yc += pitch) {
          const double jx = (u01(rng) - 0.5) * 0.08, jy = (u01(rng) - 0.5) * 0.08;
          const double sx = 0.20 + 0.08 * u01(rng), sy = 0.20 + 0.08 * u01(rng);
          const double hz = c.stones_height_min_m + (c.stones_height_max_m - c.stones_height_min_m) * u01(rng);
          if (u01(rng) > 0.8) continue;  // some gaps, so the planner has to choose
          const int x0 = ix_of(xc + jx - sx / 2), x1 = ix_of(xc + jx + sx / 2);
          const int y0 = iy_of(yc + jy - sy / 2), y1 = iy_of(yc + jy + sy / 2);
          for (int iy = y0; iy <= y1; ++iy)
            for (int ix = x0; ix <= x1; ++ix) at(ix, iy) = std::max(at(ix, iy), static_cast<float>(hz));
        }
      }
      break;
    }
    case SceneType::kRocks: {
      addRocks(rng, c.rocks_count, [](double, double) { return true; });
      // Fine roughness, a few millimetres, everywhere except the robot's start area.
      for (int ix = 0; ix < nx_; ++ix)
        for (int iy = 0; iy < ny_; ++iy) {
          const double x = x_of(ix), y = y_of(iy);
          const double w = std::clamp((x - 0.3) / 0.3, 0.0, 1.0);
          at(ix, iy) += static_cast<float>(w * 0.004 * noise_.octave(x / 0.05, y / 0.05, 101));
        }
      break;
    }
  }
  const auto mm = std::minmax_element(h_.begin(), h_.end());
  min_h_ = *mm.first;
  max_h_ = *mm.second;
}

void TerrainScene::buildBlocks() {
  for (int level = 0; level < kLevels; ++level) {
    const int cells = blockCells(level);
    BlockLevel& L = levels_[level];
    L.nx = (nx_ + cells - 1) / cells;
    L.ny = (ny_ + cells - 1) / cells;
    std::vector<float> raw(static_cast<size_t>(L.nx) * L.ny, -1e9f);
    for (int ix = 0; ix < nx_; ++ix)
      for (int iy = 0; iy < ny_; ++iy) {
        float& b = raw[static_cast<size_t>(iy / cells) * L.nx + ix / cells];
        b = std::max(b, h_[static_cast<size_t>(ix) * ny_ + iy]);
      }
    // Dilate by one block: a step that moves at most one block horizontally stays inside the dilated region.
    L.max.assign(raw.size(), -1e9f);
    for (int by = 0; by < L.ny; ++by)
      for (int bx = 0; bx < L.nx; ++bx) {
        float m = -1e9f;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = std::clamp(bx + dx, 0, L.nx - 1), y = std::clamp(by + dy, 0, L.ny - 1);
            m = std::max(m, raw[static_cast<size_t>(y) * L.nx + x]);
          }
        L.max[static_cast<size_t>(by) * L.nx + bx] = m;
      }
  }
}

double TerrainScene::cellHeight(int ix, int iy) const {
  ix = std::clamp(ix, 0, nx_ - 1);
  iy = std::clamp(iy, 0, ny_ - 1);
  return h_[static_cast<size_t>(ix) * ny_ + iy];
}

double TerrainScene::height(double x, double y) const {
  const double gx = (x - config_.x_min_m) * inv_cell_, gy = (y - config_.y_min_m) * inv_cell_;
  const int ix = fastFloor(gx), iy = fastFloor(gy);
  const double tx = gx - ix, ty = gy - iy;
  if (ix >= 0 && iy >= 0 && ix + 1 < nx_ && iy + 1 < ny_) {
    const float* c0 = &h_[static_cast<size_t>(ix) * ny_ + iy];  // column ix, rows iy and iy + 1
    const float* c1 = c0 + ny_;
    const double a = c0[0] + (c1[0] - c0[0]) * tx;
    const double b = c0[1] + (c1[1] - c0[1]) * tx;
    return a + (b - a) * ty;
  }
  const double a = cellHeight(ix, iy) + (cellHeight(ix + 1, iy) - cellHeight(ix, iy)) * tx;
  const double b = cellHeight(ix, iy + 1) + (cellHeight(ix + 1, iy + 1) - cellHeight(ix, iy + 1)) * tx;
  return a + (b - a) * ty;
}

double TerrainScene::blockMaxHeight(int level, double x, double y) const {
  const BlockLevel& L = levels_[level];
  const double inv_size = inv_cell_ / blockCells(level);
  const int bx = std::clamp(fastFloor((x - config_.x_min_m) * inv_size), 0, L.nx - 1);
  const int by = std::clamp(fastFloor((y - config_.y_min_m) * inv_size), 0, L.ny - 1);
  return L.max[static_cast<size_t>(by) * L.nx + bx];
}

Eigen::Vector3d TerrainScene::normal(double x, double y) const {
  // Gradient of the bilinear patch of the cell that holds (x, y): one lookup instead of four.
  const double gx = (x - config_.x_min_m) * inv_cell_, gy = (y - config_.y_min_m) * inv_cell_;
  const int ix = fastFloor(gx), iy = fastFloor(gy);
  const double tx = gx - ix, ty = gy - iy;
  const double h00 = cellHeight(ix, iy), h10 = cellHeight(ix + 1, iy);
  const double h01 = cellHeight(ix, iy + 1), h11 = cellHeight(ix + 1, iy + 1);
  const double dhdx = ((h10 - h00) * (1 - ty) + (h11 - h01) * ty) * inv_cell_;
  const double dhdy = ((h01 - h00) * (1 - tx) + (h11 - h10) * tx) * inv_cell_;
  return Eigen::Vector3d(-dhdx, -dhdy, 1.0).normalized();
}

cv::Mat TerrainScene::heightMap(double x0, double y0, double size_x_m, double size_y_m, double cell_m) const {
  const int cols = static_cast<int>(std::lround(size_x_m / cell_m));
  const int rows = static_cast<int>(std::lround(size_y_m / cell_m));
  cv::Mat map(rows, cols, CV_32FC1);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      map.at<float>(r, c) = static_cast<float>(height(x0 + (c + 0.5) * cell_m, y0 + (r + 0.5) * cell_m));
  return map;
}

}  // namespace stm
