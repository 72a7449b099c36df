// stereo_terrain_mapping/kinfu: depth frames to the camera pose in map and the fused surface, through the
// ROS-free KinfuLargeScale. Thin: converts messages, reads parameters, looks up tf, calls the core.
//
// Frames (REP-105). The map frame is the robot's frame at the first frame: odom if tf has it, else
// base_link (Eq. 3 of the paper: the camera's initial pose in the robot frame starts the chain). The
// estimate goes out as map->odom (or map->base_link), so that tf's chain to the camera agrees with it.
// With base_frame empty (a bare depth camera) map is the first camera frame and map->camera is published.
#include "kinfu_nodelet.h"

#include "stereo_terrain_mapping/core/common/stamp_order.h"
#include "stereo_terrain_mapping/ros/image_layout.h"

#include <pluginlib/class_list_macros.hpp>

namespace stm {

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
  double relevel_window_s = 2.0;
  pnh.param("relevel_window", relevel_window_s, relevel_window_s);
  if (!(relevel_window_s >= 0.0) || relevel_window_s > 10.0) {
    NODELET_WARN("kinfu: ~relevel_window %.2f s must be in [0, 10] (0 = off): 2 s", relevel_window_s);
    relevel_window_s = 2.0;
  }
  relevel_ = RelevelPolicy(relevel_window_s);
  // The accelerometer kept: the re-levelling's window and a little more.
  attitude_ = ImuAttitudeBuffer(std::max(2.0, relevel_window_s + 0.5));
  // Under overload a tracked frame may skip integration and the ray cast (FusionConfig::
  // max_skipped_model_updates in a row) when a newer frame already waits or camera frames were missed
  // (core/fusion/model_update_policy.h): tracking keeps every frame it can.
  pnh.param("skip_model_updates_when_behind", skip_updates_when_behind_, true);
  ModelUpdatePolicyConfig update_policy;
  pnh.param("skip_calm_s", update_policy.calm_s, update_policy.calm_s);
  pnh.param("skip_max_model_age_periods", update_policy.max_model_age_periods, update_policy.max_model_age_periods);
  // Updates skipped in a row even when keeping up (ModelUpdatePolicyConfig::min_level): 1 halves the
  // mapping's model updates, for a computer that is always short of CPU.
  pnh.param("skip_min_level", update_policy.min_level, update_policy.min_level);
  if (!(update_policy.calm_s > 0.0) || !(update_policy.max_model_age_periods >= 1.0) || update_policy.min_level < 0) {
    NODELET_WARN("kinfu: ~skip_calm_s must be > 0, ~skip_max_model_age_periods >= 1 and ~skip_min_level >= 0: "
                 "%.1f s, %.1f and %d", ModelUpdatePolicyConfig().calm_s, ModelUpdatePolicyConfig().max_model_age_periods,
                 ModelUpdatePolicyConfig().min_level);
    update_policy = ModelUpdatePolicyConfig();
  }
  update_policy_.setConfig(update_policy);

