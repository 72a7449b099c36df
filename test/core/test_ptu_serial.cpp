// The driver over a real serial line: termios on a pseudo-terminal, with the simulated unit on its other
// end in real time. Waits are loops of control cycles until a condition holds or a deadline passes, never a
// fixed sleep standing in for synchronisation.
#include <gtest/gtest.h>

#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "stereo_terrain_mapping/core/common/steady_clock.h"
#include "stereo_terrain_mapping/core/ptu/ptu_driver.h"
#include "stereo_terrain_mapping/core/ptu/pty_simulator_server.h"

namespace stm {
namespace {

class PtuSerial : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/stm_ptu_test_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    config_.link_path = dir_ + "/ptu";
  }
  void TearDown() override {
    server_.reset();
    ::rmdir(dir_.c_str());
  }
  void startServer() {
    if (!server_) server_ = std::make_unique<PtySimulatorServer>(config_);
    ASSERT_TRUE(server_->start()) << server_->error();
  }
  PtuDriverConfig driverConfig() const {
    PtuDriverConfig c;
    c.device = config_.link_path;
    c.reply_timeout_s = 0.1;
    return c;
  }
  // Runs 60 Hz exchanges with the given velocities until done() or the deadline; true if done() held.
  bool cycleUntil(PtuDriver* d, double pan_v, double tilt_v, const std::function<bool(const PtuJointReading&)>& done,
                  double deadline_s, PtuJointReading* last = nullptr) {
    const double end = steadySeconds() + deadline_s;
    PtuJointReading r;
    while (steadySeconds() < end) {
      if (d->exchange(pan_v, tilt_v, &r)) {
        if (last) *last = r;
        if (done(r)) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(16));  // the control period, not a synchronisation
    }
    return false;
  }

  std::string dir_;
  PtySimulatorConfig config_;
  std::unique_ptr<PtySimulatorServer> server_;
};

TEST_F(PtuSerial, ConnectReadsTheUnitsOwnLimits) {
  // A unit that differs from the paper's: the driver must read, not assume.
  config_.unit.limits.pan.resolution_arcsec = 92.5714;
  config_.unit.limits.pan.max_position = 5000;
  config_.unit.limits.tilt.min_position = -1500;
  config_.unit.limits.tilt.max_speed = 3000;
  startServer();
  PtuDriver d(driverConfig(), steadySeconds);
  ASSERT_TRUE(d.connect()) << d.error();
  EXPECT_NEAR(d.unitLimits().pan.resolution_arcsec, 92.5714, 1e-4);
  EXPECT_EQ(d.unitLimits().pan.max_position, 5000);
  EXPECT_EQ(d.unitLimits().tilt.min_position, -1500);
  EXPECT_EQ(d.unitLimits().tilt.max_speed, 3000);
  EXPECT_TRUE(d.hasCombinedQuery());
  // Tilt is flipped: the unit's -1500 (down) is the joint's +1500 positions.
  EXPECT_NEAR(d.tiltRange().max_rad, 1500 * d.unitLimits().tilt.radPerPosition(), 1e-12);
}

TEST_F(PtuSerial, VelocityCommandsMoveTheUnitAndReadingsFollow) {
  startServer();
  PtuDriver d(driverConfig(), steadySeconds);
  ASSERT_TRUE(d.connect()) << d.error();
  PtuJointReading r;
  const double t0 = steadySeconds();
  ASSERT_TRUE(cycleUntil(&d, 0.5, 0.25, [](const PtuJointReading& x) { return x.pan_rad > 0.3; }, 3.0, &r));
  EXPECT_GT(r.tilt_rad, 0.1);  // positive joint tilt: the unit's tilt went negative (down)
  double pan_unit, tilt_unit;
  server_->unitPositions(&pan_unit, &tilt_unit);
  EXPECT_LT(tilt_unit, 0.0);
  // The reading's stamp lies within the exchange, not after it.
  EXPECT_GT(r.stamp, t0);
  EXPECT_LT(r.stamp, steadySeconds());
  EXPECT_EQ(d.errorReplies(), 0u);
}

TEST_F(PtuSerial, FallsBackToSeparateQueriesWithoutTheCombinedOne) {
  config_.unit.has_combined_query = false;
  startServer();
  PtuDriver d(driverConfig(), steadySeconds);
  ASSERT_TRUE(d.connect()) << d.error();
  EXPECT_FALSE(d.hasCombinedQuery());
  ASSERT_TRUE(cycleUntil(&d, -0.5, 0.0, [](const PtuJointReading& x) { return x.pan_rad < -0.2; }, 3.0));
}

TEST_F(PtuSerial, NothingOutOfRangeIsEverSent) {
  startServer();
  PtuDriver d(driverConfig(), steadySeconds);
  ASSERT_TRUE(d.connect()) << d.error();
  const JointRange pan = d.panRange();
  // A velocity far above the limit, held until the axis sits at its end of travel.
  PtuJointReading r;
  cycleUntil(&d, 100.0, -100.0, [](const PtuJointReading&) { return false; }, 3.5, &r);
  EXPECT_NEAR(r.pan_rad, pan.max_rad, 2.0 * d.unitLimits().pan.radPerPosition());
  EXPECT_NEAR(r.tilt_rad, d.tiltRange().min_rad, 2.0 * d.unitLimits().tilt.radPerPosition());
  // Position commands beyond the range land at its edge.
  ASSERT_TRUE(d.moveTo(-10.0, 10.0, 2.0));
  EXPECT_EQ(d.errorReplies(), 0u) << d.error();  // the unit never had to refuse a command
}

