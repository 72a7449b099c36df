#include "stereo_terrain_mapping/core/capture/clock_mapper.h"

#include <algorithm>
#include <cstdlib>

namespace stm {

void ClockMapper::reset() {
  offsets_.clear();
  offset_ns_ = last_excess_ns_ = 0;
}

void ClockMapper::observe(int64_t camera_ns, int64_t host_ns) {
  const int64_t offset = host_ns - camera_ns;
  if (!offsets_.empty() && std::llabs(offset - offset_ns_) > jump_ns_) {
    ++jumps_;
    offsets_.clear();
  }
  offsets_.push_back(offset);
  while (static_cast<int>(offsets_.size()) > window_) offsets_.pop_front();
  offset_ns_ = *std::min_element(offsets_.begin(), offsets_.end());
  last_excess_ns_ = offset - offset_ns_;
}

}  // namespace stm
