// stereo_terrain_mapping/kinfu: depth frames to the camera pose in map and the fused surface, through the
// ROS-free KinfuLargeScale. Thin: converts messages, reads parameters, looks up tf, calls the core.
//
// Frames (REP-105). The map frame is the robot's frame at the first frame: odom if tf has it, else
// base_link (Eq. 3 of the paper: the camera's initial pose in the robot frame starts the chain). The
// estimate goes out as map->odom (or map->base_link), so that tf's chain to the camera agrees with it.
// With base_frame empty (a bare depth camera) map is the first camera frame and map->camera is published.
#include <atomic>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>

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
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/image_encodings.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "stereo_terrain_mapping/KinfuConfig.h"
#include "stereo_terrain_mapping/SaveWorld.h"
#include "stereo_terrain_mapping/core/common/gravity_levelling.h"
#include "stereo_terrain_mapping/core/common/latest_worker.h"
#include "stereo_terrain_mapping/core/common/recent_change.h"
#include "stereo_terrain_mapping/core/common/steady_clock.h"
#include "stereo_terrain_mapping/core/common/output_path.h"
#include "stereo_terrain_mapping/core/fusion/gyro_integrator.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/fusion/odometry_estimate.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/guarded_callback.h"
#include "stereo_terrain_mapping/ros/hand_over_diagnostics.h"
#include "stereo_terrain_mapping/ros/point_clouds.h"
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
  ~KinfuNodelet() override { worker_.stop(); }

 private:
  void onInit() override;
  // Hands the frame to the worker (latest wins: a frame still waiting when a newer one comes is dropped).
  void frameCb(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info);
  void processFrame(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info);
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
  bool levelling(const ros::Time& stamp, Eigen::Matrix3d* L, bool* wait);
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
  image_transport::SubscriberFilter sub_depth_;  // ~image_transport picks the transport (raw by default)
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
  std::deque<std::pair<double, Eigen::Quaterniond>> attitudes_;  // the IMU's orientation, last 2 s
  std::deque<std::pair<double, Eigen::Vector3d>> accelerations_;  // without an orientation: last 2 s
  bool imu_seen_ = false;
  std::string level_source_ = "none";
  double level_wait_s_ = 1.0;       // longest wait at the start for the accelerometer's window
  ros::Time first_frame_stamp_;
  bool level_map_ = true, map_levelled_ = false;
  double level_roll_deg_ = 0.0, level_pitch_deg_ = 0.0;
  ros::Publisher pub_pose_, pub_odom_, pub_surface_, pub_world_markers_, pub_world_points_;
  ros::ServiceServer srv_reset_, srv_save_;
  std::unique_ptr<dynamic_reconfigure::Server<stereo_terrain_mapping::KinfuConfig>> reconfigure_;
  std::unique_ptr<diagnostic_updater::Updater> diagnostics_;
  ros::WallTimer diagnostics_timer_;

  // Counters for diagnostics.
  uint64_t frames_waiting_for_level_ = 0;
  uint64_t imu_prior_frames_ = 0, odom_prior_frames_ = 0, model_updates_skipped_ = 0;
  std::map<std::string, uint64_t> accepted_guesses_;  // tracked frames per source of ICP's initial guess
  size_t world_cells_ = 0;
  uint64_t frames_ = 0, tracked_ = 0, lost_ = 0, resets_ = 0, shifts_ = 0, zero_copy_frames_ = 0;
  uint64_t bad_encoding_ = 0, bad_size_ = 0, bad_info_ = 0, time_jumps_ = 0, missing_tf_ = 0, reinit_ = 0;
  FusionFrameResult last_;
  std::string last_failure_;
  bool skip_updates_when_behind_ = true;
  double last_frame_age_ms_ = 0.0;  // wall-clock from the depth's stamp to its pose, at the last frame

  RecentChange recent_drops_;  // WARN while bad input came within the last 10 s, not for the node's life
  std::atomic<uint64_t> callback_errors_{0};  // exceptions caught in guarded subscriber callbacks

  // Last member: stopped (joined) first, before anything its work uses is destroyed.
  LatestWorker<Frame> worker_;
};

void KinfuNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  pnh.param<std::string>("map_frame", map_frame_, "map");
  pnh.param<std::string>("odom_frame", odom_frame_, "odom");
  pnh.param<std::string>("base_frame", base_frame_, "base_link");
  pnh.param<std::string>("imu_frame", imu_frame_, "");  // empty: the Imu message's frame_id
  pnh.param<std::string>("output_dir", output_dir_, "/tmp/stereo_terrain_mapping");
  pnh.param("publish_tf", publish_tf_, true);
  pnh.param("odometry_covariance_inflation", odom_covariance_.inflation, odom_covariance_.inflation);
  pnh.param("surface_stride", surface_stride_, 2);
  pnh.param("tf_timeout", tf_timeout_, 0.05);
  pnh.param("level_map", level_map_, true);
  pnh.param("level_wait", level_wait_s_, 1.0);
  // Under overload a tracked frame may skip integration and the ray cast (FusionConfig::
  // max_skipped_model_updates in a row) when a newer frame already waits: tracking keeps every frame it can.
  pnh.param("skip_model_updates_when_behind", skip_updates_when_behind_, true);

  tf_buffer_ = std::make_unique<tf2_ros::Buffer>(ros::Duration(30.0));
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);

  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<stereo_terrain_mapping::KinfuConfig>>(pnh);
  reconfigure_->setCallback([this](stereo_terrain_mapping::KinfuConfig& c, uint32_t level) { reconfigureCb(c, level); });

  diagnostics_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
  diagnostics_->setHardwareID("mapping");
  diagnostics_->add("mapping", this, &KinfuNodelet::diagnose);
  // Also when no frame arrives (or every frame is dropped): diagnostics must show why.
  diagnostics_timer_ = nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) {
    std::lock_guard<std::mutex> lock(mutex_);
    diagnostics_->update();
  });

  pub_pose_ = nh.advertise<geometry_msgs::PoseStamped>("mapping/pose", 5);
  pub_odom_ = nh.advertise<nav_msgs::Odometry>("mapping/odometry", 5);
  pub_surface_ = nh.advertise<sensor_msgs::PointCloud2>("mapping/surface", 2);
  pub_world_markers_ = nh.advertise<visualization_msgs::MarkerArray>("mapping/world", 1, true);
  pub_world_points_ = nh.advertise<sensor_msgs::PointCloud2>("mapping/world_points", 1, true);
  srv_reset_ = pnh.advertiseService("reset", &KinfuNodelet::resetSrv, this);
  srv_save_ = pnh.advertiseService("save_world", &KinfuNodelet::saveWorldSrv, this);

  // The mapping runs whether or not anyone listens: its pose feeds tf, which the terrain needs.
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  sub_depth_.subscribe(*it_, "stereo/depth", 2, image_transport::TransportHints("raw", ros::TransportHints(), pnh));
  sub_info_.subscribe(nh, "stereo/left/camera_info", 5);
  sync_ = std::make_shared<message_filters::Synchronizer<Policy>>(Policy(5), sub_depth_, sub_info_);
  sync_->registerCallback(&KinfuNodelet::frameCb, this);
  worker_.start([this](Frame& f) { processFrame(f.depth, f.info); },
                [this](const std::string& what) {
                  NODELET_ERROR_THROTTLE(5.0, "kinfu: frame processing failed: %s; the frame is dropped", what.c_str());
                });
  sub_imu_ = nh.subscribe<sensor_msgs::Imu>("imu/data", 400, &KinfuNodelet::imuCb, this);
  sub_right_info_ = nh.subscribe<CameraInfo>("stereo/right/camera_info", 1, [this](const CameraInfoConstPtr& info) {
    // A rectified pair's right projection holds -fx * baseline in P[3] (REP-104 / image_geometry).
    const double fb = -info->P[3];
    std::lock_guard<std::mutex> lock(imu_mutex_);
    stereo_fb_ = std::isfinite(fb) && fb > 0.0 ? fb : 0.0;
  });
}

