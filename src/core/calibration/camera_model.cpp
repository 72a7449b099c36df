#include "stereo_terrain_mapping/core/calibration/camera_model.h"

#include "stereo_terrain_mapping/core/common/rotation.h"

namespace stm {

const std::array<const char*, CameraModel::kNumParams>& CameraModel::parameterNames() {
  static const std::array<const char*, kNumParams> names = {
      "x", "y", "z", "roll", "pitch", "yaw", "fx", "fy", "skew", "x0", "y0", "lx", "ly",
      "k1", "k2", "k3", "k4", "k5", "p1", "p2", "p3", "s1", "s2"};
  return names;
}

Eigen::Matrix<double, CameraModel::kNumParams, 1> CameraModel::toVector() const {
  Eigen::Matrix<double, kNumParams, 1> v;
  v << position, rpy, fx, fy, skew, x0, y0, lx, ly, distortion[0], distortion[1], distortion[2], distortion[3],
      distortion[4], distortion[5], distortion[6], distortion[7], distortion[8], distortion[9];
  return v;
}

CameraModel CameraModel::fromVector(const Eigen::Matrix<double, kNumParams, 1>& v) {
  CameraModel m;
  m.position = v.segment<3>(0);
  m.rpy = v.segment<3>(3);
  m.fx = v[6];
  m.fy = v[7];
  m.skew = v[8];
  m.x0 = v[9];
  m.y0 = v[10];
  m.lx = v[11];
  m.ly = v[12];
  for (int i = 0; i < 10; ++i) m.distortion[i] = v[13 + i];
  return m;
}

Eigen::Isometry3d CameraModel::T_ref_camera() const { return transformFromXyzRpy(position, rpy); }

void CameraModel::setPose(const Eigen::Isometry3d& T) {
  position = T.translation();
  const Eigen::Matrix3d R = T.linear();
  // REP-103 rpy of R = Rz(yaw) Ry(pitch) Rx(roll).
  rpy.y() = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  rpy.x() = std::atan2(R(2, 1), R(2, 2));
  rpy.z() = std::atan2(R(1, 0), R(0, 0));
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& xn) const {
  const auto& d = distortion;
  const double x = xn.x() - lx, y = xn.y() - ly;
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d[0] + r2 * (d[1] + r2 * (d[2] + r2 * (d[3] + r2 * d[4]))));
  const double profile = 1.0 + d[7] * r2;
  const double dx = x * radial + profile * (2.0 * d[5] * x * y + d[6] * (r2 + 2.0 * x * x)) + d[8] * r2;
  const double dy = y * radial + profile * (d[5] * (r2 + 2.0 * y * y) + 2.0 * d[6] * x * y) + d[9] * r2;
  return {dx + lx, dy + ly};
}

bool CameraModel::project(const Eigen::Vector3d& p_ref, Eigen::Vector2d* uv) const {
  const Eigen::Vector3d p = T_ref_camera().inverse() * p_ref;
  if (p.z() <= 1e-6) return false;
  const Eigen::Vector2d xd = distort({p.x() / p.z(), p.y() / p.z()});
  *uv = Eigen::Vector2d(fx * xd.x() + skew * xd.y() + x0, fy * xd.y() + y0);
  return true;
}

bool CameraModel::isPlumbBob() const {
  return lx == 0.0 && ly == 0.0 && distortion[3] == 0.0 && distortion[4] == 0.0 && distortion[7] == 0.0 &&
         distortion[8] == 0.0 && distortion[9] == 0.0;
}

}  // namespace stm
