// Pointing kinematics and the compensation bound: on the synthetic trot, with the simulated unit's speed and
// acceleration limits and the serial line's latency, the camera's gaze error under compensation is at most
// 30% of the error with the head held still (the target), on flat ground and on the stairs; and an
// IMU mounted rotated in base_link, moved to the body.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/ptu/compensation_simulation.h"
#include "stereo_terrain_mapping/core/ptu/imu_mounting.h"

namespace stm {
namespace {

TEST(PointingKinematics, SolveInvertsTheChain) {
  const PointingKinematics k;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pan(-2.5, 2.5), tilt(-0.5, 0.8);
  for (int i = 0; i < 500; ++i) {
    const PanTilt j{pan(rng), tilt(rng)};
    const PanTilt s = k.solve(k.opticalAxisInBase(j), PanTilt{j.pan + 0.05, j.tilt - 0.05});
    EXPECT_NEAR(s.pan, j.pan, 1e-9);
    EXPECT_NEAR(s.tilt, j.tilt, 1e-9);
  }
}

TEST(PointingKinematics, NominalGazeIsThePapers55DegreesDown) {
  // Body level: 55 deg down needs the 25 deg nominal tilt on the 30 deg mount (config/calibration.yaml).
  GazeController c{GazeConfig(), PdGains()};
  c.updateHeading(Eigen::Quaterniond::Identity(), 0.0);
  const GazeSetpoint sp = c.setpoint(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero());
  EXPECT_NEAR(sp.position.pan, 0.0, 1e-12);
  EXPECT_NEAR(sp.position.tilt, 25.0 * M_PI / 180.0, 1e-9);
  // Body pitched up by 3 deg: the head tilts 3 deg further down; yawed by 0.2 rad with the heading filter
  // still at 0: the pan turns back by 0.2 rad.
  const Eigen::Quaterniond up(Eigen::AngleAxisd(-3.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(c.setpoint(up, Eigen::Vector3d::Zero()).position.tilt, 28.0 * M_PI / 180.0, 1e-9);
  const Eigen::Quaterniond yawed(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(c.setpoint(yawed, Eigen::Vector3d::Zero()).position.pan, -0.2, 1e-9);
}

TEST(GazeController, HeadingFollowsTurnsNotTheSway) {
  GazeConfig g;
  g.heading_time_constant_s = 1.0;
  GazeController c(g, PdGains());
  for (int i = 0; i <= 1000; ++i) {  // 10 s of a 1 Hz, 0.1 rad sway about a 0.5 rad heading
    const double t = i * 0.01;
    c.updateHeading(Eigen::Quaterniond(Eigen::AngleAxisd(0.5 + 0.1 * std::sin(2 * M_PI * t), Eigen::Vector3d::UnitZ())), t);
  }
  EXPECT_NEAR(c.heading(), 0.5, 0.02);
}

TEST(GazeController, CommandsStayWithinTheSpeedLimit) {
  GazeController c{GazeConfig(), PdGains()};
  c.setRanges({-2.0, 2.0, 1.5}, {-0.5, 0.8, 1.5});
  PtuJointReading far{-2.0, -0.5, 0.0};  // far from the set-point
  const PanTilt u = c.command(GazeController::fixedSetpoint({2.0, 0.8}), far, 0.0);
  EXPECT_NEAR(u.pan, 1.5, 1e-12);
  EXPECT_NEAR(u.tilt, 1.5, 1e-12);
  // A set-point outside the range is tracked to the range's edge, not beyond.
  PtuJointReading at_edge{2.0, 0.8, 0.1};
  const PanTilt v = c.command(GazeController::fixedSetpoint({3.0, 1.2}), at_edge, 0.1);
  EXPECT_LE(v.pan, 1e-9);
  EXPECT_LE(v.tilt, 1e-9);
}

class CompensationBound : public ::testing::TestWithParam<SceneType> {};

TEST_P(CompensationBound, GazeErrorAtMostThirtyPercentOfTheFixedHead) {
  SceneConfig sc;
  sc.type = GetParam();
  const TerrainScene scene(sc);
  CompensationSimConfig config;
  config.duration_s = 12.0;
  const GazeErrors fixed = simulateGazeCompensation(scene, config, false);
  const GazeErrors comp = simulateGazeCompensation(scene, config, true);
  const double deg = 180.0 / M_PI;
  RecordProperty("fixed_rms_deg", std::to_string(fixed.rms_angle_rad * deg));
  RecordProperty("compensated_rms_deg", std::to_string(comp.rms_angle_rad * deg));
  ASSERT_GT(fixed.samples, 9000);
  // The trot moves the gaze by about 2 deg RMS on flat ground: the fixed-head error must show it.
  EXPECT_GT(fixed.rms_angle_rad * deg, 1.0);
  EXPECT_LE(comp.rms_angle_rad, 0.30 * fixed.rms_angle_rad);
  EXPECT_LE(comp.rms_pitch_rad, 0.30 * fixed.rms_pitch_rad);
  EXPECT_LE(comp.rms_yaw_rad, 0.30 * fixed.rms_yaw_rad);
  // Within the unit's 145 deg/s.
  EXPECT_LE(comp.max_pan_speed_rad_s * deg, 145.0 + 0.1);
  EXPECT_LE(comp.max_tilt_speed_rad_s * deg, 145.0 + 0.1);
}

INSTANTIATE_TEST_SUITE_P(Scenes, CompensationBound, ::testing::Values(SceneType::kFlat, SceneType::kStairs));

// The bound holds with the slowest link the D46 offers for a 60 Hz loop (9600 baud cannot carry one).
TEST(CompensationBoundSlowLink, NineteenTwoHundredBaud) {
  const TerrainScene scene{SceneConfig()};
  CompensationSimConfig config;
  config.duration_s = 12.0;
  config.baud = 19200;
  const GazeErrors fixed = simulateGazeCompensation(scene, config, false);
  const GazeErrors comp = simulateGazeCompensation(scene, config, true);
  EXPECT_LE(comp.rms_angle_rad, 0.30 * fixed.rms_angle_rad);
}

}  // namespace
}  // namespace stm

namespace stm {
namespace {

TEST(ImuMounting, AMountedImuGivesTheBodysAttitudeAndRates) {
  // The body pitched 10 deg and yawed 30 deg, turning at 0.5 rad/s about its own z; the IMU mounted rolled
  // 90 deg and yawed 180 deg in base_link.
  const Eigen::Matrix3d R_world_base = rotationFromRpy(0.0, 10.0 * M_PI / 180.0, 30.0 * M_PI / 180.0);
  const Eigen::Matrix3d R_base_imu = rotationFromRpy(M_PI / 2.0, 0.0, M_PI);
  const Eigen::Vector3d omega_base(0.0, 0.0, 0.5);
  const Eigen::Quaterniond q_world_imu(R_world_base * R_base_imu);
  const Eigen::Vector3d omega_imu = R_base_imu.transpose() * omega_base;
  const BodyImu body = imuInBase(R_base_imu, q_world_imu, omega_imu);
  EXPECT_LT((body.q_world_base.toRotationMatrix() - R_world_base).norm(), 1e-12);
  EXPECT_LT((body.omega_base - omega_base).norm(), 1e-12);
  // Mounted at identity: unchanged.
  const BodyImu same = imuInBase(Eigen::Matrix3d::Identity(), q_world_imu, omega_imu);
  EXPECT_LT((same.q_world_base.toRotationMatrix() - q_world_imu.toRotationMatrix()).norm(), 1e-12);
}

}  // namespace
}  // namespace stm
