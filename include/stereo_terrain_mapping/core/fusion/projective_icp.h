// Frame-to-model projective point-to-plane ICP (KinectFusion), coarse to fine over three levels.
#pragma once

#include <array>

#include <Eigen/Geometry>

#include "stereo_terrain_mapping/core/fusion/depth_pyramid.h"
#include "stereo_terrain_mapping/core/fusion/fusion_config.h"

namespace stm {

// The model's surface as ray cast from T_world_camera: world-frame vertices and normals per level.
struct ModelPyramid {
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  std::array<SurfaceLevel, kPyramidLevels> levels;
  // Per level, the normals and vertices interleaved in 16 bits (CV_16SC(6): nx ny nz x y z), as ICP reads
  // them: a normal component times kPackedNormalScale (nx kPackedNoSurface where there is none), a vertex
  // as its offset from the model camera's centre (world axes) in units of packed_unit_m. Half the bytes of
  // floats, and three 32-bit gathers a pixel instead of six: ICP's first gather into the model waited on
  // memory for 42 % of its kernel's samples with floats (1.8 MB a frame at half resolution).
  std::array<cv::Mat, kPyramidLevels> packed;
  float packed_unit_m = 0.0f;
  static constexpr float kPackedNormalScale = 32767.0f;
  static constexpr int16_t kPackedNoSurface = -32768;

  // Level first_level from the ray caster (taken over, not copied: the arguments are left with the
  // previous buffers, for the next ray cast to reuse), finer levels sharing it, coarser levels by 2x2
  // averaging (KinFu's resizeVMap and resizeNMap). max_range_m: the farthest vertex from the camera's
  // centre that ICP may pair with (packed_unit_m is max_range_m / 32767; farther ones are packed as no
  // surface).
  void build(cv::Mat* vertices_world, cv::Mat* normals_world, const PinholeCamera& camera,
             const Eigen::Isometry3d& pose, int first_level = 0, double max_range_m = 8.0);
  bool empty() const { return levels[0].vertices.empty(); }
};

struct IcpResult {
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  int valid = 0;            // finest-level pixels of the current frame with a vertex and a normal
  int inliers = 0;          // of those, with a gated correspondence in the last iteration
  int overlap = 0;          // of those, with a model surface where they project (gated or not)
  double condition = 0.0;   // smallest / largest eigenvalue of the last 6x6 normal matrix
  int degenerate_directions = 0;  // eigen-directions below icp_degenerate_ratio, left at the initial guess
  double rms_m = 0.0;       // point-to-plane residual of the inliers
  bool solved = false;      // every iteration had a usable system
  int iterations = 0;       // over all levels (each level stops early once converged)
  std::array<int, kPyramidLevels> level_iterations{};  // per level, [0] the finest
  // The pose's covariance from the finest level's point-to-plane information: rms^2 (J^T J)^-1 over the
  // inliers, order (rotation about the camera centre about the world's axes, rad; the camera centre's
  // translation in the world, m). It assumes independent pixel residuals, which neighbouring pixels are not:
  // a lower bound, which callers inflate. Directions below icp_degenerate_ratio (left at the initial guess)
  // get kUnconstrainedVariance. Zero when not solved.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
};

// Variance given to a pose direction that the depth does not constrain (rad^2 or m^2): nothing is known.
constexpr double kUnconstrainedVariance = 1e6;

// rms^2 (J^T J)^-1 on the directions that ata (J^T J, 6x6) constrains, kUnconstrainedVariance elsewhere.
Eigen::Matrix<double, 6, 6> covarianceFromInformation(const Eigen::Matrix<double, 6, 6>& ata, double rms_m,
                                                      double degenerate_ratio);

// How well one frame's own geometry constrains a pose: the point-to-plane normal matrix of its vertices
// and normals (camera frame, about the camera centre), as ICP would build it at zero motion. Returns the
// number of eigen-directions below degenerate_ratio times the strongest; *condition gets the smallest
// ratio. Used on a first frame, which has no model to be tracked against but must still not start one
// from a bare wall.
int countDegenerateDirections(const SurfaceLevel& level, double degenerate_ratio, double* condition);

class ProjectiveIcp {
 public:
  explicit ProjectiveIcp(const FusionConfig& config) : config_(config) {}
  void setConfig(const FusionConfig& config) { config_ = config; }

  // Aligns the current frame's pyramid (camera-frame vertices) to the model, starting from initial guess
  // T_world_camera. The increment of each iteration rotates about the camera centre, so the system's
  // conditioning does not depend on where the world origin lies.
  IcpResult align(const DepthPyramid& current, const ModelPyramid& model,
                  const Eigen::Isometry3d& initial_T_world_camera) const;

 private:
  FusionConfig config_;
};

}  // namespace stm
