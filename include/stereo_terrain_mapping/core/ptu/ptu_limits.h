// What the driver learns from the unit at connect time, and the paper's unit as a default.
#pragma once

#include <cmath>

namespace stm {

struct PtuAxisLimits {
  double resolution_arcsec = 185.1428;  // per position (PTU-D46-17)
  long min_position = 0;
  long max_position = 0;
  long max_speed = 0;  // positions/s
  long min_speed = 0;  // positions/s: the lower speed limit (PL/TL); the unit refuses 0 < |speed| < min_speed
  long acceleration = 0;  // positions/s^2, the unit's ramp (0: not known)

  double radPerPosition() const { return resolution_arcsec * M_PI / (180.0 * 3600.0); }
  double minRad() const { return min_position * radPerPosition(); }
  double maxRad() const { return max_position * radPerPosition(); }
  double maxSpeedRad() const { return max_speed * radPerPosition(); }
  double accelerationRad() const { return acceleration * radPerPosition(); }
  // The nearest position to an angle, clamped into [min_position, max_position].
  long clampedPosition(double rad) const;
  long clampedSpeed(double rad_per_s) const;
  // A speed the unit accepts (positions/s): v itself unless 0 < |v| < min_speed, which it refuses (keeping its
  // previous speed); there 0 or +-min_speed, whichever is nearer v plus what earlier cycles still owe, with
  // the difference carried in *carry to the next cycle, so that over a few cycles the mean is v (error
  // diffusion). max_up, max_down: the speeds the caller allows (a range limit ahead), 0 included.
  long acceptedSpeed(long v, double* carry, long max_up, long max_down) const;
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
