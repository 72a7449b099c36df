#include "stereo_terrain_mapping/core/common/take_share_monitor.h"

namespace stm {

bool TakeShareMonitor::addTaken(double stamp_s, double camera_period_s) {
  if (!stamps_s_.empty() && !(stamp_s > stamps_s_.back())) stamps_s_.clear();  // time went back (or NaN)
  stamps_s_.push_back(stamp_s);
  while (stamp_s - stamps_s_.front() > window_s_) stamps_s_.pop_front();
  const double span_s = stamp_s - stamps_s_.front();
  share_ = 1.0;
  if (camera_period_s > 0.0 && span_s > min_span_s_) {
    // The camera made span / period + 1 frames from the first taken one to this one, both included.
    share_ = static_cast<double>(stamps_s_.size()) / (span_s / camera_period_s + 1.0);
  }
  overloaded_ = share_ < min_share_;
  return overloaded_;
}

}  // namespace stm