void KinfuNodelet::reconfigureCb(stereo_terrain_mapping::KinfuConfig& c, uint32_t level) {
  FusionConfig f;
  f.min_depth_m = c.min_depth;
  f.max_depth_m = c.max_depth;
  f.bilateral_radius_px = c.bilateral_radius;
  f.bilateral_sigma_space_px = c.bilateral_sigma_space;
  f.bilateral_sigma_depth_m = c.bilateral_sigma_depth;
  f.icp_iterations = {{c.icp_iterations_fine, c.icp_iterations_mid, c.icp_iterations_coarse}};
  f.icp_fine_stride = c.icp_fine_stride;
  f.raycast_level = c.raycast_level;
  f.icp_distance_gate_m = c.icp_distance_gate;
  f.icp_angle_gate_deg = c.icp_angle_gate;
  f.icp_degenerate_ratio = c.icp_degenerate_ratio;
  f.use_imu_prior = c.use_imu_prior;
  f.use_odom_prior = c.use_odom_prior;
  f.use_constant_velocity = c.use_constant_velocity;
  f.constant_velocity_max_gap_s = c.constant_velocity_max_gap;
  f.max_skipped_model_updates = c.max_skipped_model_updates;
  f.min_valid_fraction = c.min_valid_fraction;
  f.min_inlier_fraction = c.min_inlier_fraction;
  f.min_overlap_fraction = c.min_overlap_fraction;
  f.depth_noise_k = c.depth_noise;
  f.icp_noise_floor_m = c.icp_noise_floor;
  disparity_noise_px_ = c.disparity_noise;
  f.max_degenerate_directions = c.max_degenerate_directions;
  f.max_translation_per_frame_m = c.max_translation_per_frame;
  f.max_rotation_per_frame_deg = c.max_rotation_per_frame;
  f.lost_frames_before_reset = c.lost_frames_before_reset;
  f.volume_size_m = c.volume_size;
  f.volume_resolution = c.volume_resolution;
  f.truncation_m = c.truncation;
  f.max_weight = c.max_weight;
  f.distance_camera_target_m = c.distance_camera_target;
  f.shift_threshold_m = c.shift_threshold;
  f.world_resolution_m = c.world_resolution;
  f.world_min_weight = c.world_min_weight;
  const std::string repairs = repairFusionConfig(&f);
  if (!repairs.empty()) NODELET_WARN("kinfu: parameters repaired: %s", repairs.c_str());
  // Report the values in use back to the client.
  c.volume_resolution = f.volume_resolution;
  c.truncation = f.truncation_m;
  c.bilateral_sigma_depth = f.bilateral_sigma_depth_m;
  c.max_depth = f.max_depth_m;
  std::lock_guard<std::mutex> lock(mutex_);
  config_ = f;
  if (kinfu_ && (level & 1)) config_rebuild_ = true;  // applied on the next frame, at the current pose
}

void KinfuNodelet::imuCb(const sensor_msgs::ImuConstPtr& imu) {
  runGuarded("kinfu: imu/data", &callback_errors_, [&] { imuCbUnguarded(imu); });
}

void KinfuNodelet::imuCbUnguarded(const sensor_msgs::ImuConstPtr& imu) {
  std::lock_guard<std::mutex> lock(imu_mutex_);
  imu_seen_ = true;
  if (!gyro_.add(imu->header.stamp.toSec(), Eigen::Vector3d(imu->angular_velocity.x, imu->angular_velocity.y,
                                                            imu->angular_velocity.z)))
    NODELET_WARN_THROTTLE(5.0, "kinfu: IMU sample out of order or not finite at %.3f s; skipped",
                          imu->header.stamp.toSec());
  if (imu_frame_.empty()) imu_frame_ = imu->header.frame_id;
  // The attitude, when the IMU gives one (REP-145: covariance[0] = -1 says it does not): it levels the map.
  const auto& q = imu->orientation;
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (imu->orientation_covariance[0] != -1.0 && std::isfinite(norm) && std::fabs(norm - 1.0) < 0.01) {
    attitudes_.emplace_back(imu->header.stamp.toSec(), Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized());
    while (attitudes_.size() > 1 && attitudes_.back().first - attitudes_.front().first > 2.0) attitudes_.pop_front();
  } else {
    const Eigen::Vector3d a(imu->linear_acceleration.x, imu->linear_acceleration.y, imu->linear_acceleration.z);
    if (a.allFinite()) accelerations_.emplace_back(imu->header.stamp.toSec(), a);
    while (accelerations_.size() > 1 && accelerations_.back().first - accelerations_.front().first > 2.0)
      accelerations_.pop_front();
  }
}

