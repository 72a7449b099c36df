// A subscriber callback that cannot take the manager down: roscpp catches nothing a subscriber callback
// throws (services it does), and in a nodelet manager that ends every stage. The body's exception is
// counted, logged throttled with what it was processing, and the node goes on.
#pragma once

#include <atomic>
#include <cstdint>
#include <exception>

#include <ros/console.h>

namespace stm {

template <typename F>
bool runGuarded(const char* what, std::atomic<uint64_t>* errors, F&& body) {
  try {
    body();
    return true;
  } catch (const std::exception& e) {
    ++*errors;
    ROS_ERROR_THROTTLE(5.0, "%s failed: %s; skipped (%lu so far)", what, e.what(),
                       static_cast<unsigned long>(errors->load()));
  } catch (...) {
    ++*errors;
    ROS_ERROR_THROTTLE(5.0, "%s failed with a non-standard exception; skipped (%lu so far)", what,
                       static_cast<unsigned long>(errors->load()));
  }
  return false;
}

}  // namespace stm
