// One camera as the paper's calibration models it (section V-A): its pose in the reference frame, a pinhole
// with skew, and Brown's lens distortion about a lens centre that need not be the principal point.
//
// The ten distortion parameters, on normalised coordinates (x, y) taken about the lens centre (lx, ly),
// r^2 = x^2 + y^2:
//   radial       k1..k5: x * (1 + k1 r^2 + k2 r^4 + k3 r^6 + k4 r^8 + k5 r^10)
//   decentering  p1, p2, with Brown's radial profile p3: (1 + p3 r^2) * (2 p1 x y + p2 (r^2 + 2 x^2)), and
//                (1 + p3 r^2) * (p1 (r^2 + 2 y^2) + 2 p2 x y) for y
//   thin prism   s1, s2: + s1 r^2 for x, + s2 r^2 for y
// With lx = ly = k4 = k5 = p3 = s1 = s2 = 0 it is OpenCV's (and ROS's plumb_bob) k1 k2 p1 p2 k3 model.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace stm {

struct CameraModel {
  // Pose of the camera's optical frame (z forward, x right, y down) in the reference frame: translation
  // and REP-103 roll, pitch, yaw.
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
  double fx = 400.0, fy = 400.0, skew = 0.0;  // px
  double x0 = 320.0, y0 = 240.0;               // principal point, px
  double lx = 0.0, ly = 0.0;                   // lens (distortion) centre, normalised units from the optical axis
  std::array<double, 10> distortion{};         // k1 k2 k3 k4 k5 p1 p2 p3 s1 s2

  static constexpr int kNumParams = 23;  // 6 pose + 7 intrinsics + 10 distortion
  static const std::array<const char*, kNumParams>& parameterNames();
  Eigen::Matrix<double, kNumParams, 1> toVector() const;
  static CameraModel fromVector(const Eigen::Matrix<double, kNumParams, 1>& v);

  Eigen::Isometry3d T_ref_camera() const;
  void setPose(const Eigen::Isometry3d& T_ref_camera);
  // Pixel of a point in the reference frame; false when it lies behind the camera.
  bool project(const Eigen::Vector3d& p_ref, Eigen::Vector2d* uv) const;
  // Distorted normalised coordinates of undistorted ones.
  Eigen::Vector2d distort(const Eigen::Vector2d& xn) const;
  // True when only OpenCV's k1 k2 p1 p2 k3 (and skew in K) are non-zero: camera_info's plumb_bob holds it.
  bool isPlumbBob() const;
};

// Indices into CameraModel's parameter vector.
namespace cam_param {
enum : int {
  kX, kY, kZ, kRoll, kPitch, kYaw, kFx, kFy, kSkew, kX0, kY0, kLx, kLy,
  kK1, kK2, kK3, kK4, kK5, kP1, kP2, kP3, kS1, kS2
};
}  // namespace cam_param

}  // namespace stm
