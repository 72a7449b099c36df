// stereo_terrain_mapping/kinfu: depth frames to the camera pose in map and the fused surface, through the
// ROS-free KinfuLargeScale. Thin: converts messages, reads parameters, looks up tf, calls the core.
//
// Frames (REP-105). The map frame is the robot's frame at the first frame: odom if tf has it, else
// base_link (Eq. 3 of the paper: the camera's initial pose in the robot frame starts the chain). The
// estimate goes out as map->odom (or map->base_link), so that tf's chain to the camera agrees with it.
// With base_frame empty (a bare depth camera) map is the first camera frame and map->camera is published.
//
// The mapping nodelet's declaration, shared by its two implementation files: kinfu_nodelet.cpp (set-up,
// input, tracking) and kinfu_outputs.cpp (pose, odometry, surface, world, services, diagnostics).
#pragma once

#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include <boost/make_shared.hpp>
#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Time.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "stereo_terrain_mapping/KinfuConfig.h"
#include "stereo_terrain_mapping/SaveWorld.h"
#include "stereo_terrain_mapping/core/common/imu_attitude_buffer.h"
#include "stereo_terrain_mapping/core/common/relevel_policy.h"
#include "stereo_terrain_mapping/core/common/latest_worker.h"
#include "stereo_terrain_mapping/core/common/recent_change.h"
#include "stereo_terrain_mapping/core/common/running_median.h"
#include "stereo_terrain_mapping/core/common/steady_clock.h"
#include "stereo_terrain_mapping/core/common/output_path.h"
#include "stereo_terrain_mapping/core/common/take_share_monitor.h"
#include "stereo_terrain_mapping/core/fusion/gyro_integrator.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/fusion/model_update_policy.h"
#include "stereo_terrain_mapping/core/fusion/odometry_estimate.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/guarded_callback.h"
#include "stereo_terrain_mapping/ros/hand_over_diagnostics.h"
#include "stereo_terrain_mapping/ros/point_clouds.h"
#include "stereo_terrain_mapping/ros/stage_diagnostics.h"
#include "stereo_terrain_mapping/ros/tf_lookup.h"
#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

namespace stm {

namespace enc = sensor_msgs::image_encodings;
using sensor_msgs::CameraInfo;
using sensor_msgs::CameraInfoConstPtr;
using sensor_msgs::Image;
using sensor_msgs::ImageConstPtr;

class KinfuNodelet : public nodelet::Nodelet {
 private:
  using Policy = message_filters::sync_policies::ExactTime<Image, CameraInfo>;

  // A depth frame with its camera_info, as the synchroniser pairs them.
  struct Frame {
    ImageConstPtr depth;
    CameraInfoConstPtr info;
  };

 public:
  ~KinfuNodelet() override {
    worker_.stop();
    if (volume_preparer_.joinable()) volume_preparer_.join();
  }

 private:
  void onInit() override;
  // Hands the frame to the worker (latest wins: a frame still waiting when a newer one comes is dropped).
  void frameCb(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info);
  // period_s: the camera's period (cameraPeriod(), as takeFrame read it).
  void processFrame(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info, double period_s);
  // processFrame between the announcement of the next take (mapping/ready_at) and its own timing.
  void takeFrame(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info);
  // What tf and the IMU say of the camera's motion since the previous frame processed.
  MotionPrior motionPrior(const ros::Time& stamp);
  void imuCb(const sensor_msgs::ImuConstPtr& imu);  // guarded: imuCbUnguarded's exceptions are counted
  void imuCbUnguarded(const sensor_msgs::ImuConstPtr& imu);
  void reconfigureCb(stereo_terrain_mapping::KinfuConfig& config, uint32_t level);
  bool resetSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  bool saveWorldSrv(stereo_terrain_mapping::SaveWorld::Request& req, stereo_terrain_mapping::SaveWorld::Response& res);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);

