#include "stereo_terrain_mapping/core/synthetic/stereo_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

namespace stm {

StereoRenderer::StereoRenderer(const TerrainScene& scene, const RendererConfig& config)
    : scene_(scene), config_(config), light_unit_(config.light_dir_map.normalized()) {}

double StereoRenderer::castRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range_m) const {
  // Rays only descend onto a height field; a ray at or above the horizon misses.
  if (d.z() > -1e-6) return -1.0;
  const double z_top = scene_.maxHeight() + 1e-4, z_bottom = scene_.minHeight() - 1e-4;
  double t = o.z() > z_top ? (o.z() - z_top) / -d.z() : 0.0;
  const double t_end = std::min(max_range_m, (o.z() - z_bottom) / -d.z() + 1e-4);
  const double horiz = std::max(std::hypot(d.x(), d.y()), 1e-9);
  const double cell = scene_.config().cell_m;
  const double fine = std::min(0.7 * cell / horiz, 4.0 * cell);
  double skip[TerrainScene::kLevels];
  for (int k = 0; k < TerrainScene::kLevels; ++k) skip[k] = scene_.blockSizeM(k) / horiz;

  auto above = [&](double tt) {
    return o.z() + tt * d.z() - scene_.height(o.x() + tt * d.x(), o.y() + tt * d.y());
  };
  // Walk the max pyramid: try the current level's skip; on success go one level coarser, on failure one
  // finer; below the finest level take a fine step and test the surface itself.
  int level = TerrainScene::kLevels - 1;
  double f_t = o.z() + t * d.z() - scene_.height(o.x() + t * d.x(), o.y() + t * d.y());
  while (t < t_end) {
    if (level >= 0) {
      const double t_next = t + skip[level];
      const double bound = scene_.blockMaxHeight(level, o.x() + t * d.x(), o.y() + t * d.y());
      if (o.z() + t_next * d.z() > bound) {
        t = t_next;
        f_t = -1.0;  // unknown; only needed once fine stepping starts again
        if (level < TerrainScene::kLevels - 1) ++level;
      } else {
        --level;
      }
      continue;
    }
    if (f_t < 0.0) f_t = above(t);
    const double t_next = t + fine;
    const double f_next = above(t_next);
    if (f_next <= 0.0) {
      // Regula falsi between an above-surface and a below-surface sample: the surface is bilinear within a
      // cell, so a few iterations reach micrometres.
      double lo = t, hi = t_next, f_lo = f_t, f_hi = f_next;
      for (int i = 0; i < 4; ++i) {
        const double mid = lo + (hi - lo) * f_lo / (f_lo - f_hi);
        const double f_mid = above(mid);
        if (f_mid > 0.0) {
          lo = mid;
          f_lo = f_mid;
        } else {
          hi = mid;
          f_hi = f_mid;
        }
        if (hi - lo < 1e-6) break;
      }
      return f_lo - f_hi > 0.0 ? lo + (hi - lo) * f_lo / (f_lo - f_hi) : 0.5 * (lo + hi);
    }
    t = t_next;
    f_t = f_next;
    level = 0;  // after a fine step, try the finest skip again
  }
  return -1.0;
}

double StereoRenderer::radiance(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d n = scene_.normal(p.x(), p.y());
  const double shading = config_.ambient + (1.0 - config_.ambient) * std::max(0.0, n.dot(light_unit_));
  return 230.0 * scene_.albedo(p.x(), p.y(), p.z()) * shading;
}

void StereoRenderer::renderView(const Eigen::Isometry3d& T_map_cam, double gain, double offset, double row_shift_px,
                                uint64_t noise_seed, cv::Mat* image, cv::Mat* depth) const {
  const PinholeCamera& cam = config_.camera;
  // The light that reaches the sensor, in grey levels, before noise and quantisation.
  cv::Mat signal(cam.height, cam.width, CV_64FC1);
  if (depth) depth->create(cam.height, cam.width, CV_32FC1);
  const Eigen::Matrix3d R = T_map_cam.linear();
  const Eigen::Vector3d o = T_map_cam.translation();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Vignetting: 1 - v (r / r_corner)^2.
  const double r_corner2 = std::pow(0.5 * cam.width, 2) + std::pow(0.5 * cam.height, 2);
  cv::parallel_for_(cv::Range(0, cam.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      double* row = signal.ptr<double>(v);
      float* depth_row = depth ? depth->ptr<float>(v) : nullptr;
      for (int u = 0; u < cam.width; ++u) {
        // A row error renders what a perfectly rectified camera sees row_shift_px rows higher.
        const Eigen::Vector3d ray_C = cam.ray(u, v - row_shift_px);
        const double ray_norm = ray_C.norm();
        const Eigen::Vector3d dir = R * (ray_C / ray_norm);
        const double t = castRay(o, dir);
        double value = 0.0;
        if (t > 0.0) {
          value = gain * radiance(o + t * dir);
          if (config_.vignetting > 0.0)
            value *= 1.0 - config_.vignetting * (std::pow(u - cam.cx, 2) + std::pow(v - cam.cy, 2)) / r_corner2;
          value += offset;
          if (depth_row) depth_row[u] = static_cast<float>(t / ray_norm);  // optical z = range / |ray(z=1)|
        } else if (depth_row) {
          depth_row[u] = nan;
        }
        row[u] = value;
      }
    }
  });
  if (config_.blur_sigma_px > 0.0) cv::GaussianBlur(signal, signal, cv::Size(0, 0), config_.blur_sigma_px);
  image->create(cam.height, cam.width, CV_8UC1);
  cv::parallel_for_(cv::Range(0, cam.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      // One generator per row, seeded by (frame, camera, row): output independent of the thread split.
      std::mt19937 rng(static_cast<uint32_t>(noise_seed * 1000003ULL + static_cast<uint64_t>(v) * 7919ULL));
      std::normal_distribution<double> noise(0.0, 1.0);
      const double* row = signal.ptr<double>(v);
      uint8_t* img_row = image->ptr<uint8_t>(v);
      for (int u = 0; u < cam.width; ++u) {
        const double sigma = config_.shot_noise > 0.0
                                 ? std::sqrt(config_.noise_sigma * config_.noise_sigma + config_.shot_noise * std::max(0.0, row[u]))
                                 : config_.noise_sigma;
        const double value = row[u] + sigma * noise(rng);
        img_row[u] = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
  });
}

StereoFrame StereoRenderer::render(const Eigen::Isometry3d& T_map_left, const Eigen::Isometry3d& T_map_right,
                                   uint64_t frame_index) const {
  StereoFrame f;
  const uint64_t base = (static_cast<uint64_t>(config_.seed) << 32) ^ (frame_index * 2);
  renderView(T_map_left, config_.left_gain, config_.left_offset, 0.0, base, &f.left, &f.depth);
  renderView(T_map_right, config_.right_gain, config_.right_offset, config_.right_row_error_px, base + 1, &f.right,
             nullptr);
  return f;
}

RendererConfig withRealCameraEffects(RendererConfig config) {
  config.vignetting = 0.3;
  config.blur_sigma_px = 0.8;
  config.shot_noise = 0.05;
  config.right_row_error_px = 0.2;
  config.right_gain = 0.8;
  config.right_offset = 15.0;
  return config;
}

}  // namespace stm