  tf_buffer_ = std::make_unique<tf2_ros::Buffer>(ros::Duration(30.0));
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);

  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<stereo_terrain_mapping::KinfuConfig>>(pnh);
  reconfigure_->setCallback([this](stereo_terrain_mapping::KinfuConfig& c, uint32_t level) { reconfigureCb(c, level); });
  // The first map's volume, built ahead on a thread of its own while the first images come: its bricks are
  // most of a map's warm-up (KinfuLargeScale::warmUp), and the first frame's time is the gap to the second.
  FusionConfig volume_config;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    volume_config = config_;
  }
  volume_preparer_ = std::thread([this, volume_config] {
    std::unique_ptr<TsdfVolume> volume = KinfuLargeScale::prepareVolume(volume_config);
    std::lock_guard<std::mutex> lock(prepared_mutex_);
    prepared_volume_ = std::move(volume);
  });

  diagnostics_ = std::make_unique<StageDiagnostics>(nh, pnh, getName(), "mapping", &mutex_);
  diagnostics_->add("mapping", this, &KinfuNodelet::diagnose);

  pub_pose_ = nh.advertise<geometry_msgs::PoseStamped>("mapping/pose", 5);
  pub_odom_ = nh.advertise<nav_msgs::Odometry>("mapping/odometry", 5);
  pub_surface_ = nh.advertise<sensor_msgs::PointCloud2>("mapping/surface", 2);
  pub_ready_at_ = nh.advertise<std_msgs::Time>("mapping/ready_at", 2);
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
  sub_info_.registerCallback(&KinfuNodelet::infoCb, this);
  worker_.start([this](Frame& f) { takeFrame(f.depth, f.info); },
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
  f.icp_mid_stride = c.icp_mid_stride;
  f.icp_vertices_from_raw_depth = c.icp_vertices_from_raw_depth;
  f.icp_balanced_samples = c.icp_balanced_samples;
  f.raycast_level = c.raycast_level;
  f.icp_distance_gate_m = c.icp_distance_gate;
  f.icp_angle_gate_deg = c.icp_angle_gate;
  f.icp_degenerate_ratio = c.icp_degenerate_ratio;
  f.icp_coarse_damping = c.icp_coarse_damping;
  f.icp_coarse_damping_decay = c.icp_coarse_damping_decay;
  f.use_imu_prior = c.use_imu_prior;
  f.use_odom_prior = c.use_odom_prior;
  f.use_constant_velocity = c.use_constant_velocity;
  f.constant_velocity_max_gap_s = c.constant_velocity_max_gap;
  f.cross_check_predictions = c.cross_check_predictions;
  f.cross_check_m = c.cross_check_distance;
  f.cross_check_deg = c.cross_check_angle;
  f.max_speed_mps = c.max_speed;
  f.max_turn_rate_dps = c.max_turn_rate;
  f.max_skipped_model_updates = c.max_skipped_model_updates;
  f.min_valid_fraction = c.min_valid_fraction;
  f.min_inlier_fraction = c.min_inlier_fraction;
  f.min_overlap_fraction = c.min_overlap_fraction;
  f.depth_noise_k = c.depth_noise;
  f.icp_noise_floor_m = c.icp_noise_floor;
  f.icp_agreement_sigmas = c.icp_agreement_sigmas;
  f.integration_noise_sigmas = c.integration_noise_sigmas;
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
  f.world_keep_radius_m = c.world_keep_radius;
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
  const double t = imu->header.stamp.toSec();
  attitude_.noteSample();
  if (!gyro_.add(t, Eigen::Vector3d(imu->angular_velocity.x, imu->angular_velocity.y, imu->angular_velocity.z)))
    NODELET_WARN_THROTTLE(5.0, "kinfu: IMU sample out of order or not finite at %.3f s; skipped", t);
  if (imu_frame_.empty()) imu_frame_ = imu->header.frame_id;
  // The attitude, when the IMU gives one (REP-145: covariance[0] = -1 says it does not): it levels the map.
  const auto& q = imu->orientation;
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (imu->orientation_covariance[0] != -1.0 && std::isfinite(norm) && std::fabs(norm - 1.0) < 0.01)
    attitude_.addOrientation(t, Eigen::Quaterniond(q.w, q.x, q.y, q.z));
  else
    attitude_.addAcceleration(t, Eigen::Vector3d(imu->linear_acceleration.x, imu->linear_acceleration.y,
                                                 imu->linear_acceleration.z));
}

bool KinfuNodelet::levelling(const ros::Time& stamp, double window_s, Eigen::Matrix3d* L, bool* wait) {
  ImuAttitude attitude;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    attitude = attitude_.attitudeAt(stamp.toSec(), window_s);
  }
  *wait = attitude.wait;
  return attitude.ok && levellingFrom(attitude, stamp, L);
}

