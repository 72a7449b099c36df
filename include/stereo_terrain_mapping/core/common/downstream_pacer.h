// Just-in-time starts for an upstream stage whose output a slower downstream stage takes latest-wins.
//
// Under overload a stage that computes every input wastes its CPU on outputs the bottleneck drops (stereo at
// 45 Hz for a mapping that takes 15 of them), and what it does hand over waits in the bottleneck's slot for
// up to a whole frame of the bottleneck's work. On two cores that CPU is the bottleneck's own. The pacer
// lets the upstream stage start its next input when its result will be ready just as the downstream stage
// takes the next one: downstream says, each time it takes an input, when it expects to take the next
// (readyAt), and upstream waits until that time minus its own typical duration. Inputs keep arriving in
// the upstream slot meanwhile, so the one started is the newest.
//
// It never stalls the upstream stage for long: without a downstream signal for idle_s (the downstream stage
// is not running, or not consuming) pacing is off; a signal awaited after an output comes within max_wait_s
// or the stage starts anyway.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "stereo_terrain_mapping/core/common/running_median.h"

namespace stm {

struct DownstreamPacerConfig {
  double idle_s = 1.0;        // no downstream signal for this long: pacing off
  double max_wait_s = 0.25;   // at most this long waiting for one start
  double margin_ms = 3.0;     // started this much earlier than the estimate says, for the hand-over itself
  // An awaited answer is given up this long (or two input periods, if longer) after downstream should have
  // taken the output: when it took its next input, or at the hand-over if that came later. A frame lost on
  // the way (a sync that dropped it) then costs a period or two, not max_wait_s: at a 4x replay two such
  // waits of 0.25 s were a second of walking each, and tracking across them slid 0.3 m.
  double answer_slack_ms = 20.0;
  // How much of its own duration the stage starts ahead of downstream's next take: 1 overlaps the two
  // (just in time: downstream never idles), 0 starts when downstream is expected free (they run one after
  // the other). Overlap pays only with cores to spare: stereo and the mapping each spread over all cores,
  // and on two of them the overlapped stereo took 35 ms instead of 13-23 (2-core EPYC VM, rate 1.0).
  double lead_fraction = 1.0;
  int duration_window = 9;    // own durations whose median is the estimate
};

struct DownstreamPacerStats {
  uint64_t paced_starts = 0;     // starts that waited for the downstream stage
  uint64_t signal_timeouts = 0;  // an awaited signal did not come within max_wait_s
  double last_wait_ms = 0.0;     // how long the last start waited
  double own_duration_ms = 0.0;  // the estimate of the stage's own duration
  bool active = false;           // a downstream signal within idle_s
  bool bottleneck = false;       // at the last start, downstream's frame took longer than an input period
};

class DownstreamPacer {
 public:
  using Clock = std::chrono::steady_clock;

  explicit DownstreamPacer(const DownstreamPacerConfig& config = DownstreamPacerConfig())
      : config_(config), durations_ms_(config.duration_window) {}

  // Downstream took an input and expects to take the next at t.
  void readyAt(Clock::time_point t);
  // Downstream took an input and needs no pacing now (it keeps up, or skipping work will): pacing is off,
  // and no answer is awaited, until its next readyAt. Without this a downstream stage that stops
  // announcing leaves each start waiting max_wait_s for an answer until idle_s has passed.
  void release();
  // This stage hands an output over (downstream will answer with readyAt when it takes it) after working
  // duration_ms on it. Call it before the hand-over itself: the answer may come before that returns.
  void handedOver(double duration_ms);
  // An input arrived in this stage's slot (every one, taken or not): their wall-clock period.
  void inputArrived();
  // The median wall-clock time between inputs, 0 before two arrived.
  double inputPeriodMs() const;
  // Blocks until this stage should start its next input (see above). Returns at once (false) when pacing
  // is off, when downstream is not the bottleneck (its frame takes less than an input period: starting on
  // each input as it arrives keeps them all), or after close(); true when it paced the start.
  bool waitForStart();
  // Wakes waitForStart() for good.
  void close();

  DownstreamPacerStats stats() const;

 private:
  bool activeLocked(Clock::time_point now) const;

  DownstreamPacerConfig config_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  bool closed_ = false;
  bool have_signal_ = false;
  bool awaiting_signal_ = false;   // an output was handed over after the last signal
  Clock::time_point last_signal_, ready_at_, handed_over_at_;
  RunningMedian durations_ms_;
  RunningMedian input_period_ms_{15};
  bool have_input_ = false;
  Clock::time_point last_input_;
  DownstreamPacerStats stats_;
};

}  // namespace stm
