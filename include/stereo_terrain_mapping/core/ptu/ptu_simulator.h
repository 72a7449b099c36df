// A simulated PTU-D46: the protocol's command interpreter over two axes with speed and acceleration limits.
// Time is passed in (seconds, any origin), so the same model runs in simulated time (the compensation
// benchmark and its test) and in real time behind a pseudo-terminal (PtySimulatorServer).
#pragma once

#include <string>

#include "stereo_terrain_mapping/core/ptu/ptu_limits.h"

namespace stm {

struct PtuSimulatorConfig {
  PtuLimits limits = paperPtuLimits();
  long acceleration = 8000;     // positions/s^2 on both axes (about 410 deg/s^2), until PA/TA change it
  long base_speed = 0;          // positions/s an axis starts from without ramping
  bool echo = true;             // as the unit powers up: ED turns it off
  bool terse = false;           // as the unit powers up: FT turns it on
  bool has_combined_query = true;  // answers B with "pan,tilt"; false answers it with an error, as a D46 does
};

class PtuSimulator {
 public:
  explicit PtuSimulator(const PtuSimulatorConfig& config = PtuSimulatorConfig());

  // Feeds received bytes at time t; returns the bytes to send back (echo and replies).
  std::string receive(const std::string& bytes, double t);
  // One command without its delimiter; returns its reply line ("* ...\r\n" or "! ...\r\n").
  std::string execute(const std::string& command, double t);

  // The state at time t, in the unit's positions (fractional: the encoder reading is its rounding).
  void advanceTo(double t);
  double position(bool pan) const { return axis(pan).position; }
  double velocity(bool pan) const { return axis(pan).velocity; }
  const PtuSimulatorConfig& config() const { return config_; }
  bool velocityMode() const { return velocity_mode_; }
  // Places both axes (unit positions, at rest): a test or simulation that starts at the nominal pose.
  void setPositions(double pan, double tilt);

 private:
  struct Axis {
    double position = 0.0, velocity = 0.0;
    long target = 0;          // position mode
    long speed = 1000;        // position mode: slew rate; velocity mode: signed velocity
    long acceleration = 8000;
    PtuAxisLimits limits;
  };
  Axis& axis(bool pan) { return pan ? pan_ : tilt_; }
  const Axis& axis(bool pan) const { return pan ? pan_ : tilt_; }
  void stepAxis(Axis& a, double dt) const;
  std::string ok(const std::string& text = std::string()) const;
  std::string error(const std::string& text) const;

  PtuSimulatorConfig config_;
  Axis pan_, tilt_;
  bool velocity_mode_ = false;
  bool terse_ = false, echo_ = true;
  double time_ = 0.0;
  bool time_set_ = false;
  std::string pending_;  // a command not yet delimited
};

}  // namespace stm