bool KinfuNodelet::levellingFrom(const ImuAttitude& attitude, const ros::Time& stamp, Eigen::Matrix3d* L) {
  std::string imu_frame;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    imu_frame = imu_frame_;
  }
  Eigen::Isometry3d T_imu_anchor = Eigen::Isometry3d::Identity();
  if (!imu_frame.empty() && imu_frame != anchor_frame_ && !lookup(imu_frame, anchor_frame_, stamp, &T_imu_anchor))
    return false;
  *L = levellingRotation(attitude.R_world_imu * T_imu_anchor.linear());
  level_source_ = attitude.source;
  level_window_s_ = attitude.window_s;
  return true;
}

void KinfuNodelet::relevelIfStill(const ros::Time& stamp) {
  Eigen::Isometry3d T_anchor_camera = Eigen::Isometry3d::Identity();
  const bool head_known = anchor_frame_ == camera_frame_ || lookup(anchor_frame_, camera_frame_, stamp, &T_anchor_camera);
  ImuAttitude over_window;
  {
    std::lock_guard<std::mutex> lock(imu_mutex_);
    over_window = attitude_.attitudeAt(stamp.toSec(), relevel_.window());
  }
  switch (relevel_.check(last_.tracked, kinfu_->pose(), head_known, T_anchor_camera, over_window)) {
    case RelevelPolicy::Action::kNone:
    case RelevelPolicy::Action::kWait:
      return;
    case RelevelPolicy::Action::kMoved:
      NODELET_INFO("kinfu: moving before %.1f s of accelerometer were in: map stays levelled over the first %.2f s",
                   relevel_.window(), level_window_s_);
      return;
    case RelevelPolicy::Action::kRelevel:
      break;
  }
  Eigen::Matrix3d L;
  const double window_s = level_window_s_;
  if (!levellingFrom(over_window, stamp, &L)) return;
  // Within 0.01 deg (half a millimetre across the 3 m volume) the map is as levelled as the window makes
  // it: no restart; diagnostics then name the window, which the start's levelling agrees with.
  const double change_deg = Eigen::AngleAxisd(L * level_L_.transpose()).angle() * 180.0 / M_PI;
  if (change_deg < 0.01) return;
  NODELET_INFO("kinfu: %.2f s of accelerometer while still level map %.2f deg differently from the first %.2f s: "
               "the map restarts, levelled over them", level_window_s_, change_deg, window_s);
  ++relevels_;
  kinfu_.reset();
  start_window_s_ = relevel_.window();
}

