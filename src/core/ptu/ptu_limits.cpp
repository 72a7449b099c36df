#include "stereo_terrain_mapping/core/ptu/ptu_limits.h"

#include <algorithm>

namespace stm {

long PtuAxisLimits::clampedPosition(double rad) const {
  if (!std::isfinite(rad)) rad = 0.0;
  const double p = std::round(rad / radPerPosition());
  return static_cast<long>(std::clamp(p, static_cast<double>(min_position), static_cast<double>(max_position)));
}

long PtuAxisLimits::clampedSpeed(double rad_per_s) const {
  if (!std::isfinite(rad_per_s)) return 0;
  const double s = std::round(rad_per_s / radPerPosition());
  const double m = static_cast<double>(max_speed);
  return static_cast<long>(std::clamp(s, -m, m));
}

long PtuAxisLimits::acceptedSpeed(long v, double* carry, long max_up, long max_down) const {
  if (min_speed <= 0 || std::abs(v) >= min_speed || v == 0) {
    *carry = 0.0;
    return v;
  }
  const double want = v + *carry;
  long out = std::fabs(want) >= 0.5 * min_speed ? (want > 0 ? min_speed : -min_speed) : 0;
  if (out > max_up || out < max_down) out = 0;  // the limit itself would overrun the range
  *carry = std::clamp(want - out, -static_cast<double>(min_speed), static_cast<double>(min_speed));
  return out;
}

PtuLimits paperPtuLimits() {
  PtuLimits l;
  const double per_deg = 3600.0 / l.pan.resolution_arcsec;
  l.pan.min_position = -static_cast<long>(std::floor(159.0 * per_deg));
  l.pan.max_position = static_cast<long>(std::floor(159.0 * per_deg));
  l.tilt.min_position = -static_cast<long>(std::floor(47.0 * per_deg));
  l.tilt.max_position = static_cast<long>(std::floor(31.0 * per_deg));
  l.pan.max_speed = l.tilt.max_speed = static_cast<long>(std::floor(145.0 * per_deg));
  l.pan.acceleration = l.tilt.acceleration = 8000;
  l.pan.min_speed = l.tilt.min_speed = 31;  // positions/s (about 1.6 deg/s): the D46's lower speed limit
  return l;
}

}  // namespace stm
