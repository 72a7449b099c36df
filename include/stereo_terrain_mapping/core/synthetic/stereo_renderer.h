// Ray-cast renderer of a rectified stereo pair over a height-field terrain, with ground-truth depth.
#pragma once

#include <cstdint>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"
#include "stereo_terrain_mapping/core/synthetic/terrain_scene.h"

namespace stm {

struct RendererConfig {
  PinholeCamera camera;  // both cameras of the rectified pair
  double noise_sigma = 1.5;  // grey levels, independent per pixel and camera
  // Photometric model: I = gain * 230 * albedo * shading + offset. The right camera is darker and offset,
  // as two real cameras' auto exposure would leave them, so raw-intensity matching is penalised.
  double left_gain = 1.0, left_offset = 0.0;
  double right_gain = 0.85, right_offset = 12.0;
  Eigen::Vector3d light_dir_map{0.35, 0.25, 1.0};  // towards the light; normalised on use
  double ambient = 0.35;
  uint32_t seed = 1;
};

struct StereoFrame {
  cv::Mat left;        // CV_8UC1
  cv::Mat right;       // CV_8UC1
  cv::Mat depth;       // CV_32FC1, left optical z in metres, NaN where no surface was hit
};

class StereoRenderer {
 public:
  StereoRenderer(const TerrainScene& scene, const RendererConfig& config);

  const RendererConfig& config() const { return config_; }

  // Renders both views. `frame_index` seeds the image noise, so a frame renders identically every time.
  StereoFrame render(const Eigen::Isometry3d& T_map_left, const Eigen::Isometry3d& T_map_right,
                     uint64_t frame_index) const;

  // Distance along the (unit) ray to the terrain, or a negative value when it misses within max_range_m.
  double castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir_unit, double max_range_m = 12.0) const;

  // Noise-free intensity model before gain and offset, for a surface point: 230 * albedo * shading.
  double radiance(const Eigen::Vector3d& p_map) const;

 private:
  void renderView(const Eigen::Isometry3d& T_map_cam, double gain, double offset, uint64_t noise_seed,
                  cv::Mat* image, cv::Mat* depth) const;

  const TerrainScene& scene_;
  RendererConfig config_;
  Eigen::Vector3d light_unit_;
};

}  // namespace stm
