// Seconds on the monotonic clock, as a double, and sleeping until such a time: the clock that control
// loops, timeouts and the serial driver's stamps run on (never ROS time, which a bag replay can stop).
#pragma once

#include <chrono>
#include <thread>

namespace stm {

inline double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline void sleepUntilSteady(double t) {
  std::this_thread::sleep_until(std::chrono::steady_clock::time_point(
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t))));
}

}  // namespace stm
