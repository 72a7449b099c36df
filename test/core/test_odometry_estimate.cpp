// The mapping's odometry covariances: ICP's information inverted (and degenerate directions left
// unconstrained), reordered into nav_msgs/Odometry's layout, the twist's propagated from two poses; and, on a
// synthetic walk against ground truth, covariances that are not overconfident about the frame-to-frame
// motion (what a filter fusing the odometry relies on).
#include <cmath>
#include <cstdio>
#include <vector>
#include <algorithm>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/fusion/odometry_estimate.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"

namespace stm {
namespace {

TEST(IcpCovariance, IsTheScaledInverseInformationAndUnconstrainedOnDegenerateDirections) {
  Matrix6d A = Matrix6d::Zero();
  for (int i = 0; i < 6; ++i) A(i, i) = 100.0 * (i + 1);
  const Matrix6d cov = covarianceFromInformation(A, 0.01, 1e-4);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(cov(i, i), 1e-4 / (100.0 * (i + 1)), 1e-12);
  A(2, 2) = 1e-3;  // far below 1e-4 of the strongest: a direction the depth does not constrain
  const Matrix6d degenerate = covarianceFromInformation(A, 0.01, 1e-4);
  EXPECT_DOUBLE_EQ(degenerate(2, 2), kUnconstrainedVariance);
  EXPECT_NEAR(degenerate(5, 5), 1e-4 / 600.0, 1e-12);
}

TEST(OdometryCovariance, TranslationFirstInflatedAndFloored) {
  Matrix6d icp = Matrix6d::Zero();
  icp.diagonal() << 1e-10, 2e-10, 3e-10, 4e-6, 5e-6, 6e-6;  // rotation, then translation
  icp(0, 3) = icp(3, 0) = 1e-7;                         // rotation x with translation x
  OdometryCovarianceConfig config;
  config.inflation = 10.0;
  const Matrix6d P = odometryPoseCovariance(icp, config);
  EXPECT_NEAR(P(0, 0), 4e-5, 1e-15);
  EXPECT_NEAR(P(2, 2), 6e-5, 1e-15);
  EXPECT_NEAR(P(3, 3), config.min_rotation_var_rad2, 1e-15) << "1e-9 rad^2 is below the floor";
  EXPECT_NEAR(P(5, 5), config.min_rotation_var_rad2, 1e-15);
  EXPECT_NEAR(P(0, 3), 1e-6, 1e-15);
  EXPECT_NEAR(P(3, 0), 1e-6, 1e-15);
}

TEST(CameraTwist, IsTheStepsVelocityInTheCurrentCameraFrame) {
  const Eigen::Isometry3d T0 = transformFromXyzRpy(Eigen::Vector3d(1, 2, 0.5), Eigen::Vector3d(0.2, -0.4, 1.0));
  // 0.1 s: 3 cm along the camera's x and 0.02 rad about its z.
  const Eigen::Isometry3d step = transformFromXyzRpy(Eigen::Vector3d(0.03, 0, 0), Eigen::Vector3d(0, 0, 0.02));
  Matrix6d P = Matrix6d::Identity() * 1e-6;
  const CameraTwist tw = cameraTwist(T0, P, T0 * step, P, 0.1);
  EXPECT_NEAR(tw.angular.z(), 0.2, 1e-9);
  EXPECT_NEAR(tw.angular.head<2>().norm(), 0.0, 1e-9);
  // The step's translation seen from the current frame: rotated back by the step's own rotation.
  const Eigen::Vector3d v = step.linear().transpose() * Eigen::Vector3d(0.3, 0, 0);
  EXPECT_LT((tw.linear - v).norm(), 1e-9);
  // Isotropic pose covariances stay isotropic in any frame: 2e-6 / 0.01 on the diagonal.
  EXPECT_NEAR(tw.covariance(0, 0), 2e-4, 1e-12);
  EXPECT_NEAR(tw.covariance(4, 4), 2e-4, 1e-12);
  EXPECT_NEAR(tw.covariance(1, 4), 0.0, 1e-12);
}

// The frame-to-frame motion's error against ground truth, normalised by the covariance the odometry
// publishes for it (the two poses' summed): a filter that fuses the odometry trusts exactly that.
TEST(OdometryCovariance, FrameToFrameErrorsOnASyntheticWalkAreWithinTheirCovariance) {
  SequenceConfig sc;
  sc.scene.type = SceneType::kStairs;
  sc.num_frames = 45;
  const SyntheticSequence seq(sc);
  const StereoCamera cam = seq.stereoCamera();
  StereoPipeline stereo;
  FusionConfig config;
  KinfuLargeScale kinfu(config, cam.left, seq.T_map_left(seq.frameTime(0)));
  const OdometryCovarianceConfig odom;
  cv::Mat disparity, depth;
  std::vector<double> nees;
  Eigen::Isometry3d T_prev, T_true_prev;
  Matrix6d P_prev;
  bool have_prev = false;
  for (int k = 0; k < sc.num_frames; ++k) {
    const StereoFrame frame = seq.renderFrame(k);
    stereo.process(frame.left, frame.right, disparity);
    disparityToDepth(disparity, cam.left.fx, cam.baseline_m, depth);
    MotionPrior prior;
    prior.stamp_s = seq.frameTime(k);
    FusionFrameResult r = kinfu.track(depth, prior);
    kinfu.updateModel(&r);
    ASSERT_TRUE(r.tracked) << "frame " << k << ": " << r.failure;
    const Matrix6d P = odometryPoseCovariance(r.icp.covariance, odom);
    const Eigen::Isometry3d T = kinfu.pose(), T_true = seq.T_map_left(seq.frameTime(k));
    if (have_prev && r.icp.solved) {
      // The step's error in the world frame (translation of the camera centre, then rotation).
      const Eigen::Isometry3d est = T * T_prev.inverse(), truth = T_true * T_true_prev.inverse();
      Eigen::Matrix<double, 6, 1> e;
      e.head<3>() = (T.translation() - T_prev.translation()) - (T_true.translation() - T_true_prev.translation());
      const Eigen::AngleAxisd aa(est.linear() * truth.linear().transpose());
      e.tail<3>() = aa.axis() * aa.angle();
      nees.push_back(e.dot((P + P_prev).ldlt().solve(e)));
    }
    T_prev = T;
    T_true_prev = T_true;
    P_prev = P;
    have_prev = true;
  }
  ASSERT_GT(nees.size(), 30u);
  std::sort(nees.begin(), nees.end());
  const double median = nees[nees.size() / 2], p90 = nees[nees.size() * 9 / 10];
  size_t within = 0;
  for (double v : nees) within += v < 16.81;  // chi-square, 6 dof, 99 %
  std::printf("frame-to-frame NEES over %zu steps: median %.3f, p90 %.3f, max %.3f; %zu within chi2(6, 99%%)\n",
              nees.size(), median, p90, nees.back(), within);
  EXPECT_GE(within, nees.size() * 9 / 10) << "overconfident: a filter would trust the odometry too much";
  // A consistent estimate has a p90 of 10.6 (chi-square, 6 dof); ICP's raw information gave 219 here, x50 gives
  // 4.4, which leaves room for real stereo's more correlated errors.
  EXPECT_GT(p90, 1.0) << "so loose that it tells a consumer nothing";
}

}  // namespace
}  // namespace stm
