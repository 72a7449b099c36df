// The median of the last `window` values: a stage's typical duration, robust to the odd slow frame.
#pragma once

#include <algorithm>
#include <deque>
#include <vector>

namespace stm {

class RunningMedian {
 public:
  explicit RunningMedian(int window = 9) : window_(std::max(1, window)) {}

  void add(double v) {
    values_.push_back(v);
    while (static_cast<int>(values_.size()) > window_) values_.pop_front();
  }
  // 0 before the first value.
  double median() const {
    if (values_.empty()) return 0.0;
    std::vector<double> v(values_.begin(), values_.end());
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  }
  bool empty() const { return values_.empty(); }

 private:
  int window_;
  std::deque<double> values_;
};

}  // namespace stm
