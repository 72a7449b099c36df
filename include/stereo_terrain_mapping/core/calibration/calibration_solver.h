// Camera calibration from a tracked marker (paper section V-A): the marker's pixel in each image paired with
// its 3-D position in the reference frame (from the leg's kinematics). Levenberg-Marquardt (a damped
// Gauss-Newton, the "Newton-style" least squares of the paper) over the reprojection error, optionally with
// a Huber loss; started from a direct linear transform when no guess is given.
//
// Eigen rather than Ceres: the problem has at most 23 parameters per camera and a few thousand residuals,
// its Jacobian by central differences costs less than a millisecond, and the degeneracy analysis below
// needs the Jacobian's singular vectors, which we would compute ourselves either way.
//
// A sample set that leaves parameters unobservable gets an error naming them, never a confident wrong answer:
// too few samples, samples on a line, on a plane (when intrinsics are free), and, after the solve, a
// Jacobian whose scaled singular values say that some combination of parameters is not constrained.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "stereo_terrain_mapping/core/calibration/camera_model.h"

namespace stm {

struct CalibrationSample {
  Eigen::Vector2d uv_right = Eigen::Vector2d::Zero();
  Eigen::Vector2d uv_left = Eigen::Vector2d::Zero();
  Eigen::Vector3d p_ref = Eigen::Vector3d::Zero();  // the marker in the reference frame, metres
};

struct SolverOptions {
  // Which of CameraModel's 23 parameters are estimated; the others keep the initial values. By default the
  // pose, fx, fy, the principal point and k1 k2 p1 p2: what a foot trajectory in front of the camera
  // constrains. Free more only with samples that cover the image.
  std::array<bool, CameraModel::kNumParams> free = defaultFree();
  int max_iterations = 200;
  double huber_px = 0.0;       // > 0: Huber loss with this threshold, px
  int min_samples = 20;        // and at least 3 per free parameter pair
  double min_spread_ratio = 0.02;  // a point cloud thinner than this (2nd or 3rd principal axis over the 1st) is degenerate
  double min_singular_ratio = 1e-7;  // of the column-scaled Jacobian: below it, parameters are unobservable

  static std::array<bool, CameraModel::kNumParams> defaultFree();
  static std::array<bool, CameraModel::kNumParams> poseOnly();
};

struct CameraSolution {
  bool ok = false;
  std::string error;  // why not, naming the parameters or the sample geometry
  CameraModel model;
  double rms_px = 0.0, max_px = 0.0;
  int iterations = 0;
  int samples = 0;
  std::array<double, CameraModel::kNumParams> stddev{};  // 1-sigma from the residuals; 0 for fixed ones
  double seconds = 0.0;
};

struct StereoSolution {
  CameraSolution left, right;
  bool ok() const { return left.ok && right.ok; }
};

// One camera. initial: the guess (and the values of the fixed parameters); use_initial = false starts the
// free ones from a direct linear transform (the points must not be coplanar).
CameraSolution solveCamera(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector2d>& pixels,
                           const CameraModel& initial, bool use_initial, const SolverOptions& options);

StereoSolution solveStereo(const std::vector<CalibrationSample>& samples, const CameraModel& initial_left,
                           const CameraModel& initial_right, bool use_initial, const SolverOptions& options);

// The direct linear transform: pinhole (no distortion) and pose from >= 6 non-coplanar correspondences.
bool directLinearTransform(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector2d>& pixels,
                           CameraModel* model, std::string* why);

// The samples file of the command-line tool: one sample a line, "u_r v_r u_l v_l x y z"; '#' comments.
// Throws std::runtime_error naming the line.
std::vector<CalibrationSample> readSamplesFile(const std::string& path);
void writeSamplesFile(const std::string& path, const std::vector<CalibrationSample>& samples);

}  // namespace stm
