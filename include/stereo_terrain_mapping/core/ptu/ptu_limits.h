// What the driver learns from the unit at connect time, and the paper's unit as a default.
#pragma once

#include <cmath>

namespace stm {

struct PtuAxisLimits {
  double resolution_arcsec = 185.1428;  // per position (PTU-D46-17)
  long min_position = 0;
  long max_position = 0;
  long max_speed = 0;  // positions/s
  long acceleration = 0;  // positions/s^2, the unit's ramp (0: not known)

  double radPerPosition() const { return resolution_arcsec * M_PI / (180.0 * 3600.0); }
  double minRad() const { return min_position * radPerPosition(); }
  double maxRad() const { return max_position * radPerPosition(); }
  double maxSpeedRad() const { return max_speed * radPerPosition(); }
  double accelerationRad() const { return acceleration * radPerPosition(); }
  // The nearest position to an angle, clamped into [min_position, max_position].
  long clampedPosition(double rad) const;
  long clampedSpeed(double rad_per_s) const;
};

struct PtuLimits {
  PtuAxisLimits pan, tilt;
  const PtuAxisLimits& axis(bool is_pan) const { return is_pan ? pan : tilt; }
};

// The paper's PTU-D46-17: pan +-159 deg, tilt -47/+31 deg, 145 deg/s (its section III). The unit's tilt is
// positive upwards; our tilt joint (REP-103, about y) is positive downwards, so the driver flips its sign and
// the tilt joint spans -31..+47 deg.
PtuLimits paperPtuLimits();

}  // namespace stm

namespace stm {
// Joint angles (REP-103: tilt positive down) to and from the unit's positions (tilt positive up).
inline double jointSign(bool pan) { return pan ? 1.0 : -1.0; }
}  // namespace stm
