// The rotation a gyro measured between two instants: the IMU prior of the mapping's ICP.
#pragma once

#include <deque>

#include <Eigen/Geometry>

namespace stm {

class GyroIntegrator {
 public:
  // Keeps the last `history_s` seconds of samples.
  explicit GyroIntegrator(double history_s = 2.0) : history_s_(history_s) {}

  // Angular velocity in the IMU frame, rad/s. False (and ignored) when out of order or not finite.
  bool add(double t, const Eigen::Vector3d& omega);
  // Rotation of the IMU frame from t0 to t1 (R_imu(t0)^T R_imu(t1)): each sample's rate held until the
  // next (the last until t1). False unless samples cover [t0, t1] to within max_gap_s at both ends.
  bool rotationBetween(double t0, double t1, Eigen::Quaterniond* rotation, double max_gap_s = 0.05) const;
  void clearBefore(double t);
  void clear() { samples_.clear(); }
  size_t size() const { return samples_.size(); }

 private:
  struct Sample {
    double t;
    Eigen::Vector3d omega;
  };
  double history_s_;
  std::deque<Sample> samples_;
};

}  // namespace stm
