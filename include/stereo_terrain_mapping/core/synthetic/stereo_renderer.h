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

  // What real cameras add (all off by default; withRealCameraEffects() turns on a typical machine-vision
  // pair's), in the order the light meets them: vignetting, the fraction of brightness lost in the image's
  // corners (falling off with the squared distance from the centre); optical blur, a Gaussian of this sigma;
  // then the sensor: shot noise, its variance this many grey levels per grey level of signal (on top of
  // noise_sigma's read noise); and a residual rectification error, the right image this many rows lower
  // than a perfect rectification would put it.
  double vignetting = 0.0;
  double blur_sigma_px = 0.0;
  double shot_noise = 0.0;
  double right_row_error_px = 0.0;
};

// config with a real pair's effects on: 30 % vignetting, 0.8 px blur, shot noise 0.05 (3.5 grey levels of
// noise at 200 with the read noise), a 0.2 px rectification error, and the right camera exposed darker
// still (gain 0.8, offset 15).
RendererConfig withRealCameraEffects(RendererConfig config);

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
  void renderView(const Eigen::Isometry3d& T_map_cam, double gain, double offset, double row_shift_px,
                  uint64_t noise_seed, cv::Mat* image, cv::Mat* depth) const;

  const TerrainScene& scene_;
  RendererConfig config_;
  Eigen::Vector3d light_unit_;
};

}  // namespace stm
