// Latest-wins hand-over: the worker always gets the newest item, stale ones are counted with their wait,
// close() ends a blocked worker, and an exception in the work is counted and does not end the worker.
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/latest_slot.h"
#include "stereo_terrain_mapping/core/common/latest_worker.h"

namespace stm {
namespace {

TEST(LatestSlot, NewestWinsAndTheStaleOnesAreCounted) {
  LatestSlot<int> slot;
  EXPECT_FALSE(slot.pending());
  EXPECT_FALSE(slot.put(1));
  EXPECT_TRUE(slot.put(2));
  EXPECT_TRUE(slot.put(3));
  EXPECT_TRUE(slot.pending());
  std::optional<int> v = slot.take();
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(*v, 3);
  EXPECT_FALSE(slot.pending());
  const LatestSlotStats s = slot.stats();
  EXPECT_EQ(s.offered, 3u);
  EXPECT_EQ(s.taken, 1u);
  EXPECT_EQ(s.dropped, 2u);
  EXPECT_GE(s.max_dropped_wait_ms, s.last_dropped_wait_ms);
  EXPECT_GE(s.last_dropped_wait_ms, 0.0);
  // Nothing waiting: takeFor times out empty.
  EXPECT_FALSE(slot.takeFor(std::chrono::milliseconds(1)).has_value());
}

TEST(LatestSlot, DroppedWaitIsTheStaleItemsAge) {
  LatestSlot<int> slot;
  slot.put(1);
  std::this_thread::sleep_for(std::chrono::milliseconds(30));  // the age to measure, not synchronisation
  slot.put(2);
  EXPECT_GE(slot.stats().last_dropped_wait_ms, 29.0);
}

TEST(LatestSlot, CloseWakesABlockedTakeAndKeepsNothing) {
  LatestSlot<int> slot;
  std::optional<int> got = 42;
  std::thread worker([&] { got = slot.take(); });
  slot.close();
  worker.join();
  EXPECT_FALSE(got.has_value());
  EXPECT_FALSE(slot.put(5));
  EXPECT_FALSE(slot.pending());
  EXPECT_TRUE(slot.closed());
}

TEST(LatestWorker, ProcessesTheNewestAndSurvivesExceptions) {
  LatestWorker<int> worker;
  std::mutex m;
  std::condition_variable cv;
  std::vector<int> seen;
  std::vector<std::string> errors;
  bool release = false;
  worker.start(
      [&](int& v) {
        std::unique_lock<std::mutex> lock(m);
        if (v == 1) cv.wait(lock, [&] { return release; });  // the worker is busy while 2, 3, 4 arrive
        if (v == 4) throw std::runtime_error("bad frame 4");
        seen.push_back(v);
        cv.notify_all();
      },
      [&](const std::string& what) {
        std::lock_guard<std::mutex> lock(m);
        errors.push_back(what);
        cv.notify_all();
      });
  worker.put(1);
  // Wait until the worker has taken 1 (the slot is empty again), then offer three while it is busy.
  while (worker.stats().taken < 1) std::this_thread::yield();
  worker.put(2);
  worker.put(3);
  worker.put(4);
  EXPECT_TRUE(worker.behind());
  {
    std::unique_lock<std::mutex> lock(m);
    release = true;
    cv.notify_all();
    cv.wait(lock, [&] { return errors.size() == 1; });
  }
  worker.put(5);
  {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return seen.size() == 2; });
  }
  worker.stop();
  EXPECT_EQ(seen, (std::vector<int>{1, 5}));  // 2 and 3 were stale when the worker came back; 4 threw
  EXPECT_EQ(errors, (std::vector<std::string>{"bad frame 4"}));
  EXPECT_EQ(worker.errors(), 1u);
  EXPECT_EQ(worker.stats().dropped, 2u);
}

TEST(LatestWorker, CallsBeforeTakeBeforeEachItemAndTakesTheNewestAfterIt) {
  // A paced stage waits in before_take; what arrived meanwhile is the one it then takes.
  LatestWorker<int> worker;
  std::mutex m;
  std::condition_variable cv;
  std::vector<int> seen;
  int before_calls = 0;
  bool hold = true;
  worker.setBeforeTake([&] {
    std::unique_lock<std::mutex> lock(m);
    ++before_calls;
    cv.notify_all();
    cv.wait(lock, [&] { return !hold || seen.size() >= 2; });
  });
  worker.start(
      [&](int& v) {
        std::lock_guard<std::mutex> lock(m);
        seen.push_back(v);
        cv.notify_all();
      },
      nullptr);
  {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return before_calls == 1; });  // held before its first take
  }
  worker.put(1);
  worker.put(2);  // 1 is stale before the worker is released
  {
    std::unique_lock<std::mutex> lock(m);
    hold = false;
    cv.notify_all();
    cv.wait(lock, [&] { return seen.size() == 1 && before_calls == 2; });
  }
  worker.put(3);
  {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return seen.size() == 2; });
  }
  worker.stop();
  EXPECT_EQ(seen, (std::vector<int>{2, 3}));
  EXPECT_GE(before_calls, 2);
}

TEST(LatestWorker, RunsAtTheNicenessAskedFor) {
  // Raising a thread's niceness needs no privilege; the worker's own thread has it, the caller keeps its own.
  const int base = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
  LatestWorker<int> worker;
  std::mutex m;
  std::condition_variable cv;
  int seen = -100;
  std::string error;
  worker.start(
      [&](int&) {
        std::lock_guard<std::mutex> lock(m);
        seen = getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)));
        cv.notify_all();
      },
      [&](const std::string& what) { error = what; }, 5);
  worker.put(1);
  std::unique_lock<std::mutex> lock(m);
  cv.wait(lock, [&] { return seen != -100; });
  lock.unlock();
  worker.stop();
  EXPECT_EQ(seen, std::min(19, base + 5)) << error;
  EXPECT_EQ(getpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid))), base);
}

}  // namespace
}  // namespace stm
