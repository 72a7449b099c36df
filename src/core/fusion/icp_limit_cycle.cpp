#include "stereo_terrain_mapping/core/fusion/icp_limit_cycle.h"

#include <algorithm>

namespace stm {

bool LimitCycleWatch::settle(Step* x) {
  const Step in = *x;
  const double step = in.norm();
  int cycle = 0;
  if (steps_ >= 1 && (in + last_[0]).norm() < 0.25 * step) {
    cycle = 2;
  } else if (steps_ >= 2 && (in + last_[0] + last_[1]).norm() < 0.25 * step) {
    cycle = 3;
  } else if (steps_ >= 1 && std::max(in.head<3>().norm(), in.tail<3>().norm()) < 10.0 * converged_ &&
             in.dot(last_[0]) < -0.3 * step * last_[0].norm()) {
    cycle = 2;
  }
  if (cycle == 2) *x = 0.5 * in;                    // to the midpoint of the two poses
  if (cycle == 3) *x = (in - last_[0]) / 3.0;       // to the centroid of the three
  last_[1] = last_[0];
  last_[0] = in;
  ++steps_;
  return cycle != 0;
}

}  // namespace stm
