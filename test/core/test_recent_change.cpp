// Diagnostics over a recent window: a counter that grew within it reads as recent, and stops doing so once
// the window has passed without growth.
#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/recent_change.h"

namespace stm {
namespace {

TEST(RecentChange, GrowthIsRecentForTheWindowOnly) {
  RecentChange recent(10.0);
  EXPECT_FALSE(recent.grewWithin(0, 100.0));  // nothing counted yet
  EXPECT_TRUE(recent.grewWithin(1, 101.0));   // one bad frame
  EXPECT_TRUE(recent.grewWithin(1, 110.5));   // 9.5 s later: still recent
  EXPECT_FALSE(recent.grewWithin(1, 111.5));  // 10.5 s later: over
  EXPECT_TRUE(recent.grewWithin(3, 200.0));   // more, much later
  EXPECT_FALSE(recent.grewWithin(3, 210.0));
  EXPECT_FALSE(recent.grewWithin(0, 211.0));  // a reset counter is no growth
}

}  // namespace
}  // namespace stm
