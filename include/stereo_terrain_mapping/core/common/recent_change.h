// "Did this counter grow in the last N seconds?": diagnostics report a node's recent state, not its whole
// life; one bad frame an hour ago must not keep a stage at WARN. Fed the counter's value whenever the
// diagnostics run (0.5 s here), so the sites that count need not know about it.
#pragma once

#include <cstdint>

namespace stm {

class RecentChange {
 public:
  explicit RecentChange(double window_s = 10.0) : window_s_(window_s) {}
  // value: the counter now; now_s: a steady clock. True while the counter grew within the window.
  bool grewWithin(uint64_t value, double now_s) {
    if (value != last_value_) {
      if (value > last_value_) last_change_s_ = now_s;
      last_value_ = value;
    }
    return last_change_s_ >= 0.0 && now_s - last_change_s_ < window_s_;
  }
  double windowS() const { return window_s_; }

 private:
  double window_s_;
  uint64_t last_value_ = 0;
  double last_change_s_ = -1.0;
};

}  // namespace stm
