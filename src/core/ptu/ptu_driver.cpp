#include "stereo_terrain_mapping/core/ptu/ptu_driver.h"

#include <algorithm>
#include <cmath>

namespace stm {

PtuDriver::PtuDriver(const PtuDriverConfig& config, std::function<double()> clock)
    : config_(config), clock_(std::move(clock)) {}

void PtuDriver::disconnect() {
  port_.close();
  initialised_ = false;
  velocity_mode_ = false;
}

bool PtuDriver::transact(const std::vector<std::string>& commands, std::vector<PtuReply>* replies,
                         std::vector<double>* arrival) {
  replies->clear();
  if (arrival) arrival->clear();
  if (!port_.isOpen()) {
    error_ = "serial port not open";
    return false;
  }
  std::string out;
  for (const std::string& c : commands) out += c;
  if (!port_.write(out)) {
    error_ = port_.error();
    disconnect();
    return false;
  }
  const double deadline = clock_() + config_.reply_timeout_s;
  while (replies->size() < commands.size()) {
    while (auto r = parser_.next()) {
      replies->push_back(std::move(*r));
      if (arrival) arrival->push_back(clock_());
      if (replies->size() == commands.size()) break;
    }
    if (replies->size() == commands.size()) break;
    const double left = deadline - clock_();
    if (left <= 0.0) {
      ++timeouts_;
      error_ = "no reply within " + std::to_string(config_.reply_timeout_s) + " s to '" + commands[replies->size()] +
               "' (" + std::to_string(replies->size()) + " of " + std::to_string(commands.size()) + " replies)";
      // Late replies to this exchange must not be taken for the next one's.
      parser_.clear();
      port_.flushInput();
      return false;
    }
    const std::string bytes = port_.read(left);
    if (!port_.isOpen()) {
      error_ = port_.error();
      disconnect();
      return false;
    }
    parser_.feed(bytes.data(), bytes.size());
  }
  for (std::size_t i = 0; i < replies->size(); ++i) {
    if (!(*replies)[i].ok) {
      ++error_replies_;
      error_ = "the unit refused '" + commands[i] + "': " + (*replies)[i].text;
    }
  }
  return true;
}

bool PtuDriver::queryNumber(const std::vector<PtuReply>& replies, std::size_t i, double* value) {
  if (i >= replies.size() || !replies[i].ok) return false;
  const auto v = parsePtuNumber(replies[i].text);
  if (!v) return false;
  *value = *v;
  return true;
}

bool PtuDriver::connect() {
  disconnect();
  parser_.clear();
  last_connect_reached_port_ = false;
  if (!port_.open(config_.device, config_.baud)) {
    error_ = port_.error();
    return false;
  }
  last_connect_reached_port_ = true;
  std::vector<PtuReply> r;
  // Echo off and terse replies first: until they take effect, echoed text precedes each marker and the
  // parser drops it.
  if (!transact({ptu_cmd::disableEcho(), ptu_cmd::terseFeedback(), ptu_cmd::immediateMode()}, &r)) {
    disconnect();
    return false;
  }
  using namespace ptu_cmd;
  const std::vector<std::string> queries = {
      queryResolution(PtuAxis::kPan), queryResolution(PtuAxis::kTilt), queryMinPosition(PtuAxis::kPan),
      queryMaxPosition(PtuAxis::kPan), queryMinPosition(PtuAxis::kTilt), queryMaxPosition(PtuAxis::kTilt),
      queryUpperSpeed(PtuAxis::kPan), queryUpperSpeed(PtuAxis::kTilt)};
  if (!transact(queries, &r)) {
    disconnect();
    return false;
  }
  double v[8];
  for (std::size_t i = 0; i < queries.size(); ++i) {
    if (!queryNumber(r, i, &v[i])) {
      error_ = "unexpected reply to '" + queries[i] + "': '" + (i < r.size() ? r[i].text : std::string()) + "'";
      disconnect();
      return false;
    }
  }
  PtuLimits l;
  l.pan.resolution_arcsec = v[0];
  l.tilt.resolution_arcsec = v[1];
  l.pan.min_position = std::lround(v[2]);
  l.pan.max_position = std::lround(v[3]);
  l.tilt.min_position = std::lround(v[4]);
  l.tilt.max_position = std::lround(v[5]);
  l.pan.max_speed = std::lround(v[6]);
  l.tilt.max_speed = std::lround(v[7]);
  if (l.pan.resolution_arcsec <= 0 || l.tilt.resolution_arcsec <= 0 || l.pan.min_position >= l.pan.max_position ||
      l.tilt.min_position >= l.tilt.max_position || l.pan.max_speed <= 0 || l.tilt.max_speed <= 0) {
    error_ = "the unit reported an unusable resolution, range or speed limit";
    disconnect();
    return false;
  }
  // The lower speed limit: a speed below it is refused and the unit keeps its previous one. Units that do
  // not answer PL/TL take any speed.
  const std::vector<std::string> lower_queries = {queryLowerSpeed(PtuAxis::kPan), queryLowerSpeed(PtuAxis::kTilt)};
  double lower[2] = {0.0, 0.0};
  if (transact(lower_queries, &r))
    for (int i = 0; i < 2; ++i)
      if (!queryNumber(r, i, &lower[i]) || !(lower[i] >= 0.0)) lower[i] = 0.0;
  l.pan.min_speed = std::min(l.pan.max_speed, std::lround(lower[0]));
  l.tilt.min_speed = std::min(l.tilt.max_speed, std::lround(lower[1]));
  limits_ = l;
  carry_pan_ = carry_tilt_ = 0.0;
  if (config_.acceleration > 0) {
    transact({acceleration(PtuAxis::kPan, config_.acceleration), acceleration(PtuAxis::kTilt, config_.acceleration)}, &r);
  }
  // The ramp the unit will use, so that the controller brakes in time for it.
  const std::vector<std::string> accel_queries = {"PA ", "TA "};
  double a[2] = {0.0, 0.0};
  if (transact(accel_queries, &r)) {
    for (int i = 0; i < 2; ++i) queryNumber(r, i, &a[i]);
  }
  limits_.pan.acceleration = std::lround(a[0]);
  limits_.tilt.acceleration = std::lround(a[1]);
  // The combined position query saves a round trip per cycle where the unit has it.
  if (!transact({queryBothPositions()}, &r)) {
    disconnect();
    return false;
  }
  combined_query_ = r[0].ok && parsePtuPair(r[0].text, &last_pan_, &last_tilt_);
  if (!combined_query_) {
    if (!transact({queryPosition(PtuAxis::kPan), queryPosition(PtuAxis::kTilt)}, &r)) {
      disconnect();
      return false;
    }
    double p, t;
    if (!queryNumber(r, 0, &p) || !queryNumber(r, 1, &t)) {
      error_ = "unexpected reply to the position queries";
      disconnect();
      return false;
    }
    last_pan_ = std::lround(p);
    last_tilt_ = std::lround(t);
  }
  initialised_ = true;
  error_.clear();
  return true;
}

long PtuDriver::velocityCommand(const PtuAxisLimits& axis, double unit_rad_s, long unit_position, double* carry) const {
  long v = axis.clampedSpeed(unit_rad_s);
  // Never drive into a limit: allow only what reaches it within the stop horizon.
  const double h = std::max(1e-3, config_.stop_horizon_s);
  const long up = static_cast<long>(std::floor((axis.max_position - unit_position) / h));
  const long down = static_cast<long>(std::ceil((axis.min_position - unit_position) / h));
  v = std::clamp(v, std::min(0L, down), std::max(0L, up));
  return axis.acceptedSpeed(v, carry, std::max(0L, up), std::min(0L, down));
}

bool PtuDriver::exchange(double pan_rad_s, double tilt_rad_s, PtuJointReading* reading) {
  if (!connected()) {
    error_ = "not connected";
    return false;
  }
  using namespace ptu_cmd;
  std::vector<std::string> cmds;
  if (!velocity_mode_) cmds.push_back(velocityControl());
  cmds.push_back(speed(PtuAxis::kPan, velocityCommand(limits_.pan, pan_rad_s, last_pan_, &carry_pan_)));
  cmds.push_back(speed(PtuAxis::kTilt, velocityCommand(limits_.tilt, -tilt_rad_s, last_tilt_, &carry_tilt_)));
  const std::size_t first_query = cmds.size();
  if (combined_query_) {
    cmds.push_back(queryBothPositions());
  } else {
    cmds.push_back(queryPosition(PtuAxis::kPan));
    cmds.push_back(queryPosition(PtuAxis::kTilt));
  }
  const double sent = clock_();
  std::vector<PtuReply> r;
  std::vector<double> arrival;
  if (!transact(cmds, &r, &arrival)) return false;
  for (std::size_t i = 0; i < first_query; ++i) {
    if (!r[i].ok) return false;  // error_ says which command and why
    if (!r[i].text.empty()) {
      error_ = "unexpected reply '" + r[i].text + "' to '" + cmds[i] + "' (out of step: resynchronising)";
      parser_.clear();
      port_.flushInput();
      return false;
    }
  }
  velocity_mode_ = true;
  long pan = 0, tilt = 0;
  bool parsed;
  if (combined_query_) {
    parsed = r[first_query].ok && parsePtuPair(r[first_query].text, &pan, &tilt);
  } else {
    const auto p = r[first_query].ok ? parsePtuInteger(r[first_query].text) : std::nullopt;
    const auto t = r[first_query + 1].ok ? parsePtuInteger(r[first_query + 1].text) : std::nullopt;
    parsed = p && t;
    if (parsed) {
      pan = *p;
      tilt = *t;
    }
  }
  if (!parsed) {
    error_ = "unexpected position reply '" + r[first_query].text + "' (out of step: resynchronising)";
    parser_.clear();
    port_.flushInput();
    return false;
  }
  last_pan_ = pan;
  last_tilt_ = tilt;
  reading->pan_rad = pan * limits_.pan.radPerPosition();
  reading->tilt_rad = -tilt * limits_.tilt.radPerPosition();
  // The unit reads its encoders when it parses the query, about halfway through the round trip: earlier
  // replies in the batch are short, so the query's own send-to-reply interval is what matters.
  reading->stamp = 0.5 * (sent + arrival[first_query]);
  return true;
}

bool PtuDriver::moveTo(double pan_rad, double tilt_rad, double speed_rad_s) {
  if (!connected()) return false;
  using namespace ptu_cmd;
  // Slew speeds within [lower limit, upper limit]: the unit refuses a slower one.
  const long sp = std::max(std::max(1L, limits_.pan.min_speed),
                           std::min(limits_.pan.max_speed, limits_.pan.clampedSpeed(std::abs(speed_rad_s))));
  const long st = std::max(std::max(1L, limits_.tilt.min_speed),
                           std::min(limits_.tilt.max_speed, limits_.tilt.clampedSpeed(std::abs(speed_rad_s))));
  std::vector<PtuReply> r;
  const bool ok = transact({independentControl(), speed(PtuAxis::kPan, sp), speed(PtuAxis::kTilt, st),
                            position(PtuAxis::kPan, limits_.pan.clampedPosition(pan_rad)),
                            position(PtuAxis::kTilt, limits_.tilt.clampedPosition(-tilt_rad))},
                           &r);
  velocity_mode_ = false;
  return ok && std::all_of(r.begin(), r.end(), [](const PtuReply& x) { return x.ok; });
}

bool PtuDriver::halt() {
  if (!connected()) return false;
  std::vector<PtuReply> r;
  return transact({ptu_cmd::halt()}, &r) && r[0].ok;
}

JointRange PtuDriver::panRange() const {
  return {limits_.pan.minRad(), limits_.pan.maxRad(), limits_.pan.maxSpeedRad(), limits_.pan.accelerationRad()};
}

JointRange PtuDriver::tiltRange() const {
  return {-limits_.tilt.maxRad(), -limits_.tilt.minRad(), limits_.tilt.maxSpeedRad(), limits_.tilt.accelerationRad()};
}

}  // namespace stm
