#include "stereo_terrain_mapping/core/calibration/calibration_scene.h"

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/head/camera_head.h"

namespace stm {

CalibrationScene makeCalibrationScene(const CalibrationSceneConfig& config) {
  CalibrationScene scene;
  const CameraHead head;
  const double tilt = 25.0 * M_PI / 180.0;
  scene.T_base_ref = head.config().T_base_ptu_base * head.T_ptu_base_ptu_pan(0.0) * head.T_ptu_pan_ptu_tilt(tilt);
  const Eigen::Isometry3d T_ref_left = head.config().T_ptu_tilt_camera * head.config().T_camera_left_optical;
  const Eigen::Isometry3d T_ref_right = head.config().T_ptu_tilt_camera * head.config().T_camera_right_optical;
  for (CameraModel* m : {&scene.left, &scene.right}) {
    m->fx = 402.5;
    m->fy = 398.0;
    m->x0 = 0.5 * config.width + 3.2;
    m->y0 = 0.5 * config.height - 2.1;
    m->distortion[0] = -0.08;   // k1: a wide-angle lens' barrel
    m->distortion[1] = 0.012;   // k2
    m->distortion[5] = 0.0008;  // p1
    m->distortion[6] = -0.0005; // p2
  }
  scene.right.fx = 401.0;
  scene.right.x0 += 1.5;
  scene.left.setPose(T_ref_left);
  scene.right.setPose(T_ref_right);

  std::mt19937 rng(config.seed);
  std::normal_distribution<double> noise(0.0, config.pixel_noise);
  const Eigen::Isometry3d T_ref_base = scene.T_base_ref.inverse();
  for (int i = 0; i < config.samples; ++i) {
    const double s = 2.0 * M_PI * i / config.samples;
    // Incommensurate frequencies fill the box instead of retracing one curve.
    const Eigen::Vector3d p = config.centre + config.half_extent.cwiseProduct(
                                                  Eigen::Vector3d(std::sin(3.0 * s), std::sin(5.0 * s + 0.7), std::sin(7.0 * s + 1.3)));
    CalibrationSample sample;
    sample.p_ref = T_ref_base * p;
    if (!scene.left.project(sample.p_ref, &sample.uv_left) || !scene.right.project(sample.p_ref, &sample.uv_right)) continue;
    const auto inside = [&](const Eigen::Vector2d& uv) {
      return uv.x() >= 0 && uv.y() >= 0 && uv.x() < config.width && uv.y() < config.height;
    };
    if (!inside(sample.uv_left) || !inside(sample.uv_right)) continue;
    sample.uv_left += Eigen::Vector2d(noise(rng), noise(rng));
    sample.uv_right += Eigen::Vector2d(noise(rng), noise(rng));
    scene.marker_base.push_back(p);
    scene.samples.push_back(sample);
  }
  return scene;
}

void renderMarker(const Eigen::Vector2d& centre, double radius_px, int width, int height, unsigned seed, cv::Mat* bgr) {
  // Ground: smoothed random grey, fixed per seed so that only the marker moves.
  cv::Mat noise(height / 8 + 1, width / 8 + 1, CV_8U);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 60, 200);
  cv::Mat grey;
  cv::resize(noise, grey, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
  cv::cvtColor(grey, *bgr, cv::COLOR_GRAY2BGR);
  const cv::Vec3d green(40.0, 190.0, 50.0);
  const int x0 = std::max(0, static_cast<int>(std::floor(centre.x() - radius_px - 1)));
  const int x1 = std::min(width - 1, static_cast<int>(std::ceil(centre.x() + radius_px + 1)));
  const int y0 = std::max(0, static_cast<int>(std::floor(centre.y() - radius_px - 1)));
  const int y1 = std::min(height - 1, static_cast<int>(std::ceil(centre.y() + radius_px + 1)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      int inside = 0;
      for (int sy = 0; sy < 4; ++sy)
        for (int sx = 0; sx < 4; ++sx) {
          const double dx = x - 0.375 + 0.25 * sx - centre.x(), dy = y - 0.375 + 0.25 * sy - centre.y();
          inside += dx * dx + dy * dy <= radius_px * radius_px ? 1 : 0;
        }
      if (!inside) continue;
      const double a = inside / 16.0;
      cv::Vec3b& p = bgr->at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uchar>(a * green[c] + (1.0 - a) * p[c]);
    }
  }
}

}  // namespace stm
