// Levelling from the accelerometer: a tilted, still sensor's mean specific force gives its roll and pitch
// to within the noise over sqrt(samples); a moving or falling sensor, or too few samples, is refused.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/gravity_levelling.h"
#include "stereo_terrain_mapping/core/common/rotation.h"

namespace stm {
namespace {

std::vector<Eigen::Vector3d> stillSamples(const Eigen::Matrix3d& R_world_sensor, int n, double noise, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> e(0.0, noise);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i)
    out.push_back(R_world_sensor.transpose() * Eigen::Vector3d(0, 0, 9.81) + Eigen::Vector3d(e(rng), e(rng), e(rng)));
  return out;
}

TEST(GravityLevelling, RecoversRollAndPitchOfAStillSensor) {
  const Eigen::Matrix3d R = rotationFromRpy(0.2, -0.35, 1.1);  // 11.5 deg roll, -20 deg pitch, any yaw
  const GravityEstimate g = estimateGravity(stillSamples(R, 100, 0.02, 3));
  ASSERT_TRUE(g.ok);
  const Eigen::Matrix3d L = levelRotation(g);
  // L's z axis is the world's: the sensor's up maps onto z, to 0.02 / sqrt(100) / 9.81 rad (0.01 deg) x3.
  const Eigen::Vector3d up_truth = R.transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::acos(std::min(1.0, (L * up_truth).z())) * 180.0 / M_PI, 0.03);
  // Roll and pitch of L equal the truth's (yaw is free).
  const Eigen::Matrix3d D = L * R.transpose();  // world-to-world: a pure rotation about z
  EXPECT_NEAR(D(2, 2), 1.0, 1e-6);
  EXPECT_NEAR(g.norm_m_s2, 9.81, 0.01);
}

TEST(GravityLevelling, RefusesMotionFreeFallAndTooFewSamples) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  EXPECT_FALSE(estimateGravity(stillSamples(I, 10, 0.02, 1)).ok);   // fewer than 20
  EXPECT_FALSE(estimateGravity(stillSamples(I, 100, 3.0, 2)).ok);   // spread by motion
  std::vector<Eigen::Vector3d> falling(100, Eigen::Vector3d(0.1, 0.0, 0.2));
  EXPECT_FALSE(estimateGravity(falling).ok);                        // no gravity reaction
  std::vector<Eigen::Vector3d> nan = stillSamples(I, 100, 0.02, 4);
  nan[5].x() = std::nan("");
  EXPECT_FALSE(estimateGravity(nan).ok);
}

}  // namespace
}  // namespace stm