bool KinfuNodelet::levelling(const ros::Time& stamp, Eigen::Matrix3d* L, bool* wait) {
  *wait = false;
  Eigen::Matrix3d R_world_imu;
  std::string imu_frame, source;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    imu_frame = imu_frame_;
    // The IMU attitude nearest the frame, within 0.1 s.
    const std::pair<double, Eigen::Quaterniond>* best = nullptr;
    for (const auto& a : attitudes_)
      if (std::fabs(a.first - stamp.toSec()) < 0.1 &&
          (!best || std::fabs(a.first - stamp.toSec()) < std::fabs(best->first - stamp.toSec())))
        best = &a;
    if (best) {
      R_world_imu = best->second.toRotationMatrix();
      source = "IMU orientation";
    } else if (!accelerations_.empty()) {
      std::vector<Eigen::Vector3d> window;
      for (const auto& a : accelerations_)
        if (a.first > stamp.toSec() - 0.5 && a.first <= stamp.toSec() + 0.005) window.push_back(a.second);
      const GravityEstimate g = estimateGravity(window);
      if (!g.ok) {
        *wait = accelerations_.back().first < stamp.toSec() + 0.5;  // more samples may settle it
        return false;
      }
      R_world_imu = levelRotation(g);
      std::ostringstream what;
      what << "accelerometer (" << g.samples << " samples, spread " << g.spread_m_s2 << " m/s^2)";
      source = what.str();
    } else {
      *wait = imu_seen_;
      return false;
    }
  }
  Eigen::Isometry3d T_imu_anchor = Eigen::Isometry3d::Identity();
  if (!imu_frame.empty() && imu_frame != anchor_frame_ && !lookup(imu_frame, anchor_frame_, stamp, &T_imu_anchor))
    return false;
  const Eigen::Matrix3d R_world_anchor = R_world_imu * T_imu_anchor.linear();
  // Keep the anchor's heading (map's x stays the robot's forward at the start); remove roll and pitch.
  const double yaw = std::atan2(R_world_anchor(1, 0), R_world_anchor(0, 0));
  *L = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_world_anchor;
  level_source_ = source;
  return true;
}

bool KinfuNodelet::depthView(const ImageConstPtr& msg, cv::Mat* depth_m) {
  try {
    if (msg->encoding == enc::TYPE_32FC1) {
      *depth_m = cv_bridge::toCvShare(msg)->image;  // a view of the message: no copy
      return true;
    }
    if (msg->encoding == enc::TYPE_16UC1 || msg->encoding == enc::MONO16) {
      // REP-118: 16-bit depth is millimetres, 0 = unknown.
      cv_bridge::toCvShare(msg)->image.convertTo(*depth_m, CV_32FC1, 0.001);
      return true;
    }
  } catch (const cv_bridge::Exception& e) {
    NODELET_ERROR_THROTTLE(5.0, "kinfu: depth image: %s; dropping the frame", e.what());
    ++bad_encoding_;
    return false;
  }
  NODELET_ERROR_THROTTLE(5.0, "kinfu: depth has encoding '%s'; expected 32FC1 (metres) or 16UC1 (millimetres) "
                              "(REP-118); dropping the frame", msg->encoding.c_str());
  ++bad_encoding_;
  return false;
}

bool KinfuNodelet::lookup(const std::string& target, const std::string& source, const ros::Time& stamp,
                          Eigen::Isometry3d* T) {
  return lookupTransformWall(*tf_buffer_, target, source, stamp, tf_timeout_, T, nullptr);
}

bool KinfuNodelet::start(const PinholeCamera& camera, const std::string& camera_frame, const ros::Time& stamp) {
  Eigen::Isometry3d T_anchor_camera = Eigen::Isometry3d::Identity();
  if (base_frame_.empty()) {
    anchor_frame_ = camera_frame;
  } else if (!odom_frame_.empty() && lookup(odom_frame_, camera_frame, stamp, &T_anchor_camera)) {
    anchor_frame_ = odom_frame_;
  } else if (lookup(base_frame_, camera_frame, stamp, &T_anchor_camera)) {
    anchor_frame_ = base_frame_;
    if (!odom_frame_.empty())
      NODELET_INFO("kinfu: no tf %s -> %s; publishing %s -> %s instead", odom_frame_.c_str(), camera_frame.c_str(),
                   map_frame_.c_str(), base_frame_.c_str());
  } else {
    ++missing_tf_;
    NODELET_WARN_THROTTLE(5.0, "kinfu: no tf %s -> %s at %.3f s (calibration and PTU joints): cannot place the "
                               "map yet; waiting", base_frame_.c_str(), camera_frame.c_str(), stamp.toSec());
    return false;
  }
  // Level the map with the IMU's attitude (REP-105: map has z up), so that heights in map are heights;
  // the anchor's heading is kept. Without an attitude, map is the anchor at the start as it is.
  Eigen::Isometry3d T_map_camera0 = T_anchor_camera;
  map_levelled_ = false;
  level_roll_deg_ = level_pitch_deg_ = 0.0;
  if (level_map_ && anchor_frame_ != camera_frame) {
    Eigen::Matrix3d L;
    bool wait = false;
    if (first_frame_stamp_.isZero() || stamp < first_frame_stamp_) first_frame_stamp_ = stamp;
    if (levelling(stamp, &L, &wait)) {
      T_map_camera0 = Eigen::Isometry3d(L) * T_anchor_camera;
      map_levelled_ = true;
      level_roll_deg_ = std::atan2(L(2, 1), L(2, 2)) * 180.0 / M_PI;
      level_pitch_deg_ = -std::asin(std::max(-1.0, std::min(1.0, L(2, 0)))) * 180.0 / M_PI;
      NODELET_INFO("kinfu: map levelled by the %s (%s at the start: roll %.2f deg, pitch %.2f deg)",
                   level_source_.c_str(), anchor_frame_.c_str(), level_roll_deg_, level_pitch_deg_);
    } else if (wait && (stamp - first_frame_stamp_).toSec() < level_wait_s_) {
      // An IMU without an orientation: wait (at most level_wait_s_) for half a second of its accelerometer.
      ++frames_waiting_for_level_;
      NODELET_INFO_THROTTLE(1.0, "kinfu: waiting for the accelerometer to level the map (no IMU orientation)");
      return false;
    } else {
      level_source_ = "none";
      NODELET_WARN("kinfu: no IMU attitude within 0.1 s of the first frame and no usable accelerometer window "
                   "(topic imu/data): map is %s at the start, not levelled; heights in map follow its tilt",
                   anchor_frame_.c_str());
    }
  }
  camera_ = camera;
  camera_frame_ = camera_frame;
  kinfu_ = std::make_unique<KinfuLargeScale>(config_, camera, T_map_camera0);
  world_cells_ = 0;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    gyro_.clearBefore(stamp.toSec());
  }
  first_frame_stamp_ = ros::Time();  // a later restart waits for its own levelling window
  prev_stamp_ = ros::Time();
  NODELET_INFO("kinfu: mapping starts at %.3f s: %dx%d, f %.1f px, volume %.2f m at %d^3, map = %s at start",
               stamp.toSec(), camera.width, camera.height, camera.fx, config_.volume_size_m,
               config_.volume_resolution, anchor_frame_.c_str());
  return true;
}