  // Depth in metres as a view of the message where it already is (32FC1), else converted (16UC1 mm).
  bool depthView(const ImageConstPtr& msg, cv::Mat* depth_m);
  bool lookup(const std::string& target, const std::string& source, const ros::Time& stamp, Eigen::Isometry3d* T);
  // The rotation that levels anchor_frame_ at `stamp` (roll and pitch from the IMU, heading kept).
  // From the IMU's orientation near `stamp`, else from the accelerometer's mean over the 0.5 s before it
  // (IMUs without an orientation, REP-145 covariance[0] = -1). False with *wait set while the
  // accelerometer's window is still filling.
  // window_s: the accelerometer window (s; negative: the buffer's 0.5 s).
  bool levelling(const ros::Time& stamp, double window_s, Eigen::Matrix3d* L, bool* wait);
  // The same from an attitude already taken from the buffer (ok): the IMU frame moved onto the anchor.
  bool levellingFrom(const ImuAttitude& attitude, const ros::Time& stamp, Eigen::Matrix3d* L);
  // While relevel_ is pending: ends it if the camera moved, or restarts the map levelled over its window
  // of accelerometer once that is in (the next start() takes start_window_s_).
  void relevelIfStill(const ros::Time& stamp);
  // Starts mapping at this frame: decides the map frame's anchor and builds the core.
  bool start(const PinholeCamera& camera, const std::string& camera_frame, const ros::Time& stamp);
  void publishPose(const Eigen::Isometry3d& T_map_camera, const std_msgs::Header& header);
  void publishSurface(const std_msgs::Header& header);
  void publishWorld(const ros::Time& stamp);

  std::mutex mutex_;  // the core and everything below it: frame callback, services, reconfigure
  std::unique_ptr<KinfuLargeScale> kinfu_;
  FusionConfig config_;
  bool config_rebuild_ = false;
  PinholeCamera camera_;
  std::string camera_frame_;
  std::string anchor_frame_;  // odom, base_link or the camera frame: what map->X is published for
  ros::Time last_stamp_;
  Eigen::Isometry3d T_map_camera_prev_ = Eigen::Isometry3d::Identity();
  ros::Time prev_stamp_, prev_twist_stamp_;
  Matrix6d prev_pose_cov_ = Matrix6d::Zero();
  bool prev_tracked_ = false;
  OdometryCovarianceConfig odom_covariance_;

