// A stage's own worker thread behind a LatestSlot: subscriber callbacks only put() (microseconds, so the
// middleware's queues never fill), and the worker processes the newest item whenever it is free. An
// exception from the work is caught, counted and handed to on_error; the worker goes on with the next item.
#pragma once

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstring>
#include <cstdint>
#include <exception>
#include <functional>
#include <string>
#include <thread>
#include <utility>

#include "stereo_terrain_mapping/core/common/latest_slot.h"

namespace stm {

template <typename T>
class LatestWorker {
 public:
  using Work = std::function<void(T&)>;
  using OnError = std::function<void(const std::string&)>;

  LatestWorker() = default;
  LatestWorker(const LatestWorker&) = delete;
  LatestWorker& operator=(const LatestWorker&) = delete;
  ~LatestWorker() { stop(); }

  // Starts the thread. Call once, after everything `work` touches is ready. nice: the thread's niceness
  // relative to the process (Linux: per thread; 0 leaves it), for giving upstream stages less CPU than
  // downstream ones when the cores are short; on_error gets a message if it cannot be set.
  void start(Work work, OnError on_error, int nice = 0) {
    work_ = std::move(work);
    on_error_ = std::move(on_error);
    thread_ = std::thread([this, nice] {
      if (nice != 0) {
        errno = 0;
        const int base = getpriority(PRIO_PROCESS, 0);
        if (setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), base + nice) != 0 && on_error_)
          on_error_(std::string("cannot set the worker's niceness: ") + std::strerror(errno));
      }
      run();
    });
  }
  // Closes the slot and joins the thread (the item in progress finishes first). Idempotent.
  void stop() {
    slot_.close();
    if (thread_.joinable()) thread_.join();
  }

  // Called on the worker thread before each take (set before start()): a stage paced by its downstream
  // stage waits there (DownstreamPacer::waitForStart), so that the item it then takes is the newest.
  void setBeforeTake(std::function<void()> before_take) { before_take_ = std::move(before_take); }

  bool put(T item) { return slot_.put(std::move(item)); }
  // From before_take: LatestSlot::waitFresh.
  template <typename Rep1, typename Period1, typename Rep2, typename Period2>
  void waitFresh(std::chrono::duration<Rep1, Period1> max_age, std::chrono::duration<Rep2, Period2> timeout) {
    slot_.waitFresh(max_age, timeout);
  }
  // True when a newer item waits: the stage is behind. For the work itself to decide what may skip.
  bool behind() const { return slot_.pending(); }
  LatestSlotStats stats() const { return slot_.stats(); }
  uint64_t errors() const { return errors_; }

 private:
  void run() {
    while (true) {
      if (before_take_ && !slot_.closed()) before_take_();
      std::optional<T> item = slot_.take();
      if (!item) break;
      try {
        work_(*item);
      } catch (const std::exception& e) {
        ++errors_;
        if (on_error_) on_error_(e.what());
      } catch (...) {
        ++errors_;
        if (on_error_) on_error_("unknown exception");
      }
    }
  }

  LatestSlot<T> slot_;
  Work work_;
  OnError on_error_;
  std::function<void()> before_take_;
  std::atomic<uint64_t> errors_{0};
  std::thread thread_;
};

}  // namespace stm
