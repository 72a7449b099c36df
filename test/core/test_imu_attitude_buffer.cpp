// The IMU attitude the mapping levels its map with: the orientation nearest the frame when the IMU gives
// one, else gravity from the accelerometer window before it, with a "wait" while samples may still settle
// it; and the levelling that removes roll and pitch but keeps the heading.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/imu_attitude_buffer.h"
#include "stereo_terrain_mapping/core/common/rotation.h"

namespace stm {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(ImuAttitudeBuffer, TakesTheOrientationNearestTheStampWithinItsGap) {
  ImuAttitudeBuffer buffer;
  for (int k = 0; k < 20; ++k)
    buffer.addOrientation(10.0 + 0.01 * k, Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * k, Eigen::Vector3d::UnitX())));
  const ImuAttitude a = buffer.attitudeAt(10.052);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.source, "IMU orientation");
  EXPECT_NEAR(Eigen::AngleAxisd(a.R_world_imu).angle(), 0.05, 1e-9) << "the sample at 10.05 s";
  EXPECT_FALSE(buffer.attitudeAt(10.5).ok) << "0.31 s after the last orientation";
  EXPECT_TRUE(buffer.attitudeAt(10.5).wait) << "an IMU was seen: later samples may come";
}

TEST(ImuAttitudeBuffer, FallsBackToTheAccelerometerAndWaitsForAFullWindow) {
  ImuAttitudeBuffer buffer;
  EXPECT_FALSE(buffer.attitudeAt(1.0).wait) << "no IMU at all: nothing to wait for";
  // A sensor rolled 10 deg and pitched -5 deg, still, 200 Hz, 0.02 m/s^2 noise.
  const Eigen::Matrix3d R_world_imu = rotationFromRpy(10 * kDeg, -5 * kDeg, 0.0);
  const Eigen::Vector3d up_imu = R_world_imu.transpose() * Eigen::Vector3d(0, 0, 9.81);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (int k = 0; k < 10; ++k) buffer.addAcceleration(k * 0.005, up_imu + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  ImuAttitude a = buffer.attitudeAt(0.05);
  EXPECT_FALSE(a.ok) << "10 samples are too few";
  EXPECT_TRUE(a.wait);
  for (int k = 10; k < 200; ++k) buffer.addAcceleration(k * 0.005, up_imu + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  a = buffer.attitudeAt(0.8);
  ASSERT_TRUE(a.ok);
  EXPECT_EQ(a.source.rfind("accelerometer", 0), 0u);
  // Gravity fixes roll and pitch: the levelled sensor's z axis is the world's.
  EXPECT_LT((a.R_world_imu.transpose().col(2) - R_world_imu.transpose().col(2)).norm(), 1e-3);
  EXPECT_NEAR(a.window_s, 0.5, 1e-9) << "the default 0.5 s window and 5 ms past the stamp: 0.305-0.805 s";
}

TEST(ImuAttitudeBuffer, TakesTheWindowAskedForAndSaysWhatItSpans) {
  // 3 s of a still sensor kept; a window of 2 s spans 2 s, one longer than the data what there is.
  ImuAttitudeBuffer buffer(3.0);
  const Eigen::Vector3d up_imu(0.0, 0.0, 9.81);
  for (int k = 0; k <= 400; ++k) buffer.addAcceleration(k * 0.005, up_imu);
  const ImuAttitude two = buffer.attitudeAt(2.0, 2.0);
  ASSERT_TRUE(two.ok);
  EXPECT_NEAR(two.window_s, 1.995, 1e-9);
  const ImuAttitude all = buffer.attitudeAt(2.0, 2.5);
  ASSERT_TRUE(all.ok);
  EXPECT_NEAR(all.window_s, 2.0, 1e-9) << "the IMU ran only 2 s";
  EXPECT_NEAR(buffer.attitudeAt(2.0).window_s, 0.495, 1e-9) << "negative: the buffer's 0.5 s";
  ImuAttitudeBuffer orientations;
  orientations.addOrientation(1.0, Eigen::Quaterniond::Identity());
  EXPECT_EQ(orientations.attitudeAt(1.0, 2.0).window_s, 0.0) << "an orientation spans no window";
}

TEST(Levelling, RemovesRollAndPitchAndKeepsTheHeading) {
  const Eigen::Matrix3d R_world_anchor = rotationFromRpy(3 * kDeg, -4 * kDeg, 70 * kDeg);
  const Eigen::Matrix3d L = levellingRotation(R_world_anchor);
  // The levelled anchor's x axis points along the anchor's own forward, in the horizontal plane.
  const Eigen::Vector3d x = L.col(0);
  EXPECT_NEAR(x.y(), 0.0, 1e-12) << "heading kept: map's x is the anchor's forward";
  const Eigen::Vector2d rp = levelledRollPitchDeg(L);
  EXPECT_NEAR(rp.x(), 3.0, 1e-9);
  EXPECT_NEAR(rp.y(), -4.0, 1e-9);
  // The levelled frame's z is the world's up.
  EXPECT_LT((L.transpose().col(2) - R_world_anchor.transpose().col(2)).norm(), 1e-12);
}

}  // namespace
}  // namespace stm
