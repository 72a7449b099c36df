// The simulated PTU behind a pseudo-terminal, in real time: a driver opens the slave side (or a stable
// symlink to it) exactly as it would open /dev/ttyUSB0. Replies leave after a latency plus the time their
// bytes take at the configured baud rate, so the driver sees the round trips a real unit gives.
//
// Faults for tests: silence (commands read, nothing answered), line noise injected between replies, and
// a power cycle of the unit (powerCycle).
// stop() closes the terminal, which a connected driver sees as a hang-up; start() again gives a new one
// and moves the symlink to it, as a unit that was power-cycled comes back under the same udev name.
#pragma once

#include <atomic>
#include <mutex>
#include <string>
#include <thread>

#include "stereo_terrain_mapping/core/ptu/ptu_simulator.h"

namespace stm {

struct PtySimulatorConfig {
  PtuSimulatorConfig unit;
  std::string link_path;        // symlink to the slave device; empty: none
  double reply_latency_s = 0.002;
  int baud = 38400;             // reply bytes take 10 bit times each
  unsigned noise_seed = 1;
};

class PtySimulatorServer {
 public:
  explicit PtySimulatorServer(const PtySimulatorConfig& config);
  ~PtySimulatorServer() { stop(); }

  // False with error() when no pseudo-terminal could be made.
  bool start();
  void stop();
  bool running() const { return running_; }
  // The slave device (/dev/pts/N), or the symlink when one was asked for.
  std::string devicePath() const;
  const std::string& error() const { return error_; }

  void setSilent(bool silent) { silent_ = silent; }
  // A power cycle of the unit itself, its serial line staying up: off_s without power (nothing answered),
  // then the power-up reset of reset_s (the D46 homes both axes; nothing answered), after which the unit
  // starts afresh as at power-up (echo on, verbose, at home) and announces itself with "!T!T!P!P".
  // Returns the steady time the reset ends.
  double powerCycle(double off_s, double reset_s);
  // Bytes of printable line noise written before each reply, 0 for none.
  void setNoiseBytes(int bytes) { noise_bytes_ = bytes; }
  // The unit's joint state now, unit positions (for tests that compare the driver's reading).
  void unitPositions(double* pan, double* tilt);
  std::size_t commandsSeen() const { return commands_seen_; }

 private:
  void serve();

  PtySimulatorConfig config_;
  std::mutex mutex_;  // guards sim_
  PtuSimulator sim_;
  int master_ = -1, slave_ = -1;
  std::string slave_path_;
  std::thread thread_;
  std::atomic<bool> running_{false}, silent_{false};
  std::atomic<int> noise_bytes_{0};
  std::atomic<std::size_t> commands_seen_{0};
  std::atomic<double> powered_at_{0.0};   // steady time the unit answers again after a power cycle
  std::atomic<bool> reset_pending_{false};
  std::string error_;
};

}  // namespace stm
