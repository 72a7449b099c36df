// Roll and pitch from the accelerometer, for IMUs that give no orientation (REP-145: covariance[0] = -1;
// EuRoC's ADIS16448 and most bare MEMS parts): averaged over a short window, the specific force of a body
// that is still, or whose motion averages out over the window (a trot over half a second), is gravity's
// reaction, +g along "up" in the sensor frame. Accuracy: the accelerometer's bias over g (0.1 m/s^2 is
// 0.6 deg) plus the window's noise over sqrt(samples) (0.02 m/s^2 a sample, 100 samples: 0.01 deg).
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Geometry>

namespace stm {

struct GravityEstimate {
  bool ok = false;
  Eigen::Vector3d up_sensor = Eigen::Vector3d::UnitZ();  // unit vector, sensor frame
  double norm_m_s2 = 0.0;          // of the mean specific force
  double spread_m_s2 = 0.0;        // standard deviation of the samples' norms: motion within the window
  size_t samples = 0;
};

// The mean specific force of the samples as "up". Refuses (ok false) fewer than min_samples, a mean whose
// norm is more than max_norm_error_m_s2 from 9.81 (free fall, a wrong unit) or samples spread by more than
// max_spread_m_s2 (the body was accelerating).
GravityEstimate estimateGravity(const std::vector<Eigen::Vector3d>& accelerations_sensor, size_t min_samples = 20,
                                double max_norm_error_m_s2 = 1.0, double max_spread_m_s2 = 1.5);

// A rotation R_world_sensor with world z up (the estimate's up) and an arbitrary yaw: the one nearest the
// identity about z (the minimal rotation taking up_sensor to z).
Eigen::Matrix3d levelRotation(const GravityEstimate& gravity);

}  // namespace stm
