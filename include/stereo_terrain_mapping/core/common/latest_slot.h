// Latest-wins hand-over between a producer (a subscriber callback) and one worker thread: the slot holds
// at most one item, a new one replaces the one still waiting, and the worker always takes the newest.
// This is what keeps a slow stage's latency bounded by its own work: it never works through a queue of
// frames that are already stale (a ROS subscriber queue of N delivers the oldest of N first).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <utility>

namespace stm {

struct LatestSlotStats {
  uint64_t offered = 0;        // items put
  uint64_t taken = 0;          // items the worker took
  uint64_t dropped = 0;        // items replaced before the worker took them (stale: a newer one came)
  double last_dropped_wait_ms = 0.0;  // how long the last dropped item had waited when it was replaced
  double max_dropped_wait_ms = 0.0;
  double last_taken_wait_ms = 0.0;    // how long the last taken item had waited in the slot
};

template <typename T>
class LatestSlot {
 public:
  using Clock = std::chrono::steady_clock;

  // Stores item, replacing (and counting) any item still waiting. Returns true when one was replaced.
  bool put(T item) {
    bool replaced = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const Clock::time_point now = Clock::now();
      ++stats_.offered;
      if (closed_) return false;
      if (item_) {
        replaced = true;
        ++stats_.dropped;
        stats_.last_dropped_wait_ms = msBetween(arrival_, now);
        if (stats_.last_dropped_wait_ms > stats_.max_dropped_wait_ms)
          stats_.max_dropped_wait_ms = stats_.last_dropped_wait_ms;
      }
      item_ = std::move(item);
      arrival_ = now;
    }
    ready_.notify_one();
    return replaced;
  }

  // Blocks until an item is there (returns it) or close() was called (returns nothing).
  std::optional<T> take() {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [this] { return item_.has_value() || closed_; });
    return takeLocked();
  }

  // As take(), but returns nothing after `timeout` without an item.
  template <typename Rep, typename Period>
  std::optional<T> takeFor(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait_for(lock, timeout, [this] { return item_.has_value() || closed_; });
    return takeLocked();
  }

  // Waits (at most `timeout`) until the item waiting is no older than max_age: a newer one arrives, or the
  // one there is young enough already. For a paced worker that would rather wait a fraction of a frame
  // period for a fresh input than start on one that has aged most of a period (see DownstreamPacer).
  template <typename Rep1, typename Period1, typename Rep2, typename Period2>
  void waitFresh(std::chrono::duration<Rep1, Period1> max_age, std::chrono::duration<Rep2, Period2> timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait_for(lock, timeout, [&] { return closed_ || (item_ && Clock::now() - arrival_ <= max_age); });
  }

  // True when an item is waiting: the worker is behind (a newer frame arrived while it worked).
  bool pending() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return item_.has_value();
  }

  // Wakes the worker for good: take() returns nothing from now on; put() still counts but keeps nothing.
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
      item_.reset();
    }
    ready_.notify_all();
  }
  bool closed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return closed_;
  }

  LatestSlotStats stats() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return stats_;
  }

 private:
  static double msBetween(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  }
  std::optional<T> takeLocked() {
    if (closed_ || !item_) return std::nullopt;
    std::optional<T> out = std::move(item_);
    item_.reset();
    ++stats_.taken;
    stats_.last_taken_wait_ms = msBetween(arrival_, Clock::now());
    return out;
  }

  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::optional<T> item_;
  Clock::time_point arrival_;
  bool closed_ = false;
  LatestSlotStats stats_;
};

}  // namespace stm
