// Tracking that survives skipped frames: the synthetic scenes through stereo and KinFu LS without ROS,
// taking only every k-th frame (k = 2, 3, 4, 6, 8: what an overloaded computer's mapping sees at 15 Hz; 8
// is 0.53 s and 13 cm between the frames taken; 10 is not tracked within 3 cm yet), with
// the priors a robot has (the frame's stamp for the constant-velocity model, the gyro's rotation between
// the frames taken; without a gyro, strides 3-8 of the stairs). Each taken frame must be tracked and the ATE
// stay within 3 cm. Also checks the constant-velocity model and the guess order on their own, and that a
// frame tracked without a model update is tracked against the last model.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/fusion/motion_prior.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"

namespace stm {
namespace {

TEST(ConstantVelocityModel, ExtrapolatesTheLastStepAndRefusesLongGaps) {
  ConstantVelocityModel model(0.5);
  Eigen::Isometry3d T;
  EXPECT_FALSE(model.predict(1.0, &T));  // no poses
  const Eigen::Isometry3d T0 = transformFromXyzRpy(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.1, -0.2, 0.3));
  // 2 cm forward along the camera's z and 1 deg about its y in 0.1 s.
  const Eigen::Isometry3d step = transformFromXyzRpy(Eigen::Vector3d(0, 0, 0.02), Eigen::Vector3d(0, M_PI / 180, 0));
  model.addPose(10.0, T0);
  EXPECT_FALSE(model.predict(10.1, &T));  // one pose is no velocity
  model.addPose(10.1, T0 * step);
  ASSERT_TRUE(model.predict(10.3, &T));  // two steps ahead
  const Eigen::Isometry3d expected = T0 * step * step * step;
  EXPECT_LT((T.translation() - expected.translation()).norm(), 1e-9);
  EXPECT_LT(rotationAngleBetween(T.linear(), expected.linear()), 1e-9);
  EXPECT_FALSE(model.predict(10.7, &T));   // 0.6 s ahead: more than the gap allowed
  EXPECT_FALSE(model.predict(10.05, &T));  // not after the last pose
  model.addPose(11.0, T0);                 // 0.9 s after the last pose: the step is too old to be a velocity
  EXPECT_FALSE(model.predict(11.1, &T));
  model.addPose(10.5, T0);                 // time going back clears the model
  model.addPose(10.6, T0 * step);
  ASSERT_TRUE(model.predict(10.7, &T));
}

TEST(ConstantVelocityModel, AveragesAnOscillatingSurgeOverItsWindow) {
  // Steps of 35 and 75 mm in turn every 0.267 s (the trot's surge seen at a stride of 4): the window's mean,
  // 55 mm a step, is the walking speed; the last step alone would be 20 mm off either way.
  ConstantVelocityModel model(0.5, 0.55);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double dt = 4.0 / 15.0;
  for (int k = 0; k < 6; ++k) {
    model.addPose(k * dt, T);
    T.translation().z() += (k % 2 == 0) ? 0.035 : 0.075;
  }
  Eigen::Isometry3d predicted;
  ASSERT_TRUE(model.predict(6 * dt, &predicted));
  EXPECT_NEAR(predicted.translation().z() - (T.translation().z() - 0.075), 0.055, 1e-9);  // from the last pose
}

TEST(ScaleMotion, IsTheScrewMotionsPower) {
  const Eigen::Isometry3d T = transformFromXyzRpy(Eigen::Vector3d(0.03, -0.02, 0.05), Eigen::Vector3d(0.05, -0.1, 0.2));
  const Eigen::Isometry3d T2 = scaleMotion(T, 2.0), Th = scaleMotion(T, 0.5);
  EXPECT_LT(((T * T).matrix() - T2.matrix()).norm(), 1e-12);
  EXPECT_LT(((Th * Th).matrix() - T.matrix()).norm(), 1e-12);
  EXPECT_LT((scaleMotion(T, 0.0).matrix() - Eigen::Matrix4d::Identity()).norm(), 1e-12);
}

TEST(PoseGuesses, MeasuredMotionFirstPredictionLastDuplicatesLeftOut) {
  const Eigen::Isometry3d T_prev = transformFromXyzRpy(Eigen::Vector3d(0.5, 0, 0.4), Eigen::Vector3d(0, 0.9, 0));
  ConstantVelocityModel model;
  model.addPose(0.0, T_prev * transformFromXyzRpy(Eigen::Vector3d(0, 0, -0.05), Eigen::Vector3d::Zero()));
  model.addPose(0.1, T_prev);
  MotionPrior prior;
  prior.stamp_s = 0.2;
  prior.has_rotation = true;
  prior.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()));
  prior.has_motion = true;
  prior.motion = transformFromXyzRpy(Eigen::Vector3d(0, 0, 0.04), Eigen::Vector3d(0, 0.02, 0));
  std::vector<PoseGuess> g = poseGuesses(T_prev, prior, &model);
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(g[0].source, "odom");
  EXPECT_EQ(g[1].source, "gyro");
  EXPECT_EQ(g[2].source, "held");
  EXPECT_EQ(g[3].source, "constant velocity");
  // The constant-velocity guess: 5 cm further along z, with the gyro's rotation.
  const Eigen::Isometry3d cv = T_prev.inverse() * g[3].T_world_camera;
  EXPECT_NEAR(cv.translation().z(), 0.05, 1e-9);
  EXPECT_NEAR(Eigen::AngleAxisd(cv.linear()).angle(), 0.02, 1e-9);
  // Without motion or velocity, the gyro guess and the held pose; without a gyro either, the held pose.
  prior.has_motion = false;
  g = poseGuesses(T_prev, prior, nullptr);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g[0].source, "gyro");
  prior.has_rotation = false;
  g = poseGuesses(T_prev, prior, nullptr);
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].source, "held");
}