TEST_F(PtuSerial, SpeedsBelowTheUnitsLowerLimitAreNeverSentYetTheirMeanIsKept) {
  // The unit refuses 0 < |speed| < PL (it keeps its previous speed): a slow compensation command, a third
  // of PL, must come out as 0 or PL with the right mean, and no command refused.
  config_.unit.limits.pan.min_speed = config_.unit.limits.tilt.min_speed = 31;
  startServer();
  PtuDriver d(driverConfig(), steadySeconds);
  ASSERT_TRUE(d.connect()) << d.error();
  EXPECT_EQ(d.unitLimits().pan.min_speed, 31);  // read with PL at connect
  EXPECT_EQ(d.unitLimits().tilt.min_speed, 31);
  const double slow = 10.0 * d.unitLimits().pan.radPerPosition();  // 10 positions/s
  PtuJointReading first, last;
  ASSERT_TRUE(cycleUntil(&d, 0.0, 0.0, [](const PtuJointReading&) { return true; }, 1.0, &first));
  const double t0 = steadySeconds();
  cycleUntil(&d, slow, -slow, [](const PtuJointReading&) { return false; }, 2.0, &last);
  const double moved = (last.pan_rad - first.pan_rad) / d.unitLimits().pan.radPerPosition();
  const double expected = 10.0 * (steadySeconds() - t0);
  std::printf("pan moved %.1f positions at a wanted 10 positions/s (%.1f expected)\n", moved, expected);
  EXPECT_EQ(d.errorReplies(), 0u) << d.error();
  EXPECT_NEAR(moved, expected, 0.3 * expected + 5.0);
  EXPECT_NEAR((first.tilt_rad - last.tilt_rad) / d.unitLimits().tilt.radPerPosition(), moved, 0.3 * expected + 5.0);
}

TEST_F(PtuSerial, SilentUnitTimesOutAndTheLinkRecovers) {
  startServer();
  PtuDriver d(driverConfig(), steadySeconds);
  ASSERT_TRUE(d.connect()) << d.error();
  server_->setSilent(true);
  PtuJointReading r;
  const double t0 = steadySeconds();
  EXPECT_FALSE(d.exchange(0.0, 0.0, &r));
  EXPECT_LT(steadySeconds() - t0, 0.3);
  EXPECT_NE(d.error().find("no reply"), std::string::npos) << d.error();
  EXPECT_EQ(d.timeouts(), 1u);
  server_->setSilent(false);
  EXPECT_TRUE(cycleUntil(&d, 0.0, 0.0, [](const PtuJointReading&) { return true; }, 1.0));
}

TEST_F(PtuSerial, LineNoiseIsDroppedNotMisread) {
  startServer();
  server_->setNoiseBytes(25);
  PtuDriver d(driverConfig(), steadySeconds);
  ASSERT_TRUE(d.connect()) << d.error();
  int good = 0;
  cycleUntil(&d, 0.3, 0.0, [&](const PtuJointReading& x) {
    EXPECT_LT(std::abs(x.tilt_rad), 0.01);  // only pan moves: a misread reply would show up here
    return ++good >= 30;
  }, 3.0);
  EXPECT_EQ(good, 30);
  EXPECT_GT(d.droppedBytes(), 25u * 30u);
}

TEST_F(PtuSerial, UnitPowerCycledUnderARunningDriver) {
  startServer();
  PtuDriver d(driverConfig(), steadySeconds);
  ASSERT_TRUE(d.connect()) << d.error();
  ASSERT_TRUE(cycleUntil(&d, 0.3, 0.0, [](const PtuJointReading& x) { return x.pan_rad > 0.1; }, 2.0));
  server_->stop();
  PtuJointReading r;
  EXPECT_FALSE(d.exchange(0.0, 0.0, &r));
  EXPECT_FALSE(d.connected());
  EXPECT_FALSE(d.connect());  // the device is gone
  EXPECT_NE(d.error().find(config_.link_path), std::string::npos) << d.error();
  startServer();  // back under the same name, at home, verbose with echo
  ASSERT_TRUE(d.connect()) << d.error();
  ASSERT_TRUE(d.exchange(0.0, 0.0, &r));
  EXPECT_NEAR(r.pan_rad, 0.0, 0.01);
}

TEST_F(PtuSerial, WrongBaudAndMissingDeviceSayWhy) {
  PtuDriverConfig c = driverConfig();
  c.baud = 12345;
  PtuDriver d(c, steadySeconds);
  EXPECT_FALSE(d.connect());
  EXPECT_NE(d.error().find("baud"), std::string::npos) << d.error();
  PtuDriver missing(driverConfig(), steadySeconds);
  EXPECT_FALSE(missing.connect());
  EXPECT_NE(missing.error().find("cannot open"), std::string::npos) << missing.error();
}

}  // namespace
}  // namespace stm
