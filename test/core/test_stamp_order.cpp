// The one rule for input stamps that every stage applies (core/common/stamp_order.h).
#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/stamp_order.h"

namespace stm {
namespace {

TEST(StampOrder, NewerRepeatedOutOfOrderAndWentBack) {
  EXPECT_EQ(classifyStamp(0.0, 5.0), StampOrder::kNewer) << "nothing before";
  EXPECT_EQ(classifyStamp(10.0, 10.05), StampOrder::kNewer);
  EXPECT_EQ(classifyStamp(10.0, 10.0), StampOrder::kRepeated);
  EXPECT_EQ(classifyStamp(10.0, 9.8), StampOrder::kOutOfOrder) << "within the 0.5 s slack";
  EXPECT_EQ(classifyStamp(10.0, 9.5), StampOrder::kOutOfOrder) << "the slack's edge";
  EXPECT_EQ(classifyStamp(10.0, 9.4), StampOrder::kWentBack);
  EXPECT_EQ(classifyStamp(1000.0, 900.0), StampOrder::kWentBack) << "a looped bag";
  EXPECT_EQ(classifyStamp(10.0, 9.9, 0.0), StampOrder::kWentBack) << "no slack";
  EXPECT_STREQ(toString(StampOrder::kRepeated), "repeated");
}

}  // namespace
}  // namespace stm