bool KinfuNodelet::depthView(const ImageConstPtr& msg, cv::Mat* depth_m) {
  ImageLayout layout;
  std::string why;
  if (!parseImageLayout(*msg, &layout, &why)) {  // 64-bit size checks before any view of the pixels
    NODELET_ERROR_THROTTLE(5.0, "kinfu: depth image: %s; dropping the frame", why.c_str());
    ++bad_size_;
    return false;
  }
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
  // An odom frame tf never heard of is not waited for: on a robot without odometry that wait (tf_timeout)
  // was a third of the first frame at a 4x replay.
  const bool odom_known = !odom_frame_.empty() && tf_buffer_->_frameExists(odom_frame_);
  if (base_frame_.empty()) {
    anchor_frame_ = camera_frame;
  } else if (odom_known && lookup(odom_frame_, camera_frame, stamp, &T_anchor_camera)) {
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
    if (levelling(stamp, start_window_s_, &L, &wait)) {
      T_map_camera0 = Eigen::Isometry3d(L) * T_anchor_camera;
      map_levelled_ = true;
      level_L_ = L;
      const Eigen::Vector2d roll_pitch = levelledRollPitchDeg(L);
      level_roll_deg_ = roll_pitch.x();
      level_pitch_deg_ = roll_pitch.y();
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
  std::unique_ptr<TsdfVolume> prepared;  // null while the preparer still runs: the map builds its own
  {
    std::lock_guard<std::mutex> lock(prepared_mutex_);
    prepared = std::move(prepared_volume_);
  }
  kinfu_ = std::make_unique<KinfuLargeScale>(config_, camera, T_map_camera0, std::move(prepared));
  // Levelled from less accelerometer than the re-levelling's window (the IMU started with the camera): the
  // map restarts levelled over the full window once it is in, if the robot stood still so far. Once: not
  // again after that restart.
  relevel_.start(map_levelled_ && start_window_s_ < 0.0 ? level_window_s_ : 0.0, T_map_camera0, T_anchor_camera);
  update_policy_.reset();  // a new map: no model to skip against, and the load is measured again
  frames_since_start_ = 0;
  start_window_s_ = -1.0;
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
  // The gyro's rotation since the previous frame, in the camera frame, with the IMU-to-camera transform from
  // tf at both stamps (it changes as the PTU moves): the rotation and where it carries the camera's centre.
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
      setGyroMotion(cameraMotionFromGyro(T_ic_prev, dR_imu, T_ic_now), &prior);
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

void KinfuNodelet::infoCb(const CameraInfoConstPtr& info) {
  std::lock_guard<std::mutex> lock(period_mutex_);
  const double dt = (info->header.stamp - last_info_stamp_).toSec();
  if (!last_info_stamp_.isZero() && dt > 0.0 && dt < 1.0) camera_period_s_.add(dt);
  last_info_stamp_ = info->header.stamp;
  const ros::WallTime now = ros::WallTime::now();
  const double wall_dt = (now - last_info_wall_).toSec();
  if (!last_info_wall_.isZero() && wall_dt > 0.0 && wall_dt < 1.0) camera_wall_period_s_.add(wall_dt);
  last_info_wall_ = now;
}

double KinfuNodelet::cameraPeriod() {
  std::lock_guard<std::mutex> lock(period_mutex_);
  return camera_period_s_.median();
}

bool KinfuNodelet::mappingShortOfTime() {
  // Stereo is paced (mapping/ready_at) only when the mapping cannot keep up even skipping the updates the
  // policy lets it: its time per frame over one update and `level` skips longer than the camera's wall-clock
  // period. Paced, stereo starts each pair when the mapping is expected free and the two run one after the
  // other, which pays only when the mapping cannot take every frame anyway. With the policy but pacing by
  // the share of frames taken alone, on the 2-core EPYC VM at rate 2.0 (stairs, 150 frames) stereo lost
  // 55-59 of the 150 pairs and the mapping took 88-91 frames; with pacing off, 139-145.
  double wall_period_s = 0.0;
  {
    std::lock_guard<std::mutex> lock(period_mutex_);
    wall_period_s = camera_wall_period_s_.median();
  }
  if (full_frame_ms_.empty() || !(wall_period_s > 0.0)) return true;  // nothing to judge by: as before
  const int level = update_policy_.stats().level;
  double cycle_ms = full_frame_ms_.median();
  if (level > 0 && !tracked_only_ms_.empty()) cycle_ms = (cycle_ms + level * tracked_only_ms_.median()) / (level + 1);
  return cycle_ms > 1000.0 * wall_period_s;
}

void KinfuNodelet::takeFrame(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info) {
  const ros::WallTime t0 = ros::WallTime::now();
  const double period = cameraPeriod(), stamp_s = depth_msg->header.stamp.toSec();
  bool overloaded;
  {
    std::lock_guard<std::mutex> lock(mutex_);  // the diagnostics read the share
    overloaded = take_share_.addTaken(stamp_s, period);
  }
  // This frame will most likely be tracked only when the update policy allows another skip: announce the
  // next take after that much work.
  const bool expect_skip = skip_updates_when_behind_ && update_policy_.expectSkipNext(period) && !tracked_only_ms_.empty();
  const RunningMedian& expected = expect_skip ? tracked_only_ms_ : full_frame_ms_;
  const bool pace = !expected.empty() && overloaded && mappingShortOfTime();
  if ((pace || pacing_announced_) && pub_ready_at_.getNumSubscribers() > 0) {
    // Paced, stereo awaits the answer to each pair it hands over: when pacing ends, one zero time says
    // so, rather than silence that holds each of its starts for its ~max wait until the pacing times out.
    auto ready = boost::make_shared<std_msgs::Time>();
    if (pace) {
      const ros::WallTime at = t0 + ros::WallDuration(expected.median() / 1000.0);
      ready->data = ros::Time(at.sec, at.nsec);
    }
    pub_ready_at_.publish(ready);
    pacing_announced_ = pace;
  }
  const uint64_t skipped_before = model_updates_skipped_;
  processFrame(depth_msg, info, period);
  const double ms = (ros::WallTime::now() - t0).toSec() * 1000.0;
  // A map's first frames carry its warm-up (the volume's first bricks, first-touch page faults): 154 and
  // 68 ms for the first two on the 2-core EPYC VM at 4x, 25-50 ms after. Announced from them, the next take
  // held stereo back 130 ms at the start of that replay: a gap of a second of walking, and tracking slid 6 cm.
  constexpr int kWarmUpFrames = 3;
  if (frames_since_start_ <= kWarmUpFrames) return;
  if (model_updates_skipped_ > skipped_before) tracked_only_ms_.add(ms);
  else if (last_.model_updated) full_frame_ms_.add(ms);
}

void KinfuNodelet::processFrame(const ImageConstPtr& depth_msg, const CameraInfoConstPtr& info, double period_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++frames_;
  if (wasPublishedInThisProcess(depth_msg.get(), depth_msg->header.stamp)) ++zero_copy_frames_;
  const ros::Time stamp = depth_msg->header.stamp;

  PinholeCamera camera;
  std::string why;
  sensor_msgs::CameraInfo image_info;  // binning and ROI folded in: the depth image's own calibration
  if (!imageCameraInfo(*info, &image_info, &why) || !pinholeFromInfo(image_info, &camera, &why)) {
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

  const StampOrder order = classifyStamp(last_stamp_.toSec(), stamp.toSec());
  if (order == StampOrder::kRepeated || order == StampOrder::kOutOfOrder) {
    // Processed already, or older than what was: the map keeps going (a repeat used to restart it).
    ++stale_stamps_;
    NODELET_WARN_THROTTLE(5.0, "kinfu: depth frame %s (%.3f s after %.3f s): dropped", toString(order),
                          stamp.toSec(), last_stamp_.toSec());
    return;
  }
  if (kinfu_ && order == StampOrder::kWentBack) {
    NODELET_WARN("kinfu: time went backwards (%.3f s after %.3f s; a looped bag?): the map restarts",
                 stamp.toSec(), last_stamp_.toSec());
    ++time_jumps_;
    kinfu_.reset();
    std::lock_guard<std::mutex> imu_lock(imu_mutex_);
    gyro_.clear();
    attitude_.clear();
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
  if (kinfu_ && relevel_.pending()) relevelIfStill(stamp);
  const bool starting = !kinfu_;
  if (starting && !start(camera, depth_msg->header.frame_id, stamp)) return;
  ++frames_since_start_;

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
  // What must run every frame has run; the model update may wait while the pipeline is behind the camera
  // (a newer frame waits, or camera frames were missed), within the policy's bound on the model's age.
  ModelUpdatePolicyConfig policy = update_policy_.config();
  policy.max_skips_in_row = skip_updates_when_behind_ ? config_.max_skipped_model_updates : 0;
  update_policy_.setConfig(policy);
  if (update_policy_.skip(stamp.toSec(), period_s, worker_.behind(), kinfu_->modelUpdateMaySkip())) {
    kinfu_->skipModelUpdate();
    ++model_updates_skipped_;
  } else {
    kinfu_->updateModel(&last_);
    if (last_.model_updated) update_policy_.modelUpdated(stamp.toSec());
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
    world_mb_ = kinfu_->world().memoryBytes() / 1e6;
    publishWorld(stamp);
  }
}

}  // namespace stm

PLUGINLIB_EXPORT_CLASS(stm::KinfuNodelet, nodelet::Nodelet)