void KinfuNodelet::frameCb(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info) {
  if (worker_.put(Frame{depth_msg, info}))
    NODELET_DEBUG_THROTTLE(5.0, "kinfu: behind: a waiting depth frame was replaced by a newer one");
}

MotionPrior KinfuNodelet::motionPrior(const ros::Time& stamp) {
  MotionPrior prior;
  prior.stamp_s = stamp.toSec();
  if (prev_stamp_.isZero()) return prior;
  // The gyro's rotation since the previous frame, in the camera frame: R_ic(prev)^T dR_imu R_ic(now), with
  // the IMU-to-camera rotation from tf at both stamps (it changes as the PTU moves).
  std::string imu_frame;
  Eigen::Quaterniond dR_imu;
  bool have_rotation = false;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    imu_frame = imu_frame_;
    have_rotation = gyro_.rotationBetween(prev_stamp_.toSec(), stamp.toSec(), &dR_imu);
  }
  if (config_.use_imu_prior && !imu_frame.empty()) {
    Eigen::Isometry3d T_ic_prev, T_ic_now;
    if (have_rotation && lookup(imu_frame, camera_frame_, prev_stamp_, &T_ic_prev) &&
        lookup(imu_frame, camera_frame_, stamp, &T_ic_now)) {
      prior.rotation = Eigen::Quaterniond(T_ic_prev.linear().transpose() * dR_imu.toRotationMatrix() * T_ic_now.linear());
      prior.has_rotation = true;
      ++imu_prior_frames_;
    } else {
      NODELET_DEBUG_THROTTLE(5.0, "kinfu: no IMU rotation between %.3f and %.3f s; ICP starts from the last pose",
                             prev_stamp_.toSec(), stamp.toSec());
    }
  }
  // The robot's own odometry (leg odometry, a state estimator) when map is anchored on odom: the camera's
  // motion in odom between the two stamps, T_odom_cam(prev)^-1 T_odom_cam(now).
  if (config_.use_odom_prior && anchor_frame_ == odom_frame_ && !odom_frame_.empty()) {
    Eigen::Isometry3d T_oc_prev, T_oc_now;
    if (lookup(odom_frame_, camera_frame_, prev_stamp_, &T_oc_prev) && lookup(odom_frame_, camera_frame_, stamp, &T_oc_now)) {
      prior.motion = T_oc_prev.inverse() * T_oc_now;
      prior.has_motion = true;
      ++odom_prior_frames_;
    }
  }
  return prior;
}