TEST(GyroPrior, IsTheCamerasOwnMotionWhileTheBodyTurnsAndThePtuMovesIt) {
  // The body turns about its IMU (the IMU's rotation) while the PTU moves the camera on it (T_imu_camera
  // changes): the prior must be the camera's motion between the two frames, T_world_camera(prev)^-1
  // T_world_camera(now), the IMU's position held. The camera sits 0.4 m above and ahead of the IMU, so the
  // turn carries its centre by centimetres.
  Eigen::Isometry3d T_wi_prev = transformFromXyzRpy(Eigen::Vector3d(1.0, 2.0, 0.5), Eigen::Vector3d(0.05, -0.02, 0.3));
  Eigen::Isometry3d T_wi_now = T_wi_prev;
  T_wi_now.linear() = rotationFromRpy(0.09, -0.01, 0.34);
  const Eigen::Isometry3d T_ic_prev = transformFromXyzRpy(Eigen::Vector3d(0.2, 0.0, 0.35), Eigen::Vector3d(-1.4, 0.0, -1.6));
  const Eigen::Isometry3d T_ic_now = transformFromXyzRpy(Eigen::Vector3d(0.21, 0.01, 0.35), Eigen::Vector3d(-1.35, 0.02, -1.55));
  const Eigen::Quaterniond dR_imu(T_wi_prev.linear().transpose() * T_wi_now.linear());
  const Eigen::Isometry3d expected = (T_wi_prev * T_ic_prev).inverse() * (T_wi_now * T_ic_now);
  const Eigen::Isometry3d motion = cameraMotionFromGyro(T_ic_prev, dR_imu, T_ic_now);
  EXPECT_LT(rotationAngleBetween(motion.linear(), expected.linear()), 1e-12);
  EXPECT_LT((motion.translation() - expected.translation()).norm(), 1e-12);
  EXPECT_GT(motion.translation().norm(), 0.01) << "the turn and the PTU move the camera's centre";
  // As a guess: the previous camera pose moved by that motion is the camera's pose now.
  MotionPrior prior;
  setGyroMotion(motion, &prior);
  const Eigen::Isometry3d T_wc_prev = T_wi_prev * T_ic_prev;
  const std::vector<PoseGuess> g = poseGuesses(T_wc_prev, prior, nullptr);
  ASSERT_EQ(g[0].source, "gyro");
  EXPECT_LT((g[0].T_world_camera.translation() - (T_wi_now * T_ic_now).translation()).norm(), 1e-12);
}

struct StridedRun {
  int taken = 0, tracked = 0, model_updates = 0;
  double ate_m = 0.0;
  std::string first_failure;
};

