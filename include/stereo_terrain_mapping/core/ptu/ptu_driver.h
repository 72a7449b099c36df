// The PTU-D46 over a serial line: connect (echo off, terse, read resolution and limits), then one pipelined
// exchange per control cycle that sets both axis velocities and reads both positions back.
//
// Angles are joint angles in radians: pan about z (REP-103, left positive), tilt about y with positive
// tilting the camera down. The unit's tilt is positive upwards, so the driver flips it. Every command is
// clamped to what the unit reported, so nothing out of range is ever sent.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "stereo_terrain_mapping/core/ptu/ptu_limits.h"
#include "stereo_terrain_mapping/core/ptu/ptu_protocol.h"
#include "stereo_terrain_mapping/core/ptu/serial_port.h"

namespace stm {

struct PtuDriverConfig {
  std::string device = "/dev/ttyUSB0";
  int baud = 38400;
  double reply_timeout_s = 0.1;  // for one exchange, all its replies
  long acceleration = 0;         // positions/s^2 set at connect on both axes; 0 keeps the unit's own
  double stop_horizon_s = 0.05;  // a velocity that would cross a limit within this time is reduced
};

struct PtuJointReading {
  double pan_rad = 0.0, tilt_rad = 0.0;
  double stamp = 0.0;  // on the driver's clock: midway between sending the query and its reply arriving
};

// The joint-space range of an axis, radians.
struct JointRange {
  double min_rad = 0.0, max_rad = 0.0, max_speed_rad_s = 0.0;
  double acceleration_rad_s2 = 0.0;  // the unit's ramp; 0: not known
};

class PtuDriver {
 public:
  // clock: seconds on a monotonic clock (the nodelet maps it to ROS time).
  PtuDriver(const PtuDriverConfig& config, std::function<double()> clock);

  // Opens the port and initialises the unit; false with error() saying why. Limits are re-read each time.
  bool connect();
  void disconnect();
  bool connected() const { return port_.isOpen() && initialised_; }

  // One control cycle: both velocities (rad/s, clamped to the speed limit and away from the range limits),
  // then both positions read back into *reading. False on a timeout, an error reply or a lost link.
  bool exchange(double pan_rad_s, double tilt_rad_s, PtuJointReading* reading);
  // Position mode: drive both axes to the (clamped) angles at the given slew; used on shutdown to park.
  bool moveTo(double pan_rad, double tilt_rad, double speed_rad_s);
  bool halt();

  JointRange panRange() const;
  JointRange tiltRange() const;
  const PtuLimits& unitLimits() const { return limits_; }
  bool hasCombinedQuery() const { return combined_query_; }

  const std::string& error() const { return error_; }
  // The last connect() opened the port but the unit did not answer (unpowered, resetting): it is worth
  // asking again soon, unlike a device that is not there at all.
  bool lastConnectReachedPort() const { return last_connect_reached_port_; }
  std::size_t errorReplies() const { return error_replies_; }
  std::size_t timeouts() const { return timeouts_; }
  std::size_t droppedBytes() const { return parser_.droppedBytes(); }
  const PtuDriverConfig& config() const { return config_; }

 private:
  // Writes the commands in one go and collects one reply each; replies[i] answers commands[i].
  bool transact(const std::vector<std::string>& commands, std::vector<PtuReply>* replies,
                std::vector<double>* arrival = nullptr);
  bool queryNumber(const std::vector<PtuReply>& replies, std::size_t i, double* value);
  // The speed to send, positions/s: clamped to the limits, kept off the range limits, and never in the
  // band the unit refuses (0 < |v| < min_speed): there 0 or min_speed, the difference carried in *carry.
  long velocityCommand(const PtuAxisLimits& axis, double unit_rad_s, long unit_position, double* carry) const;

  PtuDriverConfig config_;
  std::function<double()> clock_;
  SerialPort port_;
  PtuReplyParser parser_;
  PtuLimits limits_;
  bool initialised_ = false;
  bool last_connect_reached_port_ = false;
  bool combined_query_ = false;
  bool velocity_mode_ = false;
  long last_pan_ = 0, last_tilt_ = 0;  // unit positions from the last reading
  double carry_pan_ = 0.0, carry_tilt_ = 0.0;  // positions/s owed by the lower-speed-limit rounding
  std::string error_;
  std::size_t error_replies_ = 0, timeouts_ = 0;
};

}  // namespace stm
