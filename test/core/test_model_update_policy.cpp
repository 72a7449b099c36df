// The mapping's model-update policy under overload: a pipeline that keeps up updates on every frame; missed
// camera frames (two gaps) or a newer frame waiting make it skip updates between consecutive frames, up to
// the limit in a row; a calm spell lowers the level again; strided frames each update the model, since a
// skip there would leave it several strides old.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "stereo_terrain_mapping/core/fusion/model_update_policy.h"

namespace stm {
namespace {

constexpr double kPeriod = 1.0 / 15.0;

// Feeds the frames k * kPeriod for the k in ks (all tracked), updating the model where the policy does not
// skip; returns which frames skipped.
std::vector<bool> feed(ModelUpdatePolicy* p, const std::vector<int>& ks, bool newer_waiting = false) {
  std::vector<bool> skipped;
  for (int k : ks) {
    const double t = 100.0 + k * kPeriod;
    const bool skip = p->skip(t, kPeriod, newer_waiting, true);
    if (!skip) p->modelUpdated(t);
    skipped.push_back(skip);
  }
  return skipped;
}

std::vector<int> range(int from, int to, int step = 1) {
  std::vector<int> ks;
  for (int k = from; k < to; k += step) ks.push_back(k);
  return ks;
}

int count(const std::vector<bool>& v) {
  int n = 0;
  for (bool b : v) n += b;
  return n;
}

TEST(ModelUpdatePolicy, KeepingUpUpdatesEveryFrame) {
  ModelUpdatePolicy p;
  EXPECT_EQ(count(feed(&p, range(0, 300))), 0);
  EXPECT_EQ(p.stats().level, 0);
  EXPECT_EQ(p.stats().missed, 0u);
  EXPECT_FALSE(p.expectSkipNext(kPeriod));
}

// With a floor under the level, a pipeline that keeps up still skips: min_level 1 updates every 2nd frame,
// and a calm spell does not lower it; an overload still raises it to the limit, and the calm brings it
// back to the floor, not below.
TEST(ModelUpdatePolicy, FloorSkipsEveryOtherUpdateWhileKeepingUp) {
  ModelUpdatePolicyConfig c;
  c.min_level = 1;
  ModelUpdatePolicy p(c);
  const std::vector<bool> first = feed(&p, range(0, 300));
  EXPECT_EQ(count(first), 150);  // frame 0 updates (no model before it), then every odd one skips
  for (size_t i = 1; i < first.size(); ++i) EXPECT_NE(first[i], first[i - 1]) << "frame " << i;
  EXPECT_EQ(p.stats().level, 1);
  feed(&p, range(300, 320), true);  // a newer frame waiting each time: up to the limit
  EXPECT_EQ(p.stats().level, c.max_skips_in_row);
  feed(&p, range(320, 320 + static_cast<int>(3 * c.calm_s / kPeriod)));
  EXPECT_EQ(p.stats().level, 1);
  // Strided frames still update the model every time (its age bound), floor or not.
  ModelUpdatePolicy strided(c);
  EXPECT_EQ(count(feed(&strided, range(0, 200, 4))), 0);
  // The floor is within the limit: none when skips are not allowed at all.
  c.max_skips_in_row = 0;
  ModelUpdatePolicy off(c);
  EXPECT_EQ(count(feed(&off, range(0, 100))), 0);
}

TEST(ModelUpdatePolicy, OneHiccupIsNoOverload) {
  ModelUpdatePolicy p;
  feed(&p, range(0, 20));
  // Frame 20 missed once, then every frame again.
  const std::vector<bool> s = feed(&p, range(21, 100));
  EXPECT_EQ(count(s), 0);
  EXPECT_EQ(p.stats().level, 0);
  EXPECT_EQ(p.stats().missed, 1u);
}

TEST(ModelUpdatePolicy, MissedFramesMakeConsecutiveFramesSkip) {
  ModelUpdatePolicy p;
  feed(&p, range(0, 10));
  // Two gaps within calm_s: level 1, and frame 13 skips already (the model from 11, 4 periods old at 15).
  EXPECT_EQ(feed(&p, {11, 13}), (std::vector<bool>{false, true}));
  EXPECT_EQ(p.stats().level, 1);
  EXPECT_EQ(p.stats().missed, 2u);
  // Consecutive frames now: every second one skips its update.
  const std::vector<bool> s = feed(&p, range(14, 25));
  for (size_t i = 0; i < s.size(); ++i) EXPECT_EQ(s[i], i % 2 == 1) << "frame " << 14 + i;
  EXPECT_TRUE(p.expectSkipNext(kPeriod));  // 24 updated, 25 would skip
  // Two more gaps: level 2, two skips between updates.
  feed(&p, {26, 28});
  EXPECT_EQ(p.stats().level, 2);
  const std::vector<bool> s2 = feed(&p, range(29, 38));
  int in_row = 0, most_in_row = 0;
  for (bool b : s2) {
    in_row = b ? in_row + 1 : 0;
    most_in_row = std::max(most_in_row, in_row);
  }
  EXPECT_EQ(most_in_row, 2);
  EXPECT_EQ(count(s2), 6);
}

TEST(ModelUpdatePolicy, NewerFrameWaitingSkipsAtOnce) {
  ModelUpdatePolicy p;
  feed(&p, range(0, 10));
  EXPECT_EQ(feed(&p, {10}, true), std::vector<bool>{true});
  EXPECT_EQ(p.stats().level, 1);
  EXPECT_EQ(feed(&p, {11}, true), std::vector<bool>{true});  // level 2: a second skip in a row
  EXPECT_EQ(feed(&p, {12}, true), std::vector<bool>{false});  // no third
}

TEST(ModelUpdatePolicy, CalmLowersTheLevel) {
  ModelUpdatePolicyConfig c;
  c.calm_s = 2.0;  // 30 frames
  ModelUpdatePolicy p(c);
  feed(&p, range(0, 10));
  feed(&p, {11, 13, 15, 17});
  EXPECT_EQ(p.stats().level, 2);
  // 30 frames after the last gap (17), give or take the stamps' rounding: one down; 30 more, the next.
  feed(&p, range(18, 50));
  EXPECT_EQ(p.stats().level, 1);
  feed(&p, range(50, 82));
  EXPECT_EQ(p.stats().level, 0);
  EXPECT_EQ(count(feed(&p, range(82, 120))), 0);
  EXPECT_EQ(p.stats().lowers, 2u);
}

TEST(ModelUpdatePolicy, StridedFramesKeepTheModelFresh) {
  // Every 4th frame taken (a 4x overload): the level rises, but a skip would leave the model 8 periods old
  // at the next frame, over the 6 allowed.
  ModelUpdatePolicy every4th;
  EXPECT_EQ(count(feed(&every4th, range(0, 200, 4))), 0);
  EXPECT_EQ(every4th.stats().level, 2);
  EXPECT_FALSE(every4th.expectSkipNext(kPeriod));
  // Every 3rd: one skip between updates at most (the model 6 periods old at the next frame).
  ModelUpdatePolicy every3rd;
  const std::vector<bool> s = feed(&every3rd, range(0, 300, 3));
  for (size_t i = 1; i < s.size(); ++i) EXPECT_FALSE(s[i] && s[i - 1]) << "two skips in a row at frame " << 3 * i;
  EXPECT_GT(count(s), 40);
  // With a limit of 4 periods, every 2nd frame gets that one skip.
  ModelUpdatePolicyConfig c;
  c.max_model_age_periods = 4.0;
  ModelUpdatePolicy every2nd(c);
  const std::vector<bool> s2 = feed(&every2nd, range(0, 200, 2));
  for (size_t i = 1; i < s2.size(); ++i) EXPECT_FALSE(s2[i] && s2[i - 1]) << "two skips in a row at frame " << 2 * i;
  EXPECT_GT(count(s2), 40);
}

TEST(ModelUpdatePolicy, IrregularGapsKeepTheModelFresh) {
  // A heavy overload's gaps vary: after a gap of 8, one of 2 is no promise that the next comes soon (the
  // stairs at 4x: a skip there, then a gap of 13, and tracking slid 6 cm).
  ModelUpdatePolicy p;
  EXPECT_EQ(count(feed(&p, {0, 8, 10, 21, 23, 36, 38, 50, 52})), 0);
  EXPECT_GT(p.stats().level, 0);
  EXPECT_FALSE(p.expectSkipNext(kPeriod));
  // Once the recent gaps are all short again, skips resume.
  EXPECT_GT(count(feed(&p, range(53, 70))), 0);
}

TEST(ModelUpdatePolicy, NoSkipsWhenNotAllowed) {
  ModelUpdatePolicyConfig c;
  c.max_skips_in_row = 0;
  ModelUpdatePolicy off(c);
  EXPECT_EQ(count(feed(&off, range(0, 100, 2))), 0);
  EXPECT_EQ(count(feed(&off, range(100, 110), true)), 0);
  // The mapping says it cannot skip (lost, no model): no skip, whatever the level.
  ModelUpdatePolicy p;
  feed(&p, {0, 2, 4});
  EXPECT_GT(p.stats().level, 0);
  EXPECT_FALSE(p.skip(100.0 + 5 * kPeriod, kPeriod, true, false));
  // No model update yet at all: nothing to track the next frame against.
  ModelUpdatePolicy fresh;
  EXPECT_FALSE(fresh.skip(100.0, kPeriod, true, true));
}

TEST(ModelUpdatePolicy, TimeGoingBackStartsAgain) {
  ModelUpdatePolicy p;
  feed(&p, {0, 2, 4, 6});
  EXPECT_GT(p.stats().level, 0);
  // A looped bag: the first frame after it is no gap and the level is back to 0.
  EXPECT_FALSE(p.skip(100.0, kPeriod, false, true));
  EXPECT_EQ(p.stats().level, 0);
  EXPECT_GT(p.stats().missed, 0u);  // the counters stay
}

}  // namespace
}  // namespace stm