// Every `stride`-th frame of `frames` from the scene, through stereo and the mapping, which starts at the
// true first camera pose. skip_updates: the model update is skipped whenever the core allows it.
StridedRun runStrided(SceneType scene, int frames, int stride, bool gyro, bool skip_updates) {
  SequenceConfig sc;
  sc.scene.type = scene;
  sc.num_frames = frames;
  const SyntheticSequence seq(sc);
  const StereoCamera stereo_camera = seq.stereoCamera();
  StereoPipeline stereo;
  FusionConfig config;
  KinfuLargeScale kinfu(config, stereo_camera.left, seq.T_map_left(seq.frameTime(0)));
  std::mt19937 rng(7);
  std::normal_distribution<double> gyro_noise(0.0, 1e-3);  // rad: a MEMS gyro's error over a few frames
  cv::Mat disparity, depth;
  StridedRun run;
  double sq = 0.0;
  double t_prev = 0.0;
  for (int k = 0; k < frames; k += stride) {
    const double t = seq.frameTime(k);
    const StereoFrame frame = seq.renderFrame(k);
    stereo.process(frame.left, frame.right, disparity);
    disparityToDepth(disparity, stereo_camera.left.fx, stereo_camera.baseline_m, depth);
    MotionPrior prior;
    prior.stamp_s = t;
    if (gyro && k > 0) {
      // The body's rotation between the frames taken, with a small error about a random axis, turned into
      // the camera's motion as the nodelet does it (the IMU at base_link, the head's transform at both
      // stamps).
      const Eigen::Matrix3d R = seq.T_map_base(t_prev).linear().transpose() * seq.T_map_base(t).linear();
      const Eigen::Vector3d axis = Eigen::Vector3d(gyro_noise(rng), gyro_noise(rng), gyro_noise(rng));
      const Eigen::Quaterniond dR(R * Eigen::AngleAxisd(axis.norm(), axis.normalized()).toRotationMatrix());
      auto T_base_left = [&seq](double s) { return seq.T_map_base(s).inverse() * seq.T_map_left(s); };
      setGyroMotion(cameraMotionFromGyro(T_base_left(t_prev), dR, T_base_left(t)), &prior);
    }
    FusionFrameResult r = kinfu.track(depth, prior);
    if (skip_updates && kinfu.modelUpdateMaySkip()) kinfu.skipModelUpdate();
    else kinfu.updateModel(&r);
    ++run.taken;
    run.tracked += r.tracked;
    run.model_updates += r.model_updated;
    if (!r.tracked && run.first_failure.empty()) run.first_failure = "frame " + std::to_string(k) + ": " + r.failure;
    sq += (kinfu.pose().translation() - seq.T_map_left(t).translation()).squaredNorm();
    t_prev = t;
  }
  run.ate_m = std::sqrt(sq / run.taken);
  return run;
}

class StridedReplay : public ::testing::TestWithParam<std::tuple<SceneType, int>> {};

TEST_P(StridedReplay, EveryTakenFrameTrackedWithinThreeCentimetres) {
  const SceneType scene = std::get<0>(GetParam());
  const int stride = std::get<1>(GetParam());
  // 90 frames (6 s: 1.5 m at the trot's 0.25 m/s): past the stairs' first steps, the stones' first gaps.
  const StridedRun run = runStrided(scene, 90, stride, true, false);
  std::printf("stride %d, %s: %d of %d taken frames tracked, ATE %.1f mm\n", stride, toString(scene).c_str(), run.tracked,
              run.taken, 1000 * run.ate_m);
  EXPECT_EQ(run.tracked, run.taken) << run.first_failure;
  EXPECT_LT(run.ate_m, 0.03);
}

INSTANTIATE_TEST_SUITE_P(ScenesAndStrides, StridedReplay,
                         ::testing::Combine(::testing::Values(SceneType::kStairs, SceneType::kSteppingStones),
                                            ::testing::Values(2, 3, 4, 6, 8)));

class StridedReplayWithoutAGyro : public ::testing::TestWithParam<int> {};

TEST_P(StridedReplayWithoutAGyro, EveryTakenFrameTrackedWithinThreeCentimetres) {
  // From the held pose (58 mm and 3.9 deg from the true one at most at stride 3, 111 mm and 4.2 deg at
  // stride 8) and, where ICP fails from there, the constant-velocity prediction. The coarse level's damping (FusionConfig::icp_coarse_damping) keeps ICP's first
  // steps from sliding along the stairs' edges; undamped, strides 4-8 ended 15-31 mm off (and stride 3's
  // figure depended on the SIMD target).
  const int stride = GetParam();
  const StridedRun run = runStrided(SceneType::kStairs, 90, stride, false, false);
  std::printf("stride %d without a gyro: %d of %d tracked, ATE %.1f mm\n", stride, run.tracked, run.taken,
              1000 * run.ate_m);
  EXPECT_EQ(run.tracked, run.taken) << run.first_failure;
  EXPECT_LT(run.ate_m, 0.03);
}

INSTANTIATE_TEST_SUITE_P(Strides, StridedReplayWithoutAGyro, ::testing::Values(3, 4, 6, 8));

TEST(StridedReplay, FramesTrackedAgainstTheLastModelWhenUpdatesAreSkipped) {
  // Every tracked frame skips its update when allowed (2 in a row by default): a third of the updates.
  const StridedRun run = runStrided(SceneType::kStairs, 60, 1, true, true);
  std::printf("updates skipped: %d of %d tracked, %d model updates, ATE %.1f mm\n", run.tracked, run.taken,
              run.model_updates, 1000 * run.ate_m);
  EXPECT_EQ(run.tracked, run.taken) << run.first_failure;
  EXPECT_EQ(run.model_updates, (run.taken + 2) / 3);
  EXPECT_LT(run.ate_m, 0.02);
}

}  // namespace
}  // namespace stm
