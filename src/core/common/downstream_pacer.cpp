#include "stereo_terrain_mapping/core/common/downstream_pacer.h"

#include <algorithm>

namespace stm {

namespace {

DownstreamPacer::Clock::duration fromMs(double ms) {
  return std::chrono::duration_cast<DownstreamPacer::Clock::duration>(std::chrono::duration<double, std::milli>(ms));
}

}  // namespace

void DownstreamPacer::readyAt(Clock::time_point t) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    have_signal_ = true;
    awaiting_signal_ = false;
    last_signal_ = Clock::now();
    ready_at_ = t;
  }
  changed_.notify_all();
}

void DownstreamPacer::release() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    have_signal_ = false;
    awaiting_signal_ = false;
  }
  changed_.notify_all();
}

void DownstreamPacer::handedOver(double duration_ms) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (duration_ms >= 0.0) durations_ms_.add(duration_ms);
  awaiting_signal_ = true;
  handed_over_at_ = Clock::now();
}

void DownstreamPacer::inputArrived() {
  std::lock_guard<std::mutex> lock(mutex_);
  const Clock::time_point now = Clock::now();
  if (have_input_) input_period_ms_.add(std::chrono::duration<double, std::milli>(now - last_input_).count());
  have_input_ = true;
  last_input_ = now;
}

double DownstreamPacer::inputPeriodMs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return input_period_ms_.median();
}

bool DownstreamPacer::activeLocked(Clock::time_point now) const {
  return have_signal_ && now - last_signal_ < fromMs(1e3 * config_.idle_s);
}

bool DownstreamPacer::waitForStart() {
  std::unique_lock<std::mutex> lock(mutex_);
  const Clock::time_point start = Clock::now();
  if (closed_ || !activeLocked(start)) return false;
  const Clock::time_point give_up = start + fromMs(1e3 * config_.max_wait_s);
  // The answer to the last output: downstream's next take after it took that one.
  const double slack_ms = std::max(config_.answer_slack_ms, input_period_ms_.empty() ? 0.0 : 2.0 * input_period_ms_.median());
  const Clock::time_point answer_by = std::min(give_up, std::max(ready_at_, handed_over_at_) + fromMs(slack_ms));
  if (awaiting_signal_ && !changed_.wait_until(lock, answer_by, [this] { return closed_ || !awaiting_signal_; })) {
    ++stats_.signal_timeouts;
    stats_.last_wait_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    return false;
  }
  if (closed_ || !have_signal_) return false;  // released while the answer was awaited
  // Downstream keeps up with the inputs (its frame is shorter than their period): it is not the
  // bottleneck, and starting on each input as it comes is what keeps every one.
  const double downstream_ms = std::chrono::duration<double, std::milli>(ready_at_ - last_signal_).count();
  stats_.bottleneck = input_period_ms_.empty() || downstream_ms > input_period_ms_.median();
  if (!stats_.bottleneck) {
    stats_.last_wait_ms = 0.0;
    return false;
  }
  const Clock::time_point go = std::min(give_up, ready_at_ - fromMs(config_.lead_fraction * durations_ms_.median() + config_.margin_ms));
  if (go > Clock::now()) {
    ++stats_.paced_starts;
    changed_.wait_until(lock, go, [this] { return closed_; });
  }
  stats_.last_wait_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  return !closed_;
}

void DownstreamPacer::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

DownstreamPacerStats DownstreamPacer::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  DownstreamPacerStats s = stats_;
  s.own_duration_ms = durations_ms_.median();
  s.active = activeLocked(Clock::now());
  return s;
}

}  // namespace stm
