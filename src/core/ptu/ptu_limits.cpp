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

PtuLimits paperPtuLimits() {
  PtuLimits l;
  const double per_deg = 3600.0 / l.pan.resolution_arcsec;
  l.pan.min_position = -static_cast<long>(std::floor(159.0 * per_deg));
  l.pan.max_position = static_cast<long>(std::floor(159.0 * per_deg));
  l.tilt.min_position = -static_cast<long>(std::floor(47.0 * per_deg));
  l.tilt.max_position = static_cast<long>(std::floor(31.0 * per_deg));
  l.pan.max_speed = l.tilt.max_speed = static_cast<long>(std::floor(145.0 * per_deg));
  l.pan.acceleration = l.tilt.acceleration = 8000;
  return l;
}

}  // namespace stm
