// Terrain scenes for the synthetic sequence: a height field z = h(x, y) in the map frame (metres), sampled
// on a fine grid, with a procedural albedo. Seeded and deterministic.
#pragma once

#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/synthetic/value_noise.h"

namespace stm {

enum class SceneType { kFlat, kStairs, kSteppingStones, kRocks };

// Parses "flat", "stairs", "stepping_stones" (or "stones"), "rocks"; throws std::invalid_argument otherwise.
SceneType sceneTypeFromString(const std::string& name);
std::string toString(SceneType type);

struct SceneConfig {
  SceneType type = SceneType::kStairs;
  uint32_t seed = 1;
  // Extent of the height grid in the map frame; outside it the height of the nearest border cell holds.
  double x_min_m = -1.5;
  double x_max_m = 12.0;
  double y_min_m = -3.0;
  double y_max_m = 3.0;
  double cell_m = 0.0025;  // 2.5 mm: finer than the 5 mm height map, so the ground truth is not aliased
  // Stairs: first riser at stairs_start_m ahead of the start, num_steps risers.
  double stairs_start_m = 1.6;
  int stairs_steps = 4;
  double stairs_rise_m = 0.12;
  double stairs_tread_m = 0.32;
  // A flight of finite width on flat ground (|y| <= width / 2), as outdoor stairs are: its ends are in view,
  // and without them the depth could not tell where along the edges the camera is (ICP would slide).
  double stairs_width_m = 1.4;
  double stairs_landing_m = 1.0;  // flat top beyond the last riser, free of rocks
  int stairs_side_rocks = 220;    // drawn like the rocks scene's; none on the flight (or within 0.1 m) or landing
  // Stepping stones: flat-topped blocks on the ground.
  double stones_start_m = 1.2;
  double stones_height_min_m = 0.10;
  double stones_height_max_m = 0.15;
  // Rocks: Gaussian bumps plus fine roughness.
  int rocks_count = 220;
  double rocks_height_max_m = 0.10;
};

class TerrainScene {
 public:
  explicit TerrainScene(const SceneConfig& config);

  const SceneConfig& config() const { return config_; }

  // Bilinear height at (x, y), metres.
  double height(double x, double y) const;
  // A max pyramid for the ray caster: at level k (0 = finest) blocks of 2 * 4^k cells hold the maximum height
  // over the block containing (x, y) and its 8 neighbours, so a ray that stays above that bound can skip up
  // to one block horizontally in a single step.
  static constexpr int kLevels = 4;
  double blockMaxHeight(int level, double x, double y) const;
  double blockSizeM(int level) const { return config_.cell_m * blockCells(level); }
  static int blockCells(int level) { return 2 << (2 * level); }
  double minHeight() const { return min_h_; }
  double maxHeight() const { return max_h_; }

  // Unit surface normal from the height gradient.
  Eigen::Vector3d normal(double x, double y) const;
  // Albedo in [0, 1]; z shifts the texture so that vertical faces (stair risers) are textured too. Read
  // bilinearly from a grid precomputed at the height grid's cell size: the procedural noise costs ~170 ns a
  // sample, the lookup a few.
  float albedo(double x, double y, double z) const;
  // The procedural albedo itself, at a texture coordinate.
  float proceduralAlbedo(double u, double v) const { return noise_.albedo(u, v); }

  // Ground-truth height map (CV_32FC1) sampled at cell centres: column c runs along x, row r along y, and
  // cell (r, c) is centred at (x0 + (c + 0.5) cell_m, y0 + (r + 0.5) cell_m).
  cv::Mat heightMap(double x0, double y0, double size_x_m, double size_y_m, double cell_m) const;

 private:
  void build();
  // Gaussian bumps at random places where allowed(x, y) holds (the rocks scene's, used by stairs too).
  void addRocks(std::mt19937& rng, int count, const std::function<bool(double, double)>& allowed);
  void buildBlocks();
  void buildTexture();
  double cellHeight(int ix, int iy) const;

  SceneConfig config_;
  ValueNoise noise_;
  double inv_cell_ = 400.0;
  int nx_ = 0, ny_ = 0;
  // Stored column-major, ix * ny_ + iy: the camera looks along +x, so one image row walks along y and
  // stays within a few cache lines.
  std::vector<float> h_;
  int tnx_ = 0, tny_ = 0;   // albedo grid, column-major like h_, extended by kTextureMarginM in +x and +y
  std::vector<float> albedo_;
  static constexpr double kTextureMarginM = 0.6;
  struct BlockLevel {
    int nx = 0, ny = 0;
    std::vector<float> max;  // dilated block maxima, row-major
  };
  BlockLevel levels_[kLevels];
  double min_h_ = 0.0, max_h_ = 0.0;
};

}  // namespace stm