void KinfuNodelet::processFrame(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++frames_;
  if (wasPublishedInThisProcess(depth_msg.get(), depth_msg->header.stamp)) ++zero_copy_frames_;
  const ros::Time stamp = depth_msg->header.stamp;

  PinholeCamera camera;
  std::string why;
  if (!pinholeFromInfo(*info, &camera, &why)) {
    NODELET_ERROR_THROTTLE(5.0, "kinfu: %s; dropping the frame", why.c_str());
    ++bad_info_;
    return;
  }
  if (static_cast<int>(depth_msg->width) != camera.width || static_cast<int>(depth_msg->height) != camera.height) {
    NODELET_ERROR_THROTTLE(5.0, "kinfu: depth is %ux%u but camera_info is for %dx%d; dropping the frame",
                           depth_msg->width, depth_msg->height, camera.width, camera.height);
    ++bad_size_;
    return;
  }
  cv::Mat depth;
  if (!depthView(depth_msg, &depth)) return;

  if (kinfu_ && !last_stamp_.isZero() && stamp <= last_stamp_) {
    NODELET_WARN("kinfu: time went backwards (%.3f s after %.3f s; a looped bag?): the map restarts",
                 stamp.toSec(), last_stamp_.toSec());
    ++time_jumps_;
    kinfu_.reset();
    std::lock_guard<std::mutex> imu_lock(imu_mutex_);
    gyro_.clear();
  }
  if (kinfu_ && (camera.width != camera_.width || camera.height != camera_.height ||
                 std::fabs(camera.fx - camera_.fx) > 1e-6 || std::fabs(camera.fy - camera_.fy) > 1e-6 ||
                 std::fabs(camera.cx - camera_.cx) > 1e-6 || std::fabs(camera.cy - camera_.cy) > 1e-6 ||
                 depth_msg->header.frame_id != camera_frame_)) {
    NODELET_WARN("kinfu: camera_info changed (now %dx%d, f %.2f, c %.2f %.2f, frame %s): the map restarts with "
                 "the new intrinsics", camera.width, camera.height, camera.fx, camera.cx, camera.cy,
                 depth_msg->header.frame_id.c_str());
    ++reinit_;
    kinfu_.reset();
  }
  if (kinfu_ && config_rebuild_) {
    NODELET_INFO("kinfu: volume parameters changed: the map restarts");
    kinfu_.reset();
  }
  config_rebuild_ = false;
  last_stamp_ = stamp;
  const bool starting = !kinfu_;
  if (starting && !start(camera, depth_msg->header.frame_id, stamp)) return;

  FusionConfig frame_config = config_;
  double fb = 0.0;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    fb = stereo_fb_;
  }
  if (fb > 0.0) frame_config.depth_noise_k = disparity_noise_px_ / fb;  // sigma_z = z^2 sigma_d / (f b)
  kinfu_->setConfig(frame_config);
  const MotionPrior prior = motionPrior(stamp);  // just the stamp at a start (prev_stamp_ is cleared)
  last_ = kinfu_->track(depth, prior);
  // What must run every frame has run; the model update may wait while a newer frame is already there.
  if (skip_updates_when_behind_ && worker_.behind() && kinfu_->modelUpdateMaySkip()) {
    kinfu_->skipModelUpdate();
    ++model_updates_skipped_;
  } else {
    kinfu_->updateModel(&last_);
  }
  prev_stamp_ = stamp;
  tracked_ += last_.tracked;
  resets_ += last_.volume_reset;
  shifts_ += last_.shifted;
  if (last_.tracked) ++accepted_guesses_[last_.guess];
  if (!last_.tracked) {
    ++lost_;
    last_failure_ = last_.failure;
    NODELET_WARN_THROTTLE(2.0, "kinfu: frame %.3f s not tracked (%s, %d lost in a row): %s", stamp.toSec(),
                          toString(last_.state), last_.lost_frames, last_.failure.c_str());
  }
  if (last_.volume_reset)
    NODELET_WARN("kinfu: %d frames lost in a row: volume cleared, mapping restarts at the held pose",
                 config_.lost_frames_before_reset);

  publishPose(last_.T_world_camera, depth_msg->header);
  if (last_.model_updated) publishSurface(depth_msg->header);  // a skipped update has no new surface
  last_frame_age_ms_ = (ros::Time::now() - stamp).toSec() * 1000.0;
  if (last_.shifted || last_.volume_reset) {
    world_cells_ = kinfu_->world().occupiedCells();  // the world changes only here: count it once, not per update
    publishWorld(stamp);
  }
  diagnostics_->update();
}

