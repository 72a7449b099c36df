// The attitude filter for IMUs without an orientation: on a body that rolls, pitches, turns and sways as a
// trot does, roll and pitch follow the truth to within a fraction of a degree and yaw follows the gyro; a
// gap restarts it from the accelerometer; bad samples are ignored.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/attitude_filter.h"
#include "stereo_terrain_mapping/core/common/rotation.h"

namespace stm {
namespace {

// A trotting body: roll 2 deg at 1 Hz, pitch 1.5 deg at 2 Hz, turning at 0.3 rad/s, swaying sideways with
// 0.3 m/s^2 at 1 Hz and heaving with 0.5 m/s^2 at 2 Hz.
Eigen::Matrix3d R_world_body(double t) {
  return rotationFromRpy(0.035 * std::sin(2 * M_PI * t), 0.026 * std::sin(4 * M_PI * t + 0.7), 0.3 * t);
}
Eigen::Vector3d accelerationWorld(double t) {
  const Eigen::Vector3d y = R_world_body(t).col(1);
  return 0.3 * std::sin(2 * M_PI * t + 0.4) * Eigen::Vector3d(y.x(), y.y(), 0.0) +
         Eigen::Vector3d(0, 0, 0.5 * std::sin(4 * M_PI * t));
}

double tiltErrorDeg(const Eigen::Quaterniond& q, const Eigen::Matrix3d& R) {
  const Eigen::Vector3d up_est = q.conjugate() * Eigen::Vector3d::UnitZ(), up_true = R.transpose() * Eigen::Vector3d::UnitZ();
  return std::acos(std::min(1.0, up_est.dot(up_true))) * 180.0 / M_PI;
}

TEST(AttitudeFilter, FollowsATrottingBodysRollAndPitchAndTheGyrosYaw) {
  std::mt19937 rng(11);
  std::normal_distribution<double> gyro_noise(0.0, 0.003), accel_noise(0.0, 0.03);
  auto noise3 = [&rng](std::normal_distribution<double>& n) { return Eigen::Vector3d(n(rng), n(rng), n(rng)); };
  AttitudeFilter filter;
  const double dt = 0.005, h = 1e-5;  // 200 Hz
  double worst = 0.0, sum2 = 0.0;
  int n = 0;
  for (int k = 0; k <= 3000; ++k) {  // 15 s
    const double t = k * dt;
    const Eigen::Matrix3d R = R_world_body(t);
    const Eigen::AngleAxisd d(R_world_body(t - h).transpose() * R_world_body(t + h));
    const Eigen::Vector3d gyro = d.axis() * d.angle() / (2 * h) + noise3(gyro_noise);
    const Eigen::Vector3d accel = R.transpose() * (accelerationWorld(t) + Eigen::Vector3d(0, 0, 9.80665)) + noise3(accel_noise);
    ASSERT_TRUE(filter.update(t, gyro, accel));
    if (t < 5.0) continue;  // the start, from one accelerometer sample, settles within a few tau
    const double e = tiltErrorDeg(filter.orientation(), R);
    worst = std::max(worst, e);
    sum2 += e * e;
    ++n;
  }
  std::printf("roll and pitch error over 10 s: rms %.3f deg, worst %.3f deg\n", std::sqrt(sum2 / n), worst);
  EXPECT_LT(std::sqrt(sum2 / n), 0.3);
  EXPECT_LT(worst, 0.6);
  // Yaw: the turn of 0.3 rad/s for 15 s, from the gyro.
  const Eigen::Matrix3d E = filter.orientation().toRotationMatrix();
  const double yaw_true = std::atan2(R_world_body(15.0)(1, 0), R_world_body(15.0)(0, 0));
  const double yaw_est = std::atan2(E(1, 0), E(0, 0));
  const double yaw_start_truth = std::atan2(R_world_body(0.0)(1, 0), R_world_body(0.0)(0, 0));
  EXPECT_NEAR(std::remainder(yaw_est - (yaw_true - yaw_start_truth), 2 * M_PI), 0.0, 1.0 * M_PI / 180.0);
}

TEST(AttitudeFilter, StartsFromTheAccelerometerAndRestartsAfterAGap) {
  AttitudeFilter filter;
  const Eigen::Matrix3d R = rotationFromRpy(0.2, -0.3, 0.0);
  const Eigen::Vector3d still = R.transpose() * Eigen::Vector3d(0, 0, 9.80665);
  EXPECT_FALSE(filter.update(0.0, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.1, 0.0, 0.2)));  // free fall: no start
  EXPECT_FALSE(filter.initialised());
  ASSERT_TRUE(filter.update(0.01, Eigen::Vector3d::Zero(), still));
  EXPECT_LT(tiltErrorDeg(filter.orientation(), R), 1e-6);
  // Bad samples and time going back change nothing.
  const Eigen::Quaterniond before = filter.orientation();
  EXPECT_FALSE(filter.update(0.02, Eigen::Vector3d(NAN, 0, 0), still));
  EXPECT_FALSE(filter.update(0.005, Eigen::Vector3d(1, 0, 0), still));
  EXPECT_LT(before.angularDistance(filter.orientation()), 1e-12);
  // After a gap longer than max_dt_s the next sample sets the attitude again, whatever was integrated.
  const Eigen::Matrix3d R2 = rotationFromRpy(-0.1, 0.25, 0.0);
  ASSERT_TRUE(filter.update(1.0, Eigen::Vector3d(3, 0, 0), R2.transpose() * Eigen::Vector3d(0, 0, 9.80665)));
  EXPECT_LT(tiltErrorDeg(filter.orientation(), R2), 1e-6);
}

}  // namespace
}  // namespace stm
