// KinectFusion Large Scale on the CPU: per depth frame, preprocessing, ICP against the ray-cast model,
// integration, the volume shift when the camera's target leaves the centre, and the ray cast for the next
// frame; with tracking-failure handling that the original lacks.
#pragma once

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"
#include "stereo_terrain_mapping/core/fusion/depth_pyramid.h"
#include "stereo_terrain_mapping/core/fusion/fusion_config.h"
#include "stereo_terrain_mapping/core/fusion/motion_prior.h"
#include "stereo_terrain_mapping/core/fusion/projective_icp.h"
#include "stereo_terrain_mapping/core/fusion/raycaster.h"
#include "stereo_terrain_mapping/core/fusion/tsdf_volume.h"
#include "stereo_terrain_mapping/core/fusion/world_model.h"

namespace stm {

enum class TrackingState {
  kEmpty,     // no model yet: the next usable frame starts one at the current pose
  kTracking,
  kLost,      // pose held; frames are tracked against the last model but not integrated
};
const char* toString(TrackingState state);

struct FusionTimings {
  double preprocess_ms = 0.0;
  double icp_ms = 0.0;
  double integrate_ms = 0.0;
  double raycast_ms = 0.0;
  double total_ms = 0.0;
};

struct FusionFrameResult {
  TrackingState state = TrackingState::kEmpty;  // after this frame
  bool tracked = false;                          // this frame's pose came from ICP (or started the model)
  bool volume_reset = false;                     // the volume was cleared after too many lost frames
  bool shifted = false;                          // the volume moved
  bool used_imu_prior = false;                   // the accepted (or last tried) guess used the IMU rotation
  std::string guess;                             // where the accepted (or last tried) guess came from
  int guesses_tried = 0;                         // ICP runs this frame (one per guess until one passes)
  bool model_updated = false;                    // integrated and ray cast (false: tracked only, or lost)
  std::string failure;                           // why the frame was not tracked, empty when it was
  int lost_frames = 0;
  IcpResult icp;
  int bricks_integrated = 0;
  RaycastStats raycast;
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  FusionTimings timings;
};

class KinfuLargeScale {
 public:
  // The world frame is whatever T_world_camera0 is given in (the ROS layer passes the camera's pose in
  // map, i.e. Eq. 3's initial camera pose in the robot frame); the volume is placed around the camera's
  // target point.
  KinfuLargeScale(const FusionConfig& config, const PinholeCamera& camera,
                  const Eigen::Isometry3d& T_world_camera0 = Eigen::Isometry3d::Identity());
  // The same, adopting `volume` when prepareVolume() made it for the same volume parameters (else it is
  // dropped and a volume built as above).
  KinfuLargeScale(const FusionConfig& config, const PinholeCamera& camera, const Eigen::Isometry3d& T_world_camera0,
                  std::unique_ptr<TsdfVolume> volume);
  // A volume for config with the bricks of a first frame allocated (most of a map's warm-up, see
  // warmUp()): for a caller that builds it ahead of the first frame, on another thread (the mapping
  // nodelet, at its start).
  static std::unique_ptr<TsdfVolume> prepareVolume(const FusionConfig& config);

  // depth_m: CV_32FC1 metres (0, NaN or out of range = missing) of the camera's size. processFrame() is
  // track() and then updateModel().
  FusionFrameResult processFrame(const cv::Mat& depth_m, const MotionPrior& prior);
  // rotation_prior: the camera's rotation since the previous frame (R_prev^T R_now), from the IMU.
  FusionFrameResult processFrame(const cv::Mat& depth_m, const Eigen::Quaterniond* rotation_prior = nullptr);