void KinfuNodelet::publishPose(const Eigen::Isometry3d& T_map_camera, const std_msgs::Header& header) {
  if (publish_tf_) {
    Eigen::Isometry3d T_anchor_camera = Eigen::Isometry3d::Identity();
    if (anchor_frame_ == camera_frame_ || lookup(anchor_frame_, camera_frame_, header.stamp, &T_anchor_camera)) {
      geometry_msgs::TransformStamped t;
      t.header.stamp = header.stamp;
      t.header.frame_id = map_frame_;
      t.child_frame_id = anchor_frame_;
      t.transform = toTransformMsg(T_map_camera * T_anchor_camera.inverse());
      tf_broadcaster_.sendTransform(t);
    } else {
      ++missing_tf_;
      NODELET_WARN_THROTTLE(5.0, "kinfu: no tf %s -> %s at %.3f s: %s -> %s not published for this frame",
                            anchor_frame_.c_str(), camera_frame_.c_str(), header.stamp.toSec(), map_frame_.c_str(),
                            anchor_frame_.c_str());
    }
  }
  auto pose = boost::make_shared<geometry_msgs::PoseStamped>();
  pose->header.stamp = header.stamp;
  pose->header.frame_id = map_frame_;
  pose->pose = toPoseMsg(T_map_camera);
  pub_pose_.publish(pose);

  auto odom = boost::make_shared<nav_msgs::Odometry>();
  odom->header = pose->header;
  odom->child_frame_id = camera_frame_;
  odom->pose.pose = pose->pose;
  // Pose covariance from ICP's information (the first frame defines the map: only the floor); -1 in
  // covariance[0] (unknown, REP-145's convention) on lost frames, whose pose is only held. The twist is the
  // step from the previous published pose, known only when both ends were tracked.
  const Matrix6d pose_cov = odometryPoseCovariance(last_.icp.covariance, odom_covariance_);
  const double dt = prev_twist_stamp_.isZero() ? 0.0 : (header.stamp - prev_twist_stamp_).toSec();
  if (last_.tracked) std::copy(pose_cov.data(), pose_cov.data() + 36, odom->pose.covariance.begin());
  else odom->pose.covariance[0] = -1.0;
  if (dt > 1e-6 && last_.tracked && prev_tracked_) {
    const CameraTwist twist = cameraTwist(T_map_camera_prev_, prev_pose_cov_, T_map_camera, pose_cov, dt);
    odom->twist.twist.linear = toVector3Msg(twist.linear);
    odom->twist.twist.angular = toVector3Msg(twist.angular);
    std::copy(twist.covariance.data(), twist.covariance.data() + 36, odom->twist.covariance.begin());
  } else {
    odom->twist.covariance[0] = -1.0;
  }
  pub_odom_.publish(odom);
  T_map_camera_prev_ = T_map_camera;
  prev_pose_cov_ = pose_cov;
  prev_tracked_ = last_.tracked;
  prev_twist_stamp_ = header.stamp;
}

void KinfuNodelet::publishSurface(const std_msgs::Header& header) {
  if (pub_surface_.getNumSubscribers() == 0) return;
  const SurfaceLevel& model = kinfu_->model().levels[0];
  sensor_msgs::PointCloud2Ptr cloud = surfaceCloud(model.vertices, model.normals, surface_stride_);
  cloud->header.stamp = header.stamp;
  cloud->header.frame_id = map_frame_;
  noteZeroCopyPublished(cloud.get(), cloud->header.stamp);
  pub_surface_.publish(cloud);
}

void KinfuNodelet::publishWorld(const ros::Time& stamp) {
  if (pub_world_markers_.getNumSubscribers() == 0 && pub_world_points_.getNumSubscribers() == 0) return;
  const WorldModel& world = kinfu_->world();
  auto markers = boost::make_shared<visualization_msgs::MarkerArray>();
  visualization_msgs::Marker m;
  m.header.stamp = stamp;
  m.header.frame_id = map_frame_;
  m.ns = "world";
  m.type = visualization_msgs::Marker::CUBE_LIST;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = world.resolutionM();
  m.color.r = 0.6f;
  m.color.g = 0.6f;
  m.color.b = 0.9f;
  m.color.a = 1.0f;
  world.forEachOccupied([&m](const Eigen::Vector3f& c, float) {
    geometry_msgs::Point p;
    p.x = c.x();
    p.y = c.y();
    p.z = c.z();
    m.points.push_back(p);
  });
  markers->markers.push_back(m);
  pub_world_markers_.publish(markers);
  sensor_msgs::PointCloud2Ptr cloud = pointCloud(m.points.size(), [&world](const std::function<void(const Eigen::Vector3f&)>& add) {
    world.forEachOccupied([&add](const Eigen::Vector3f& c, float) { add(c); });
  });
  cloud->header = m.header;
  pub_world_points_.publish(cloud);
}

