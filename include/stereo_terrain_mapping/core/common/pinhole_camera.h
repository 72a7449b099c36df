// Pinhole intrinsics of a rectified camera, shared by every core module.
#pragma once

#include <Eigen/Core>

namespace stm {

struct PinholeCamera {
  int width = 640;
  int height = 480;
  double fx = 400.0;
  double fy = 400.0;
  double cx = 319.5;  // pixel centres at integer coordinates: the image centre of 640 columns is 319.5
  double cy = 239.5;

  bool valid() const { return width > 0 && height > 0 && fx > 0.0 && fy > 0.0; }

  // Ray direction (not normalised, z = 1) through pixel (u, v) in the optical frame.
  Eigen::Vector3d ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }

  // Projects a point in the optical frame; returns false behind the camera.
  bool project(const Eigen::Vector3d& p_C, double* u, double* v) const {
    if (p_C.z() <= 1e-9) return false;
    *u = fx * p_C.x() / p_C.z() + cx;
    *v = fy * p_C.y() / p_C.z() + cy;
    return true;
  }

  // Scales the intrinsics for a pyramid level (factor 0.5 per level), keeping pixel-centre conventions.
  PinholeCamera scaled(double s) const {
    PinholeCamera c;
    c.width = static_cast<int>(width * s);
    c.height = static_cast<int>(height * s);
    c.fx = fx * s;
    c.fy = fy * s;
    c.cx = (cx + 0.5) * s - 0.5;
    c.cy = (cy + 0.5) * s - 0.5;
    return c;
  }
};

// A rectified stereo pair: both cameras share the intrinsics; the right camera sits baseline_m along +x of
// the left optical frame, so a point at depth Z appears at x_right = x_left - fx * baseline_m / Z.
struct StereoCamera {
  PinholeCamera left;
  double baseline_m = 0.12;
  // The rectified projections' principal-point difference, cx_left - cx_right, px: 0 when the pair is
  // rectified to zero disparity at infinity (cv::CALIB_ZERO_DISPARITY); else Z = f b / (d - doffs).
  double doffs_px = 0.0;

  double disparityFromDepth(double z_m) const { return left.fx * baseline_m / z_m + doffs_px; }
  double depthFromDisparity(double d_px) const { return left.fx * baseline_m / (d_px - doffs_px); }
};

}  // namespace stm
