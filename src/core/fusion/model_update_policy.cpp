#include "stereo_terrain_mapping/core/fusion/model_update_policy.h"

#include <algorithm>
#include <cmath>

namespace stm {

void ModelUpdatePolicy::reset() {
  const ModelUpdatePolicyStats totals = stats_;
  *this = ModelUpdatePolicy(config_);
  // The counters are the node's life; only the level starts again.
  stats_ = totals;
  stats_.level = floorLevel();
}

int ModelUpdatePolicy::floorLevel() const {
  return std::clamp(config_.min_level, 0, std::max(0, config_.max_skips_in_row));
}

void ModelUpdatePolicy::raise(double stamp_s) {
  if (stats_.level < config_.max_skips_in_row) {
    ++stats_.level;
    ++stats_.raises;
  }
  last_change_s_ = stamp_s;
}

bool ModelUpdatePolicy::ageAllows(double next_stamp_s, double period_s) const {
  if (!have_update_) return false;
  if (!(period_s > 0.0)) return true;  // no period: the count in a row is the only bound
  // A millionth of a period of slack: stamps of a camera at a fixed rate, in double seconds.
  return next_stamp_s - last_update_s_ <= (config_.max_model_age_periods + 1e-6) * period_s;
}

bool ModelUpdatePolicy::skip(double stamp_s, double period_s, bool newer_waiting, bool may_skip) {
  if (have_taken_ && !(stamp_s > last_taken_s_)) reset();  // time went back: a new sequence
  // The configuration may have changed since the last frame (the nodelet sets max_skips_in_row each frame).
  const int floor = floorLevel();
  stats_.level = std::clamp(stats_.level, floor, std::max(floor, config_.max_skips_in_row));
  bool gap_miss = false;
  double gap_s = 0.0;
  if (have_taken_) {
    gap_s = stamp_s - last_taken_s_;
    if (period_s > 0.0 && gap_s > config_.miss_gap_periods * period_s) {
      gap_miss = true;
      stats_.missed += static_cast<uint64_t>(std::max(1.0, std::round(gap_s / period_s) - 1.0));
    }
  }
  if (newer_waiting) {
    raise(stamp_s);
  } else if (gap_miss) {
    if (have_miss_ && stamp_s - last_miss_s_ <= config_.calm_s) raise(stamp_s);
  } else if (stats_.level > floor && stamp_s - std::max(last_miss_s_, last_change_s_) >= config_.calm_s) {
    --stats_.level;
    ++stats_.lowers;
    last_change_s_ = stamp_s;
  }
  if (newer_waiting || gap_miss) {
    have_miss_ = true;
    last_miss_s_ = stamp_s;
  }
  if (have_taken_) {
    gaps_s_.push_back(gap_s);
    while (static_cast<int>(gaps_s_.size()) > std::max(1, config_.recent_gaps)) gaps_s_.pop_front();
  }
  have_taken_ = true;
  last_taken_s_ = stamp_s;
  const bool skip = may_skip && skips_in_row_ < stats_.level && ageAllows(stamp_s + longestRecentGap(period_s), period_s);
  if (skip) {
    ++skips_in_row_;
    ++stats_.skipped;
  }
  return skip;
}

void ModelUpdatePolicy::modelUpdated(double stamp_s) {
  have_update_ = true;
  last_update_s_ = stamp_s;
  skips_in_row_ = 0;
}

double ModelUpdatePolicy::longestRecentGap(double period_s) const {
  double longest = period_s;
  for (double g : gaps_s_) longest = std::max(longest, g);
  return longest;
}

bool ModelUpdatePolicy::expectSkipNext(double period_s) const {
  if (!have_taken_ || skips_in_row_ >= stats_.level) return false;
  const double gap_s = longestRecentGap(period_s);
  return ageAllows(last_taken_s_ + 2.0 * gap_s, period_s);
}

}  // namespace stm