bool KinfuNodelet::resetSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!kinfu_) {
    res.success = true;
    res.message = "mapping had not started; nothing to reset";
    return true;
  }
  kinfu_->reset(kinfu_->pose());
  ++resets_;
  res.success = true;
  res.message = "volume cleared; mapping restarts at the current pose";
  NODELET_INFO("kinfu: %s (service call)", res.message.c_str());
  return true;
}

bool KinfuNodelet::saveWorldSrv(stereo_terrain_mapping::SaveWorld::Request& req,
                                stereo_terrain_mapping::SaveWorld::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string path, why;
  if (!resolveOutputPath(output_dir_, req.filename.empty() ? "world.bt" : req.filename, &path, &why)) {
    res.success = false;
    res.message = "refused: " + why;
    NODELET_WARN("kinfu: save_world %s", res.message.c_str());
    return true;
  }
  if (!kinfu_) {
    res.success = false;
    res.message = "mapping has not started: no world to save";
    return true;
  }
  kinfu_->exportVolumeToWorld();
  res.success = kinfu_->world().saveBinary(path);
  res.path = path;
  world_cells_ = kinfu_->world().occupiedCells();
  res.message = res.success ? "wrote " + std::to_string(world_cells_) + " occupied cells"
                            : "cannot write " + path;
  NODELET_INFO("kinfu: save_world: %s (%s)", res.message.c_str(), path.c_str());
  publishWorld(ros::Time::now());
  return true;
}

void KinfuNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const uint64_t dropped = bad_encoding_ + bad_size_ + bad_info_;
  if (!kinfu_) stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, frames_ ? "not started (see dropped frames and tf)" : "no depth yet");
  else if (last_.state == TrackingState::kLost) stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "tracking lost: " + last_failure_);
  else if (recent_drops_.grewWithin(dropped, steadySeconds()))
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "frames dropped on bad input in the last 10 s");
  else stat.summary(diagnostic_msgs::DiagnosticStatus::OK, toString(last_.state));
  stat.add("state", kinfu_ ? toString(last_.state) : "not started");
  stat.add("frames", frames_);
  stat.add("tracked", tracked_);
  stat.add("not tracked", lost_);
  stat.add("lost in a row", last_.lost_frames);
  stat.add("volume resets", resets_);
  stat.add("volume shifts", shifts_);
  stat.add("reinitialised (camera_info changed)", reinit_);
  stat.add("map levelled by the IMU", map_levelled_ ? "yes" : "no");
  stat.add("levelled from", level_source_);
  stat.add("frames waiting for the levelling", frames_waiting_for_level_);
  stat.add("levelling roll, pitch (deg)", std::to_string(level_roll_deg_) + ", " + std::to_string(level_pitch_deg_));
  stat.add("time jumps", time_jumps_);
  stat.add("dropped: encoding", bad_encoding_);
  stat.add("dropped: size mismatch", bad_size_);
  stat.add("dropped: camera_info", bad_info_);
  stat.add("missing tf", missing_tf_);
  stat.add("zero-copy depth frames", zero_copy_frames_);
  stat.add("frames with an IMU prior", imu_prior_frames_);
  stat.add("frames with an odom prior", odom_prior_frames_);
  stat.add("depth noise k (sigma_z = k z^2, 1/m)", kinfu_ ? kinfu_->config().depth_noise_k : config_.depth_noise_k);
  stat.add("icp pixels on the model", last_.icp.overlap);
  for (const auto& g : accepted_guesses_) stat.add("tracked from guess: " + g.first, g.second);
  addHandOverDiagnostics(worker_.stats(), worker_.errors(), stat);
  stat.add("callback errors", callback_errors_.load());
  stat.add("frame age at its pose (ms, ROS time)", last_frame_age_ms_);
  stat.add("model updates skipped (behind)", model_updates_skipped_);
  stat.add("last failure", last_failure_);
  stat.add("icp inliers", last_.icp.inliers);
  stat.add("icp iterations", last_.icp.iterations);
  stat.add("bricks", kinfu_ ? kinfu_->volume().allocatedBricks() : 0);
  stat.add("world cells", world_cells_);
  stat.add("preprocess ms", last_.timings.preprocess_ms);
  stat.add("icp ms", last_.timings.icp_ms);
  stat.add("integrate ms", last_.timings.integrate_ms);
  stat.add("raycast ms", last_.timings.raycast_ms);
  stat.add("last frame ms", last_.timings.total_ms);
}

}  // namespace stm

PLUGINLIB_EXPORT_CLASS(stm::KinfuNodelet, nodelet::Nodelet)
