#include "stereo_terrain_mapping/core/ptu/ptu_simulator.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <optional>

#include "stereo_terrain_mapping/core/ptu/ptu_protocol.h"

namespace stm {

PtuSimulator::PtuSimulator(const PtuSimulatorConfig& config)
    : config_(config), terse_(config.terse), echo_(config.echo) {
  pan_.limits = config.limits.pan;
  tilt_.limits = config.limits.tilt;
  pan_.acceleration = tilt_.acceleration = config.acceleration;
}

void PtuSimulator::advanceTo(double t) {
  if (!time_set_) {
    time_ = t;
    time_set_ = true;
    return;
  }
  // Integrate in steps of at most 1 ms so that acceleration ramps and stops at targets stay exact enough.
  while (time_ < t) {
    const double dt = std::min(1e-3, t - time_);
    stepAxis(pan_, dt);
    stepAxis(tilt_, dt);
    time_ += dt;
  }
}

void PtuSimulator::stepAxis(Axis& a, double dt) const {
  const double max_speed = static_cast<double>(a.limits.max_speed);
  const double accel = std::max(1.0, static_cast<double>(a.acceleration));
  double wanted;
  if (velocity_mode_) {
    wanted = std::clamp(static_cast<double>(a.speed), -max_speed, max_speed);
  } else {
    // Position mode: the fastest approach that can still stop at the target (v^2 = 2 a d), at most the slew.
    const double d = static_cast<double>(a.target) - a.position;
    const double slew = std::min(max_speed, static_cast<double>(std::abs(a.speed)));
    wanted = std::copysign(std::min(slew, std::sqrt(2.0 * accel * std::abs(d))), d);
    if (std::abs(d) < 1e-3) wanted = 0.0;
  }
  const double dv = std::clamp(wanted - a.velocity, -accel * dt, accel * dt);
  a.velocity += dv;
  double next = a.position + a.velocity * dt;
  if (!velocity_mode_) {
    const double d = static_cast<double>(a.target) - a.position;
    if ((d > 0 && next > a.target) || (d < 0 && next < a.target)) {
      next = static_cast<double>(a.target);
      a.velocity = 0.0;
    }
  }
  // The unit stops at its limits, in either mode.
  if (next <= a.limits.min_position || next >= a.limits.max_position) a.velocity = 0.0;
  a.position = std::clamp(next, static_cast<double>(a.limits.min_position), static_cast<double>(a.limits.max_position));
}

void PtuSimulator::setPositions(double pan, double tilt) {
  pan_.position = pan;
  tilt_.position = tilt;
  pan_.velocity = tilt_.velocity = 0.0;
  pan_.target = std::lround(pan);
  tilt_.target = std::lround(tilt);
}

std::string PtuSimulator::ok(const std::string& text) const {
  if (text.empty()) return "*\r\n";
  return "* " + text + "\r\n";
}

std::string PtuSimulator::error(const std::string& text) const { return "! " + text + "\r\n"; }

std::string PtuSimulator::receive(const std::string& bytes, double t) {
  std::string out;
  for (char c : bytes) {
    if (echo_) out.push_back(c);
    if (c == ' ' || c == '\r' || c == '\n') {
      if (!pending_.empty()) out += execute(pending_, t);
      pending_.clear();
    } else if (pending_.size() < 64) {
      pending_.push_back(c);
    }
  }
  return out;
}

std::string PtuSimulator::execute(const std::string& raw, double t) {
  advanceTo(t);
  std::string cmd;
  for (char c : raw) cmd.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
  if (cmd == "ED") { echo_ = false; return ok(); }
  if (cmd == "EE") { echo_ = true; return ok(); }
  if (cmd == "FT") { terse_ = true; return ok(); }
  if (cmd == "FV") { terse_ = false; return ok(); }
  if (cmd == "I" || cmd == "S" || cmd == "A") return ok();
  if (cmd == "CV") { velocity_mode_ = true; pan_.speed = tilt_.speed = 0; return ok(); }
  if (cmd == "CI") { velocity_mode_ = false; pan_.target = std::lround(pan_.position);
    tilt_.target = std::lround(tilt_.position); pan_.speed = tilt_.speed = 1000; return ok(); }
  if (cmd == "H") {
    for (Axis* a : {&pan_, &tilt_}) { a->target = std::lround(a->position); a->speed = velocity_mode_ ? 0 : a->speed; }
    return ok();
  }
  if (cmd == "B") {
    if (!config_.has_combined_query) return error("Illegal command");
    return ok(std::to_string(std::lround(pan_.position)) + "," + std::to_string(std::lround(tilt_.position)));
  }
  if (cmd.size() < 2 || (cmd[0] != 'P' && cmd[0] != 'T')) return error("Illegal command");
  Axis& a = axis(cmd[0] == 'P');
  const char op = cmd[1];
  const std::string arg = cmd.substr(2);
  const bool query = arg.empty();
  const char* name = cmd[0] == 'P' ? "Pan" : "Tilt";
  auto value = [&](const std::string& terse_text, const std::string& verbose) {
    return ok(terse_ ? terse_text : verbose);
  };
  std::optional<long> v;
  if (!query) {
    v = parsePtuInteger(arg);
    if (!v) return error("Illegal argument");
  }
  switch (op) {
    case 'P':
      if (query) return value(std::to_string(std::lround(a.position)),
                              "Current " + std::string(name) + " position is " + std::to_string(std::lround(a.position)));
      if (*v < a.limits.min_position) return error(std::string("Minimum allowable ") + name + " position exceeded");
      if (*v > a.limits.max_position) return error(std::string("Maximum allowable ") + name + " position exceeded");
      a.target = *v;
      return ok();
    case 'S':
      if (query) return value(std::to_string(a.speed), "Target speed is " + std::to_string(a.speed));
      if (std::abs(*v) > a.limits.max_speed) return error(std::string("Maximum allowable ") + name + " speed exceeded");
      if (*v != 0 && std::abs(*v) < a.limits.min_speed)
        return error(std::string("Minimum allowable ") + name + " speed exceeded");  // the speed stays as it was
      if (!velocity_mode_ && *v < 0) return error("Illegal argument");
      a.speed = *v;
      return ok();
    case 'A':
      if (query) return value(std::to_string(a.acceleration), "Acceleration is " + std::to_string(a.acceleration));
      if (*v <= 0) return error("Illegal argument");
      a.acceleration = *v;
      return ok();
    case 'R': {
      if (!query) return error("Illegal argument");
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.4f", a.limits.resolution_arcsec);
      return value(buf, std::string(buf) + " seconds arc per position");
    }
    case 'N':
      if (!query) return error("Illegal argument");
      return value(std::to_string(a.limits.min_position), "Minimum position is " + std::to_string(a.limits.min_position));
    case 'X':
      if (!query) return error("Illegal argument");
      return value(std::to_string(a.limits.max_position), "Maximum position is " + std::to_string(a.limits.max_position));
    case 'U':
      if (!query) return error("Illegal argument");
      return value(std::to_string(a.limits.max_speed), "Upper speed limit is " + std::to_string(a.limits.max_speed));
    case 'L':
      if (!query) return error("Illegal argument");
      return value(std::to_string(a.limits.min_speed), "Lower speed limit is " + std::to_string(a.limits.min_speed));
    default:
      return error("Illegal command");
  }
}

}  // namespace stm
