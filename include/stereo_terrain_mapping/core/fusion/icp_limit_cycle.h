// One ICP level's guard against a limit cycle (ProjectiveIcp::align).
#pragma once

#include <Eigen/Core>

namespace stm {

// A limit cycle of one level's iterations: projective association switches a few pairs between two (or
// three) sets, each set's solution moving the pose back to where the other's was, and the steps repeat
// without shrinking until the level's iterations run out (on 7-Scenes the coarsest level hopped 0.13 mrad
// / 0.17 mm to and fro in 4 of 99 frames with AVX-512's sums and 7 with AVX2's; on EuRoC's stereo the
// middle level 0.4 mm in 2 of 95). Its marks: a step that returns to a pose of the last two (it and the
// last cancel, a 2-cycle, or it and the last two, a 3-cycle, to within a quarter of it; an overshoot
// corrected back by half does not), or, for cycles whose pair sets differ a little each time, a small step
// (within 10 convergence thresholds) that turns back on the last (cosine below -0.3). The pose then goes
// to the cycle's middle (the midpoint, or the three poses' centroid) and the level ends there.
class LimitCycleWatch {
 public:
  using Step = Eigen::Matrix<double, 6, 1>;  // rotation vector (rad), then translation (m)
  // converged: the level's convergence threshold (rad and m).
  explicit LimitCycleWatch(double converged) : converged_(converged) {}

  // The increment *x just solved for becomes the one to take; returns whether it ends a cycle.
  bool settle(Step* x);

 private:
  double converged_;
  int steps_ = 0;
  Step last_[2] = {Step::Zero(), Step::Zero()};  // the last two increments solved for, newest first
};

}  // namespace stm
