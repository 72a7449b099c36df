// Pairs the left and right cameras' frames by timestamp: a frame waits (up to max_pending per side) for
// its partner within the tolerance; a frame that can no longer be paired (its partner was dropped, or an
// older frame is superseded) is dropped and counted.
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <optional>
#include <utility>

namespace stm {

struct PairingStats {
  uint64_t pairs = 0, dropped_left = 0, dropped_right = 0;
};

template <class Frame>
class FramePairer {
 public:
  explicit FramePairer(int64_t tolerance_ns, std::size_t max_pending = 3)
      : tolerance_ns_(tolerance_ns), max_pending_(max_pending) {}

  // May be called from another thread (dynamic_reconfigure) while push() runs.
  void setTolerance(int64_t tolerance_ns) { tolerance_ns_ = tolerance_ns; }
  // Adds a frame; returns (left, right) when it completes a pair.
  std::optional<std::pair<Frame, Frame>> push(bool left, int64_t stamp_ns, Frame frame) {
    auto& mine = left ? left_ : right_;
    auto& other = left ? right_ : left_;
    // The partner: the other side's frame closest in time, within the tolerance.
    auto best = other.end();
    int64_t best_dt = 0;
    const int64_t tolerance_ns = tolerance_ns_;
    for (auto it = other.begin(); it != other.end(); ++it) {
      const int64_t dt = std::llabs(it->first - stamp_ns);
      if (dt <= tolerance_ns && (best == other.end() || dt < best_dt)) {
        best = it;
        best_dt = dt;
      }
    }
    if (best != other.end()) {
      // Frames on the other side older than the partner will never pair: drop them.
      const std::size_t older = static_cast<std::size_t>(best - other.begin());
      (left ? stats_.dropped_right : stats_.dropped_left) += older;
      Frame partner = std::move(best->second);
      other.erase(other.begin(), best + 1);
      // And my own older frames waiting for a partner that came too late.
      (left ? stats_.dropped_left : stats_.dropped_right) += mine.size();
      mine.clear();
      ++stats_.pairs;
      if (left) return std::make_pair(std::move(frame), std::move(partner));
      return std::make_pair(std::move(partner), std::move(frame));
    }
    mine.emplace_back(stamp_ns, std::move(frame));
    while (mine.size() > max_pending_) {
      mine.pop_front();
      ++(left ? stats_.dropped_left : stats_.dropped_right);
    }
    return std::nullopt;
  }
  void clear() {
    left_.clear();
    right_.clear();
  }
  const PairingStats& stats() const { return stats_; }
  std::size_t pending() const { return left_.size() + right_.size(); }

 private:
  std::atomic<int64_t> tolerance_ns_;
  std::size_t max_pending_;
  std::deque<std::pair<int64_t, Frame>> left_, right_;
  PairingStats stats_;
};

}  // namespace stm
