// Small pieces the mapping nodelet relies on: the gyro's rotation between two frames, ICP's limit-cycle
// guard, and the guard that keeps service-written files inside the output folder.
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/output_path.h"
#include "stereo_terrain_mapping/core/fusion/gyro_integrator.h"
#include "stereo_terrain_mapping/core/fusion/icp_limit_cycle.h"

namespace stm {
namespace {

LimitCycleWatch::Step step(double a, double b, double c, double d, double e, double f) {
  LimitCycleWatch::Step s;
  s << a, b, c, d, e, f;
  return s;
}

TEST(LimitCycleWatch, TwoPosesVisitedInTurnEndAtTheirMidpoint) {
  // 0.4 mm to and fro, far above the 2e-5 threshold (EuRoC's middle level): the first return is the mark.
  LimitCycleWatch watch(2e-5);
  LimitCycleWatch::Step x = step(1e-3, 0, 0, 2e-3, 0, 0);
  EXPECT_FALSE(watch.settle(&x));
  EXPECT_EQ(x, step(1e-3, 0, 0, 2e-3, 0, 0));  // untouched
  const LimitCycleWatch::Step there = step(1.9e-4, -5e-5, 0, 4.1e-4, 3e-5, -2e-5);
  x = there;
  EXPECT_FALSE(watch.settle(&x));
  x = -there + step(0, 0, 1e-5, 0, 0, 2e-5);  // back, to within a few percent
  EXPECT_TRUE(watch.settle(&x));
  EXPECT_LT((x - 0.5 * (-there + step(0, 0, 1e-5, 0, 0, 2e-5))).norm(), 1e-15);
}

TEST(LimitCycleWatch, ThreePosesVisitedInTurnEndAtTheirCentroid) {
  // Steps of 3 mm, beyond the small steps' test (a smaller 3-cycle turns back by 120 deg each step, and the
  // second step already ends it as a 2-cycle).
  LimitCycleWatch watch(4e-5);
  const LimitCycleWatch::Step a = step(3e-3, 0, 0, 0, 2e-3, 0), b = step(-1.5e-3, 2.6e-3, 0, 0, -1e-3, 1.7e-3);
  LimitCycleWatch::Step x = a;
  EXPECT_FALSE(watch.settle(&x));
  x = b;
  EXPECT_FALSE(watch.settle(&x));
  x = -a - b;  // back to where a started: P0 -> P1 -> P2 -> P0
  EXPECT_TRUE(watch.settle(&x));
  // From P2 = P0 + a + b the centroid (3 P0 + 2a + b) / 3 is (-a - 2b) / 3 away.
  EXPECT_LT((x - (-a - 2.0 * b) / 3.0).norm(), 1e-15);
}

TEST(LimitCycleWatch, ConvergenceAndACorrectedOvershootAreNoCycle) {
  // Steps shrinking in one direction, an overshoot corrected back by half, then a sideways step: none of
  // them returns to an earlier pose.
  LimitCycleWatch watch(3e-5);
  for (const LimitCycleWatch::Step& s : {step(0, 0, 0, 5e-3, 0, 0), step(0, 0, 0, 1e-3, 1e-4, 0),
                                         step(0, 0, 0, -5e-4, 0, 0), step(0, 0, 0, 0, 5e-5, 0)}) {
    LimitCycleWatch::Step x = s;
    EXPECT_FALSE(watch.settle(&x)) << s.transpose();
    EXPECT_EQ(x, s);
  }
  LimitCycleWatch small(3e-5);  // small steps turning back count (pair sets a little different each time)
  LimitCycleWatch::Step x = step(1e-4, 0, 0, 1e-4, 0, 0);
  EXPECT_FALSE(small.settle(&x));
  x = step(-5e-5, 2e-5, 0, -4e-5, 0, 1e-5);
  EXPECT_TRUE(small.settle(&x));
  EXPECT_EQ(x, 0.5 * step(-5e-5, 2e-5, 0, -4e-5, 0, 1e-5));
}

TEST(GyroIntegrator, ConstantRateGivesTheRotationBetweenTwoInstantsWithinAMicroradian) {
  GyroIntegrator gyro;
  const Eigen::Vector3d omega(0.3, -0.2, 0.5);  // rad/s
  for (int i = 0; i <= 400; ++i) ASSERT_TRUE(gyro.add(10.0 + i * 0.005, omega));  // 200 Hz for 2 s
  Eigen::Quaterniond q;
  ASSERT_TRUE(gyro.rotationBetween(10.5123, 11.1789, &q));
  const Eigen::AngleAxisd truth(omega.norm() * (11.1789 - 10.5123), omega.normalized());
  EXPECT_LT(q.angularDistance(Eigen::Quaterniond(truth)), 1e-6);
}

TEST(GyroIntegrator, RotationFollowsTheRateChangesSampleBySample) {
  GyroIntegrator gyro;
  // 0.5 s about z at 1 rad/s, then 0.5 s about x at 2 rad/s: R = Rz(0.5) Rx(1.0) (body frame, in order).
  for (int i = 0; i < 100; ++i) gyro.add(i * 0.005, Eigen::Vector3d(0, 0, 1));
  for (int i = 100; i <= 200; ++i) gyro.add(i * 0.005, Eigen::Vector3d(2, 0, 0));
  Eigen::Quaterniond q;
  ASSERT_TRUE(gyro.rotationBetween(0.0, 1.0, &q));
  const Eigen::Quaterniond truth(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitX()));
  EXPECT_LT(q.angularDistance(truth), 1e-9);
}

TEST(GyroIntegrator, RefusesGapsOutOfOrderAndNonFiniteSamples) {
  GyroIntegrator gyro;
  EXPECT_TRUE(gyro.add(1.0, Eigen::Vector3d::Zero()));
  EXPECT_FALSE(gyro.add(0.9, Eigen::Vector3d::Zero())) << "out of order";
  EXPECT_FALSE(gyro.add(1.1, Eigen::Vector3d(NAN, 0, 0))) << "not finite";
  EXPECT_TRUE(gyro.add(1.2, Eigen::Vector3d::Zero()));
  Eigen::Quaterniond q;
  EXPECT_FALSE(gyro.rotationBetween(1.0, 1.5, &q)) << "no samples over the last 0.3 s";
  EXPECT_FALSE(gyro.rotationBetween(0.5, 1.2, &q)) << "no samples before 1.0 s";
  EXPECT_TRUE(gyro.rotationBetween(1.0, 1.2, &q));
}

TEST(OutputPath, ResolvesInsideTheFolderAndRefusesEverythingElse) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(::testing::TempDir()) / "stm_output_path";
  fs::remove_all(root);
  fs::create_directories(root / "out");
  fs::create_symlink(root, root / "out" / "up");  // a link inside the folder that leads out of it
  std::string path, why;
  ASSERT_TRUE(resolveOutputPath((root / "out").string(), "maps/run1/world.bt", &path, &why)) << why;
  EXPECT_EQ(path, fs::weakly_canonical(root / "out" / "maps/run1/world.bt").string());
  EXPECT_TRUE(fs::is_directory(root / "out" / "maps/run1")) << "the parent folder is created";
  for (const char* bad : {"/etc/passwd", "../x.bt", "maps/../../x.bt", "up/x.bt", ""}) {
    why.clear();
    EXPECT_FALSE(resolveOutputPath((root / "out").string(), bad, &path, &why)) << bad;
    EXPECT_FALSE(why.empty()) << bad;
  }
  EXPECT_FALSE(resolveOutputPath("", "x.bt", &path, &why));
}

}  // namespace
}  // namespace stm