  std::string map_frame_, odom_frame_, base_frame_, imu_frame_, output_dir_;
  bool publish_tf_ = true;
  int surface_stride_ = 2;
  double tf_timeout_ = 0.05;

  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  tf2_ros::TransformBroadcaster tf_broadcaster_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::SubscriberFilter sub_depth_;  // ~image_transport: raw by default
  message_filters::Subscriber<CameraInfo> sub_info_;
  std::shared_ptr<message_filters::Synchronizer<Policy>> sync_;
  ros::Subscriber sub_imu_, sub_right_info_;
  // f * baseline of the stereo pair (px m) from the right camera_info (under imu_mutex_), 0 until one came:
  // with the matcher's disparity noise it gives the depth noise model ICP weights its pairs by.
  double stereo_fb_ = 0.0, disparity_noise_px_ = 0.25;
  // The IMU's data, under imu_mutex_ alone (not mutex_, which a frame holds for its whole processing), so
  // that IMU callbacks never wait for a frame.
  std::mutex imu_mutex_;
  GyroIntegrator gyro_;
  ImuAttitudeBuffer attitude_;  // orientations or, without them, accelerations: relevel_'s window + 0.5 s
  std::string level_source_ = "none";
  double level_wait_s_ = 1.0;       // longest wait at the start for the accelerometer's window
  ros::Time first_frame_stamp_;
  bool level_map_ = true, map_levelled_ = false;
  double level_roll_deg_ = 0.0, level_pitch_deg_ = 0.0;
  // Re-levelling (IMUs without an orientation; core/common/relevel_policy.h says why): ~relevel_window.
  RelevelPolicy relevel_;
  double level_window_s_ = 0.0;   // the accelerometer span the map was levelled over (0: an orientation)
  double start_window_s_ = -1.0;  // the window the next start() levels over (negative: the buffer's)
  Eigen::Matrix3d level_L_ = Eigen::Matrix3d::Identity();
  uint64_t relevels_ = 0;
  ros::Publisher pub_pose_, pub_odom_, pub_surface_, pub_world_markers_, pub_world_points_;
  // mapping/ready_at (std_msgs/Time, wall clock): when a frame is taken, when the next will be, from the
  // median of the last frames' times. The stereo nodelet's ~pace_to_mapping starts its next pair by it.
  ros::Publisher pub_ready_at_;
  // Worker thread only: the wall time of the last frames that updated the model and of those tracked only.
  RunningMedian full_frame_ms_{9}, tracked_only_ms_{9};
  // The first map's volume, prepared at onInit on volume_preparer_ (start() takes it when it is ready).
  std::mutex prepared_mutex_;
  std::unique_ptr<TsdfVolume> prepared_volume_;
  std::thread volume_preparer_;
  bool pacing_announced_ = false;  // the last take announced the next on mapping/ready_at
  int frames_since_start_ = 0;     // frames processed since the map (re)started, under mutex_
  // Which tracked frames skip the model update under overload (~skip_model_updates_when_behind,
  // ~skip_calm_s, ~skip_max_model_age_periods); written by the worker under mutex_.
  ModelUpdatePolicy update_policy_;
  // mapping/ready_at goes out only while the mapping is overloaded: over the last 2 s of stamps it took
  // fewer than 70 % of the camera's frames. A mapping that keeps up (or nearly: the odd frame missed) has
  // nothing to pace, and stereo then starts each pair as it comes; paced, on the 2-core VM at rate 1.0
  // where the mapping misses a frame now and then, it took 128-136 of 150 frames instead of 148-150.
  TakeShareMonitor take_share_;  // 2 s window, 70 %; under mutex_
  // The camera's period from the left camera_info's stamps, every one (not only the frames taken), and
  // from their arrival on the wall clock (a replay at rate r: the stamps' period / r).
  std::mutex period_mutex_;
  RunningMedian camera_period_s_{15}, camera_wall_period_s_{15};
  ros::Time last_info_stamp_;
  ros::WallTime last_info_wall_;
  void infoCb(const CameraInfoConstPtr& info);
  double cameraPeriod();
  // Worker thread: whether the mapping takes longer per frame than the camera's wall-clock period even with
  // the update policy's skips (then stereo is paced to it).
  bool mappingShortOfTime();

  ros::ServiceServer srv_reset_, srv_save_;
  std::unique_ptr<dynamic_reconfigure::Server<stereo_terrain_mapping::KinfuConfig>> reconfigure_;
  std::unique_ptr<StageDiagnostics> diagnostics_;  // published on a wall-clock timer

  // Counters for diagnostics.
  uint64_t frames_waiting_for_level_ = 0;
  uint64_t imu_prior_frames_ = 0, odom_prior_frames_ = 0, model_updates_skipped_ = 0;
  std::map<std::string, uint64_t> accepted_guesses_;  // tracked frames per source of ICP's initial guess
  size_t world_cells_ = 0;
  double world_mb_ = 0.0;
  uint64_t frames_ = 0, tracked_ = 0, lost_ = 0, resets_ = 0, shifts_ = 0, zero_copy_frames_ = 0;
  uint64_t bad_encoding_ = 0, bad_size_ = 0, bad_info_ = 0, time_jumps_ = 0, stale_stamps_ = 0, missing_tf_ = 0, reinit_ = 0;
  FusionFrameResult last_;
  std::string last_failure_;
  bool skip_updates_when_behind_ = true;
  double last_frame_age_ms_ = 0.0;  // wall-clock from the depth's stamp to its pose, at the last frame

  RecentChange recent_drops_;  // WARN while bad input came within the last 10 s, not for the node's life
  std::atomic<uint64_t> callback_errors_{0};  // exceptions caught in guarded subscriber callbacks

  // Last member: stopped (joined) first, before anything its work uses is destroyed.
  LatestWorker<Frame> worker_;
};

}  // namespace stm
