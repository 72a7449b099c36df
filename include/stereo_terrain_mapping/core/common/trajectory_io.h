// Camera trajectories in the TUM RGB-D format: one pose a line, "t tx ty tz qx qy qz qw".
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace stm {

struct StampedPose {
  double t = 0.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
};

void writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses);

// Reads a TUM file; lines starting with '#' are comments. Throws std::runtime_error on a malformed line.
std::vector<StampedPose> readTumTrajectory(const std::string& path);

// Absolute trajectory error (RMSE of positions, metres) after aligning both trajectories at their first
// pose, matched by index. Used where the estimate's first frame is the reference frame.
double trajectoryRmseFirstAligned(const std::vector<StampedPose>& estimate,
                                  const std::vector<StampedPose>& truth);

// Pairs each estimated pose with the truth nearest in time, within tolerance_s (both sorted by time);
// poses without a partner are left out. Feed the result to trajectoryRmseFirstAligned.
void matchByStamp(const std::vector<StampedPose>& estimate, const std::vector<StampedPose>& truth, double tolerance_s,
                  std::vector<StampedPose>* matched_estimate, std::vector<StampedPose>* matched_truth);

// The pose at time t from a trajectory sorted by time: the position interpolated linearly and the rotation
// spherically between the two samples around t. False (out untouched) before the first sample, after the
// last, or where those two are more than max_gap_s apart (a dropout of the tracker that recorded it).
bool interpolatePose(const std::vector<StampedPose>& trajectory, double t, double max_gap_s, Eigen::Isometry3d* out);

}  // namespace stm
