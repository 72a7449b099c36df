// The mapping nodelet's outputs: the pose (tf, mapping/pose, mapping/odometry with its covariances), the
// surface and world model, the services and the diagnostics. Declared in kinfu_nodelet.h.
#include <algorithm>

#include "kinfu_nodelet.h"

namespace stm {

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
  // surface_stride counts full-resolution pixels: a model ray cast at level L is already 2^L coarser.
  const int stride = std::max(1, surface_stride_ >> kinfu_->config().raycast_level);
  sensor_msgs::PointCloud2Ptr cloud = surfaceCloud(model.vertices, model.normals, stride);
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
  stat.add("levelling window (s)", level_window_s_);
  stat.add("map restarts to re-level", relevels_);
  stat.add("frames waiting for the levelling", frames_waiting_for_level_);
  stat.add("levelling roll, pitch (deg)", std::to_string(level_roll_deg_) + ", " + std::to_string(level_pitch_deg_));
  stat.add("time jumps", time_jumps_);
  stat.add("repeated or out-of-order stamps dropped", stale_stamps_);
  stat.add("dropped: encoding", bad_encoding_);
  stat.add("dropped: size mismatch", bad_size_);
  stat.add("dropped: camera_info", bad_info_);
  stat.add("missing tf", missing_tf_);
  if (kZeroCopyAudit) stat.add("zero-copy depth frames", zero_copy_frames_);
  stat.add("frames with an IMU prior", imu_prior_frames_);
  stat.add("frames with an odom prior", odom_prior_frames_);
  stat.add("depth noise k (sigma_z = k z^2, 1/m)", kinfu_ ? kinfu_->config().depth_noise_k : config_.depth_noise_k);
  stat.add("icp pixels on the model", last_.icp.overlap);
  for (const auto& g : accepted_guesses_) stat.add("tracked from guess: " + g.first, g.second);
  addHandOverDiagnostics(worker_.stats(), worker_.errors(), stat);
  stat.add("callback errors", callback_errors_.load());
  stat.add("frame age at its pose (ms, ROS time)", last_frame_age_ms_);
  const ModelUpdatePolicyStats skips = update_policy_.stats();
  stat.add("model updates skipped (behind)", model_updates_skipped_);
  stat.add("model update skips allowed in a row now (overload level)", skips.level);
  stat.add("camera frames missed (gaps between frames taken)", skips.missed);
  stat.add("share of camera frames taken (last 2 s)", take_share_.share());
  stat.add("last failure", last_failure_);
  stat.add("icp inliers", last_.icp.inliers);
  stat.add("icp iterations", last_.icp.iterations);
  stat.add("icp iterations (coarse, mid, fine)", std::to_string(last_.icp.level_iterations[2]) + ", " +
                                                     std::to_string(last_.icp.level_iterations[1]) + ", " +
                                                     std::to_string(last_.icp.level_iterations[0]));
  stat.add("bricks", kinfu_ ? kinfu_->volume().allocatedBricks() : 0);
  stat.add("world cells", world_cells_);
  stat.add("world model MB (at the last shift)", world_mb_);
  stat.add("volume MB", kinfu_ ? kinfu_->volume().memoryBytes() / 1e6 : 0.0);
  stat.add("preprocess ms", last_.timings.preprocess_ms);
  stat.add("icp ms", last_.timings.icp_ms);
  stat.add("integrate ms", last_.timings.integrate_ms);
  stat.add("raycast ms", last_.timings.raycast_ms);
  stat.add("last frame ms", last_.timings.total_ms);
}

}  // namespace stm
