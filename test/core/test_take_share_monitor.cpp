// The mapping's overload test: at 15 Hz, taking every frame (or all but an odd one) keeps up; every second
// frame does not; a short span, an unknown camera period and a bag that loops are no evidence of overload.
#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/take_share_monitor.h"

namespace stm {
namespace {

constexpr double kPeriod = 1.0 / 15.0;

TEST(TakeShareMonitor, EveryFrameKeepsUpEverySecondFrameDoesNot) {
  TakeShareMonitor all, most, half;
  for (int k = 0; k < 60; ++k) {
    all.addTaken(100.0 + k * kPeriod, kPeriod);
    if (k % 5 != 4) most.addTaken(100.0 + k * kPeriod, kPeriod);  // 80 %
    if (k % 2 == 0) half.addTaken(100.0 + k * kPeriod, kPeriod);
  }
  EXPECT_FALSE(all.overloaded());
  EXPECT_NEAR(all.share(), 1.0, 1e-9);
  EXPECT_FALSE(most.overloaded());
  EXPECT_NEAR(most.share(), 0.8, 0.03);
  EXPECT_TRUE(half.overloaded());
  EXPECT_NEAR(half.share(), 0.5, 0.03);
}

TEST(TakeShareMonitor, NoEvidenceIsNoOverload) {
  TakeShareMonitor m;
  // Every third frame, but over less than half a second: too short to judge.
  for (int k = 0; k < 6; k += 3) EXPECT_FALSE(m.addTaken(10.0 + k * kPeriod, kPeriod));
  // Long enough, but the camera's period is not known yet.
  TakeShareMonitor unknown;
  for (int k = 0; k < 60; k += 3) EXPECT_FALSE(unknown.addTaken(10.0 + k * kPeriod, 0.0));
  // Overloaded, then the bag loops: the window starts again and the first frames judge nothing.
  TakeShareMonitor looped;
  for (int k = 0; k < 60; k += 3) looped.addTaken(10.0 + k * kPeriod, kPeriod);
  EXPECT_TRUE(looped.overloaded());
  EXPECT_FALSE(looped.addTaken(10.0, kPeriod));
  EXPECT_NEAR(looped.share(), 1.0, 1e-9);
}

TEST(TakeShareMonitor, OnlyTheLastWindowCounts) {
  // Two seconds of every third frame, then two and a half of every frame: keeping up again.
  TakeShareMonitor m;
  int k = 0;
  for (; k < 30; k += 3) m.addTaken(k * kPeriod, kPeriod);
  EXPECT_TRUE(m.overloaded());
  for (; k < 68; ++k) m.addTaken(k * kPeriod, kPeriod);
  EXPECT_FALSE(m.overloaded()) << m.share();
}

}  // namespace
}  // namespace stm
