// When the mapping re-levels a map it levelled from a short accelerometer window: once the full window is
// in, and only if the robot stood still until then (its camera in map and on its anchor).
#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/relevel_policy.h"

namespace stm {
namespace {

using Action = RelevelPolicy::Action;

ImuAttitude window(double span_s) {
  ImuAttitude a;
  a.ok = true;
  a.window_s = span_s;
  a.source = "accelerometer";
  return a;
}

Eigen::Isometry3d moved(double x_m, double yaw_deg = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().x() = x_m;
  T.linear() = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

const Eigen::Isometry3d kStart = Eigen::Isometry3d::Identity();

TEST(RelevelPolicy, WaitsForTheFullWindowWhileStillThenRelevelsOnce) {
  RelevelPolicy policy(2.0);
  policy.start(0.11, kStart, kStart);  // the replay's first frame: 22 samples
  ASSERT_TRUE(policy.pending());
  EXPECT_EQ(policy.check(true, moved(0.004), true, kStart, window(1.0)), Action::kWait);
  EXPECT_EQ(policy.check(true, moved(0.006, 0.2), true, kStart, window(1.85)), Action::kWait) << "under 95 %";
  EXPECT_EQ(policy.check(true, moved(0.006), true, kStart, window(1.95)), Action::kRelevel);
  EXPECT_FALSE(policy.pending());
  EXPECT_EQ(policy.check(true, kStart, true, kStart, window(2.0)), Action::kNone) << "once";
}

TEST(RelevelPolicy, NotPendingWhenTheStartHadTheWindowOrAnOrientation) {
  RelevelPolicy policy(2.0);
  policy.start(1.95, kStart, kStart);
  EXPECT_FALSE(policy.pending()) << "levelled over the window already";
  policy.start(0.0, kStart, kStart);
  EXPECT_FALSE(policy.pending()) << "an IMU orientation, or no levelling";
  RelevelPolicy off(0.0);
  off.start(0.11, kStart, kStart);
  EXPECT_FALSE(off.pending()) << "relevel_window 0 turns it off";
}

TEST(RelevelPolicy, AnyMotionBeforeTheWindowIsInKeepsTheStartsLevelling) {
  const ImuAttitude half = window(1.0);
  struct Case {
    const char* what;
    bool tracked;
    Eigen::Isometry3d T_map_camera;
    bool head_known;
    Eigen::Isometry3d T_anchor_camera;
  };
  const Case cases[] = {
      {"walked 2 cm", true, moved(0.02), true, kStart},
      {"turned 1 deg", true, moved(0.0, 1.0), true, kStart},
      {"lost", false, kStart, true, kStart},
      {"the head turned 1 deg on its joints (the body may have too)", true, kStart, true, moved(0.0, 1.0)},
      {"no tf for the head", true, kStart, false, kStart},
  };
  for (const Case& c : cases) {
    RelevelPolicy policy(2.0);
    policy.start(0.11, kStart, kStart);
    EXPECT_EQ(policy.check(c.tracked, c.T_map_camera, c.head_known, c.T_anchor_camera, half), Action::kMoved) << c.what;
    EXPECT_FALSE(policy.pending()) << c.what;
  }
  // The accelerometer's window refused with nothing more to come: the body accelerated.
  RelevelPolicy policy(2.0);
  policy.start(0.11, kStart, kStart);
  ImuAttitude refused;
  EXPECT_EQ(policy.check(true, kStart, true, kStart, refused), Action::kMoved);
  // Refused while samples may still settle it: wait.
  policy.start(0.11, kStart, kStart);
  refused.wait = true;
  EXPECT_EQ(policy.check(true, kStart, true, kStart, refused), Action::kWait);
}

TEST(RelevelPolicy, StillnessIsJudgedFromTheStartNotFromTheLastFrame) {
  // Creeping 3 mm a frame: each step is small, the sum is not.
  RelevelPolicy policy(2.0);
  policy.start(0.11, kStart, kStart);
  Action last = Action::kWait;
  int frames = 0;
  for (; frames < 10 && last == Action::kWait; ++frames)
    last = policy.check(true, moved(0.003 * (frames + 1)), true, kStart, window(0.1 * (frames + 1)));
  EXPECT_EQ(last, Action::kMoved);
  EXPECT_EQ(frames, 4) << "past 1 cm at the 4th frame";
}

}  // namespace
}  // namespace stm
