// Camera clock to host clock. Each frame gives a pair (camera timestamp, host time it arrived); the host time
// is later by a latency that is never negative, so the smallest offset host - camera over a recent window is
// the best estimate of the clock offset (the frames that came through fastest). The window forgets, so a
// drifting camera clock is followed; a jump (the camera restarted, its clock reset) starts over.
#pragma once

#include <cstdint>
#include <deque>

namespace stm {

class ClockMapper {
 public:
  explicit ClockMapper(int window = 200, int64_t jump_ns = 1000000000) : window_(window), jump_ns_(jump_ns) {}

  void observe(int64_t camera_ns, int64_t host_ns);
  // The host time of a camera timestamp; the camera timestamp itself before any observation.
  int64_t toHost(int64_t camera_ns) const { return camera_ns + offset_ns_; }
  int64_t offsetNs() const { return offset_ns_; }
  // Arrival latency of the last frame beyond the fastest one in the window, ns.
  int64_t lastExcessNs() const { return last_excess_ns_; }
  int jumps() const { return jumps_; }
  void reset();

 private:
  int window_;
  int64_t jump_ns_;
  std::deque<int64_t> offsets_;
  int64_t offset_ns_ = 0, last_excess_ns_ = 0;
  int jumps_ = 0;
};

}  // namespace stm