  // The part that must run every frame: the depth pyramid and ICP against the last ray-cast model, from
  // the prior's guesses (poseGuesses()) in turn until one passes the tracking tests.
  FusionFrameResult track(const cv::Mat& depth_m, const MotionPrior& prior);
  // The part that may wait when the mapping is behind: integrating the frame track() just tracked,
  // shifting the volume, ray casting the model from its pose. Does nothing after an untracked frame.
  void updateModel(FusionFrameResult* result);
  // Whether the frame just tracked may skip updateModel() (skipModelUpdate()): there is a model to track
  // the next frame against, and fewer than config().max_skipped_model_updates updates were skipped in a
  // row. The policy that decides when to ask (a newer frame waiting, say) is the caller's.
  bool modelUpdateMaySkip() const;
  void skipModelUpdate();

  // Parameters that do not change the volume's geometry take effect from the next frame; volume size,
  // resolution, truncation and world resolution are kept (a new KinfuLargeScale changes those).
  void setConfig(const FusionConfig& config);

  // Exports the volume's surface to the world model, clears the volume and starts again at this pose.
  void reset(const Eigen::Isometry3d& T_world_camera);
  // Adds the surface of the whole current volume to the world model (before saving it, say).
  void exportVolumeToWorld();

  const Eigen::Isometry3d& pose() const { return T_world_camera_; }
  TrackingState state() const { return state_; }
  const FusionConfig& config() const { return config_; }
  const PinholeCamera& camera() const { return camera_; }
  const TsdfVolume& volume() const { return *volume_; }
  const WorldModel& world() const { return *world_; }
  // The model as ray cast from the last tracked pose (world-frame vertices and normals, full resolution).
  const ModelPyramid& model() const { return model_; }

 private:
  void placeVolume(const Eigen::Isometry3d& T_world_camera);
  Eigen::Vector3d targetPoint(const Eigen::Isometry3d& T_world_camera) const;
  // Empty when the current frame's own geometry constrains at least 6 - max_degenerate_directions
  // directions, else why not.
  std::string plainFrame() const;
  // Empty when the ICP result is acceptable, else why not.
  std::string judge(const IcpResult& icp, const Eigen::Isometry3d& guess) const;
  // ICP from guess g, judged: result's icp, guess, used_imu_prior and failure.
  void tryGuess(const PoseGuess& g, const MotionPrior& prior, FusionFrameResult* result) const;
  // After guesses[accepted] passed: the later predictions of the whole motion that disagree with its result
  // are tried too, and the better fit kept (FusionConfig::cross_check_predictions).
  void crossCheck(const std::vector<PoseGuess>& guesses, size_t accepted, const MotionPrior& prior,
                  FusionFrameResult* result) const;
  // The farthest a model vertex can be from the camera on an axis (ModelPyramid::build's max_range_m).
  double modelRange() const;
  void integrateAndPredict(FusionFrameResult* result);
  void boundWorld();  // FusionConfig::world_keep_radius_m, after a shift
  void markLost(FusionFrameResult* result, const Eigen::Isometry3d& held);

  FusionConfig config_;
  PinholeCamera camera_;
  std::unique_ptr<TsdfVolume> volume_;
  std::unique_ptr<WorldModel> world_;
  Eigen::Vector3d pruned_at_ = Eigen::Vector3d::Zero();  // the volume's centre at the last pruning
  bool pruned_at_valid_ = false;
  ProjectiveIcp icp_;
  // Memory a first frame would otherwise allocate: bricks for a frame's worth of surface (7-Scenes and the
  // synthetic stairs touch 8-11k a frame at 512^3 over 3 m), the pyramid's and the ray cast's images.
  static constexpr int kWarmBricks = 8192;
  void warmUp();
  DepthPyramid pyramid_;
  ModelPyramid model_;
  cv::Mat ray_vertices_, ray_normals_;
  Eigen::Isometry3d T_world_camera_;
  TrackingState state_ = TrackingState::kEmpty;
  int lost_frames_ = 0;
  ConstantVelocityModel velocity_;
  double last_tracked_stamp_s_ = std::numeric_limits<double>::quiet_NaN();
  double gap_s_ = std::numeric_limits<double>::quiet_NaN();  // this frame's time since the last tracked
  bool update_pending_ = false;  // track() tracked a frame that updateModel() has not integrated yet
  int skipped_updates_in_row_ = 0;
};

}  // namespace stm
