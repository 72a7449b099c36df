// Whether a stage keeps up with its input: the share of the camera's frames it took over the last window,
// from the stamps of the frames it took and the camera's period. The mapping announces its next take to
// stereo only while overloaded (downstream_pacer.h), since pacing a stage that keeps up only delays it.
#pragma once

#include <deque>

namespace stm {

class TakeShareMonitor {
 public:
  // Overloaded: under min_share of the frames the camera made in the last window_s were taken, judged once
  // the taken stamps span at least min_span_s (a start, or the first frame after a pause, is no evidence).
  explicit TakeShareMonitor(double window_s = 2.0, double min_span_s = 0.5, double min_share = 0.7)
      : window_s_(window_s), min_span_s_(min_span_s), min_share_(min_share) {}

  // A frame taken at stamp_s (seconds, the camera's clock), with the camera's period (s; 0 or less:
  // unknown, never overloaded). A stamp not after the last one (a bag looped) starts the window again.
  // Returns overloaded().
  bool addTaken(double stamp_s, double camera_period_s);

  bool overloaded() const { return overloaded_; }
  // The share of the camera's frames taken over the window, 1 while there is too little to judge.
  double share() const { return share_; }

 private:
  double window_s_, min_span_s_, min_share_;
  std::deque<double> stamps_s_;
  bool overloaded_ = false;
  double share_ = 1.0;
};

}  // namespace stm
