// Just-in-time starts: without a downstream signal, or while downstream keeps up with the inputs, the stage
// is never held; with one that is the bottleneck it starts its own typical duration (plus the margin)
// before downstream's next take; an answer that does not come holds it
// at most max_wait_s; close() releases it. Times are asserted with margins for a loaded 2-core machine:
// each wait is a lower bound by construction (condition_variable::wait_until) and an upper bound loose
// enough for scheduling delays, never a sleep standing in for synchronisation.
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/downstream_pacer.h"
#include "stereo_terrain_mapping/core/common/running_median.h"

namespace stm {
namespace {

using Clock = DownstreamPacer::Clock;

double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

TEST(RunningMedian, IsTheMiddleOfTheLastWindowValues) {
  RunningMedian m(3);
  EXPECT_TRUE(m.empty());
  EXPECT_EQ(m.median(), 0.0);
  for (double v : {100.0, 1.0, 2.0, 3.0}) m.add(v);  // 100 has left the window
  EXPECT_EQ(m.median(), 2.0);
  m.add(50.0);
  EXPECT_EQ(m.median(), 3.0);
}

TEST(DownstreamPacer, NeverHoldsWithoutADownstreamSignal) {
  DownstreamPacer pacer;
  pacer.handedOver(30.0);
  const Clock::time_point t0 = Clock::now();
  EXPECT_FALSE(pacer.waitForStart());
  EXPECT_LT(msSince(t0), 20.0);
  EXPECT_FALSE(pacer.stats().active);
  EXPECT_EQ(pacer.stats().paced_starts, 0u);
}

TEST(DownstreamPacer, StartsItsOwnDurationBeforeDownstreamsNextTake) {
  DownstreamPacerConfig c;
  c.margin_ms = 5.0;
  DownstreamPacer pacer(c);
  pacer.handedOver(30.0);
  const Clock::time_point t0 = Clock::now();
  pacer.readyAt(t0 + std::chrono::milliseconds(120));  // downstream took it; next take in 120 ms
  EXPECT_TRUE(pacer.waitForStart());
  const double waited = msSince(t0);
  EXPECT_GE(waited, 120.0 - 30.0 - 5.0 - 1.0);  // 85 ms: starts 30 + 5 ms ahead of the take
  EXPECT_LT(waited, 120.0);
  const DownstreamPacerStats s = pacer.stats();
  EXPECT_TRUE(s.active);
  EXPECT_EQ(s.paced_starts, 1u);
  EXPECT_DOUBLE_EQ(s.own_duration_ms, 30.0);
}

TEST(DownstreamPacer, DoesNotHoldWhileDownstreamKeepsUpWithTheInputs) {
  // Inputs 40 ms apart, downstream's frame 20 ms: it is not the bottleneck; each input starts as it comes.
  DownstreamPacer pacer;
  pacer.inputArrived();
  std::this_thread::sleep_for(std::chrono::milliseconds(40));  // the inputs' period, not synchronisation
  pacer.inputArrived();
  EXPECT_GE(pacer.inputPeriodMs(), 39.0);
  pacer.handedOver(5.0);
  const Clock::time_point t0 = Clock::now();
  pacer.readyAt(t0 + std::chrono::milliseconds(20));
  EXPECT_FALSE(pacer.waitForStart());
  EXPECT_LT(msSince(t0), 15.0);
  EXPECT_FALSE(pacer.stats().bottleneck);
  // Downstream slows to 150 ms a frame: now it is, and the start is held.
  pacer.handedOver(5.0);
  const Clock::time_point t1 = Clock::now();
  pacer.readyAt(t1 + std::chrono::milliseconds(150));
  EXPECT_TRUE(pacer.waitForStart());
  EXPECT_GE(msSince(t1), 150.0 - 5.0 - 3.0 - 1.0);
  EXPECT_TRUE(pacer.stats().bottleneck);
}

TEST(DownstreamPacer, WaitsForTheAnswerToItsLastOutput) {
  // The signal before the hand-over is old news: the stage waits for downstream to take the new output,
  // here 40 ms late (within the answer's slack).
  DownstreamPacerConfig c;
  c.answer_slack_ms = 100.0;
  DownstreamPacer pacer(c);
  pacer.readyAt(Clock::now());
  pacer.handedOver(10.0);
  const Clock::time_point t0 = Clock::now();
  std::thread downstream([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(40));  // the downstream stage's own work
    pacer.readyAt(Clock::now() + std::chrono::milliseconds(50));
  });
  pacer.waitForStart();
  const double waited = msSince(t0);
  downstream.join();
  EXPECT_GE(waited, 40.0 + 50.0 - 10.0 - 3.0 - 1.0);
  EXPECT_LT(waited, 200.0);
  EXPECT_EQ(pacer.stats().signal_timeouts, 0u);
}

TEST(DownstreamPacer, AnAnswerThatDoesNotComeHoldsAtMostMaxWait) {
  DownstreamPacerConfig c;
  c.max_wait_s = 0.05;
  c.answer_slack_ms = 1000.0;  // max_wait the tighter bound
  DownstreamPacer pacer(c);
  pacer.readyAt(Clock::now());
  pacer.handedOver(10.0);  // downstream never takes it (it dropped the frame, or is gone)
  const Clock::time_point t0 = Clock::now();
  pacer.waitForStart();
  const double waited = msSince(t0);
  EXPECT_GE(waited, 49.0);
  EXPECT_LT(waited, 250.0);
  EXPECT_EQ(pacer.stats().signal_timeouts, 1u);
}

TEST(DownstreamPacer, AnAnswerIsGivenUpSoonAfterDownstreamShouldHaveTakenTheOutput) {
  DownstreamPacerConfig c;
  c.answer_slack_ms = 30.0;  // max_wait 0.25 s
  DownstreamPacer pacer(c);
  const Clock::time_point t0 = Clock::now();
  pacer.readyAt(t0 + std::chrono::milliseconds(40));  // downstream's next take in 40 ms
  pacer.handedOver(10.0);                              // ... which never comes (the frame was lost)
  pacer.waitForStart();
  const double waited = msSince(t0);
  EXPECT_GE(waited, 40.0 + 30.0 - 1.0);
  EXPECT_LT(waited, 200.0);  // not max_wait's 250
  EXPECT_EQ(pacer.stats().signal_timeouts, 1u);
}

TEST(DownstreamPacer, ReleaseEndsPacingAndTheAwaitedAnswer) {
  DownstreamPacerConfig c;
  c.answer_slack_ms = 1000.0;  // released below, never given up
  DownstreamPacer pacer(c);    // max_wait 0.25 s, idle 1 s
  pacer.handedOver(10.0);
  pacer.readyAt(Clock::now() + std::chrono::milliseconds(100));
  EXPECT_TRUE(pacer.stats().active);
  // Downstream takes the next output and says it needs no pacing: neither the answer nor its ready time
  // holds the next start, although its last signal is within idle_s.
  pacer.handedOver(10.0);
  pacer.release();
  const Clock::time_point t0 = Clock::now();
  EXPECT_FALSE(pacer.waitForStart());
  EXPECT_LT(msSince(t0), 20.0);
  EXPECT_FALSE(pacer.stats().active);
  EXPECT_EQ(pacer.stats().signal_timeouts, 0u);
  // A release while the stage already waits for the answer lets it go at once.
  pacer.readyAt(Clock::now());
  pacer.handedOver(10.0);
  const Clock::time_point t1 = Clock::now();
  std::thread downstream([&] { pacer.release(); });
  pacer.waitForStart();
  downstream.join();
  EXPECT_LT(msSince(t1), 240.0);  // released, not timed out
  EXPECT_EQ(pacer.stats().signal_timeouts, 0u);
}

TEST(DownstreamPacer, ADistantReadyTimeHoldsAtMostMaxWaitAndCloseReleases) {
  DownstreamPacerConfig c;
  c.max_wait_s = 0.05;
  DownstreamPacer far(c);
  far.handedOver(10.0);
  far.readyAt(Clock::now() + std::chrono::seconds(5));
  Clock::time_point t0 = Clock::now();
  far.waitForStart();
  EXPECT_LT(msSince(t0), 250.0);

  DownstreamPacer pacer;  // max_wait 0.25 s
  pacer.handedOver(10.0);
  pacer.readyAt(Clock::now() + std::chrono::seconds(5));
  t0 = Clock::now();
  std::thread closer([&] { pacer.close(); });
  pacer.waitForStart();
  closer.join();
  EXPECT_LT(msSince(t0), 240.0);  // released by close(), not by max_wait
  pacer.waitForStart();           // closed: returns at once
}

}  // namespace
}  // namespace stm
