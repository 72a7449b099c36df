// stereo_terrain_mapping/calibration: the robot calibrates its own camera (paper section V-A). Between ~start
// and ~stop it tracks the coloured marker on the front foot in both images and pairs each tracked position
// with the marker's position from tf (~reference_frame <- ~marker_frame, which the leg kinematics publish);
// ~solve runs the ROS-free solver and writes the result where the launch files read it. Thin: message
// conversion, tf, files; tracking and solving live in core/calibration.
//
// The images must be in colour (bgr8, rgb8 or a Bayer pattern, raw: the intrinsics are part of the solve).
// Subscribed only while collecting.
#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "stereo_terrain_mapping/CalibrationConfig.h"
#include "stereo_terrain_mapping/SolveCalibration.h"
#include "stereo_terrain_mapping/core/calibration/calibration_solver.h"
#include "stereo_terrain_mapping/core/calibration/marker_tracker.h"
#include "stereo_terrain_mapping/core/common/output_path.h"
#include "stereo_terrain_mapping/ros/calibration_output.h"
#include "stereo_terrain_mapping/ros/guarded_callback.h"
#include "stereo_terrain_mapping/ros/image_layout.h"
#include "stereo_terrain_mapping/ros/stage_diagnostics.h"
#include "stereo_terrain_mapping/ros/tf_lookup.h"

namespace stm {

using sensor_msgs::ImageConstPtr;

class CalibrationNodelet : public nodelet::Nodelet {
 private:
  using SyncPolicy = message_filters::sync_policies::ExactTime<sensor_msgs::Image, sensor_msgs::Image>;

  void onInit() override;
  void pairCb(const ImageConstPtr& left, const ImageConstPtr& right);  // guarded: pairCbUnguarded's exceptions are counted
  void pairCbUnguarded(const ImageConstPtr& left, const ImageConstPtr& right);
  bool startSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  bool stopSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  bool solveSrv(stereo_terrain_mapping::SolveCalibration::Request& req,
                stereo_terrain_mapping::SolveCalibration::Response& res);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void reconfigureCb(stereo_terrain_mapping::CalibrationConfig& c, uint32_t level);
  // A bgr8 view (or converted copy) of a colour image; null with *why for mono or unknown encodings.
  static cv_bridge::CvImageConstPtr colourView(const ImageConstPtr& msg, std::string* why);

  std::string reference_frame_, marker_frame_, output_dir_;
  double tf_timeout_ = 0.1, min_spacing_m_ = 0.003;
  int max_samples_ = 5000;
  SolverOptions options_;
  HeadCalibration head_;  // the calibration loaded into ~, updated and written by ~solve
  bool have_head_ = false;

  std::mutex mutex_;
  bool collecting_ = false;
  MarkerTracker left_tracker_, right_tracker_;
  std::vector<CalibrationSample> samples_;
  int width_ = 0, height_ = 0;
  // Diagnostics.
  uint64_t pairs_ = 0, lost_left_ = 0, lost_right_ = 0, missing_tf_ = 0, bad_images_ = 0, too_close_ = 0;
  std::string last_problem_, last_result_;

  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::unique_ptr<image_transport::ImageTransport> it_;
  std::unique_ptr<image_transport::SubscriberFilter> sub_left_, sub_right_;  // ~image_transport: raw by default
  std::unique_ptr<message_filters::Synchronizer<SyncPolicy>> sync_;
  ros::ServiceServer srv_start_, srv_stop_, srv_solve_;
  std::unique_ptr<dynamic_reconfigure::Server<stereo_terrain_mapping::CalibrationConfig>> reconfigure_;
  std::unique_ptr<StageDiagnostics> diagnostics_;  // published on a wall-clock timer
  std::atomic<uint64_t> callback_errors_{0};  // exceptions caught in guarded subscriber callbacks
};

void CalibrationNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  pnh.param<std::string>("reference_frame", reference_frame_, "ptu_tilt_link");
  pnh.param<std::string>("marker_frame", marker_frame_, "foot_marker");
  pnh.param<std::string>("output_dir", output_dir_, "/tmp/stereo_terrain_mapping");
  pnh.param("tf_timeout", tf_timeout_, 0.1);
  std::string why;
  have_head_ = headCalibrationFromParams(pnh, &head_, &why);
  if (!have_head_)
    NODELET_WARN("calibration: %s: ~solve will write the camera transforms only, not the whole head calibration",
                 why.c_str());

  tf_buffer_ = std::make_unique<tf2_ros::Buffer>(ros::Duration(30.0));
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  sub_left_ = std::make_unique<image_transport::SubscriberFilter>();
  sub_right_ = std::make_unique<image_transport::SubscriberFilter>();
  sync_ = std::make_unique<message_filters::Synchronizer<SyncPolicy>>(SyncPolicy(10), *sub_left_, *sub_right_);
  sync_->registerCallback(&CalibrationNodelet::pairCb, this);

  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<stereo_terrain_mapping::CalibrationConfig>>(pnh);
  reconfigure_->setCallback([this](stereo_terrain_mapping::CalibrationConfig& c, uint32_t level) { reconfigureCb(c, level); });
  srv_start_ = pnh.advertiseService("start", &CalibrationNodelet::startSrv, this);
  srv_stop_ = pnh.advertiseService("stop", &CalibrationNodelet::stopSrv, this);
  srv_solve_ = pnh.advertiseService("solve", &CalibrationNodelet::solveSrv, this);
  diagnostics_ = std::make_unique<StageDiagnostics>(nh, pnh, getName(), "calibration", &mutex_);
  diagnostics_->add("calibration", this, &CalibrationNodelet::diagnose);
  NODELET_INFO("calibration: ready; ~start collects the marker (%s in %s) from stereo/{left,right}/image_raw",
               marker_frame_.c_str(), reference_frame_.c_str());
}

void CalibrationNodelet::reconfigureCb(stereo_terrain_mapping::CalibrationConfig& c, uint32_t /*level*/) {
  if (c.hue_max < c.hue_min) {
    NODELET_WARN("calibration: hue_max %d below hue_min %d; swapped", c.hue_max, c.hue_min);
    std::swap(c.hue_min, c.hue_max);
  }
  MarkerTrackerConfig tc;
  tc.hue_min = c.hue_min;
  tc.hue_max = c.hue_max;
  tc.saturation_min = c.saturation_min;
  tc.value_min = c.value_min;
  std::lock_guard<std::mutex> lock(mutex_);
  left_tracker_ = MarkerTracker(tc);
  right_tracker_ = MarkerTracker(tc);
  min_spacing_m_ = c.min_sample_spacing;
  max_samples_ = c.max_samples;
  options_.huber_px = c.huber;
}

bool CalibrationNodelet::startSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  samples_.clear();
  pairs_ = lost_left_ = lost_right_ = missing_tf_ = bad_images_ = too_close_ = 0;
  left_tracker_.reset();
  right_tracker_.reset();
  collecting_ = true;
  const image_transport::TransportHints hints("raw", ros::TransportHints(), getPrivateNodeHandle());
  sub_left_->subscribe(*it_, "stereo/left/image_raw", 5, hints);
  sub_right_->subscribe(*it_, "stereo/right/image_raw", 5, hints);
  res.success = true;
  res.message = "collecting: move the marked foot through the camera's view, in depth too";
  NODELET_INFO("calibration: %s", res.message.c_str());
  return true;
}

bool CalibrationNodelet::stopSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  collecting_ = false;
  sub_left_->unsubscribe();
  sub_right_->unsubscribe();
  res.success = true;
  res.message = std::to_string(samples_.size()) + " samples";
  return true;
}

cv_bridge::CvImageConstPtr CalibrationNodelet::colourView(const ImageConstPtr& msg, std::string* why) {
  namespace enc = sensor_msgs::image_encodings;
  const std::string& e = msg->encoding;
  if (e != enc::BGR8 && e != enc::RGB8 && !enc::isBayer(e)) {
    *why = "the marker tracker needs colour images (bgr8, rgb8 or Bayer), got '" + e + "'";
    return nullptr;
  }
  ImageLayout layout;
  if (!parseImageLayout(*msg, &layout, why)) return nullptr;  // 64-bit size checks before any view
  try {
    // bgr8 is viewed in place; rgb8 and Bayer are converted (a copy, needed for the colour).
    return cv_bridge::toCvShare(msg, enc::BGR8);
  } catch (const cv_bridge::Exception& ex) {
    *why = std::string("cannot read the image: ") + ex.what();
    return nullptr;
  }
}

void CalibrationNodelet::pairCb(const ImageConstPtr& left, const ImageConstPtr& right) {
  runGuarded("calibration: image pair", &callback_errors_, [&] { pairCbUnguarded(left, right); });
}

void CalibrationNodelet::pairCbUnguarded(const ImageConstPtr& left, const ImageConstPtr& right) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!collecting_) return;
  ++pairs_;
  std::string why;
  const auto l = colourView(left, &why);
  const auto r = l ? colourView(right, &why) : nullptr;
  if (!l || !r || l->image.size() != r->image.size()) {
    ++bad_images_;
    last_problem_ = why.empty() ? "left and right images differ in size" : why;
    NODELET_ERROR_THROTTLE(5.0, "calibration: %s; pair dropped", last_problem_.c_str());
    return;
  }
  width_ = l->image.cols;
  height_ = l->image.rows;
  const MarkerObservation ol = left_tracker_.track(l->image);
  const MarkerObservation orr = right_tracker_.track(r->image);
  if (!ol.found || !orr.found) {
    lost_left_ += ol.found ? 0 : 1;
    lost_right_ += orr.found ? 0 : 1;
    NODELET_WARN_THROTTLE(5.0, "calibration: marker not seen in the %s image", !ol.found ? "left" : "right");
    return;
  }
  Eigen::Isometry3d T;
  if (!lookupTransformWall(*tf_buffer_, reference_frame_, marker_frame_, left->header.stamp, tf_timeout_, &T, &why)) {
    ++missing_tf_;
    last_problem_ = "no tf " + reference_frame_ + " <- " + marker_frame_ + ": " + why;
    NODELET_WARN_THROTTLE(5.0, "calibration: %s; sample dropped", last_problem_.c_str());
    return;
  }
  CalibrationSample s;
  s.uv_left = ol.centre;
  s.uv_right = orr.centre;
  s.p_ref = T.translation();
  // A foot standing still adds weight to one point, not information.
  if (!samples_.empty() && (samples_.back().p_ref - s.p_ref).norm() < min_spacing_m_) {
    ++too_close_;
    return;
  }
  if (static_cast<int>(samples_.size()) >= max_samples_) {
    NODELET_WARN_THROTTLE(10.0, "calibration: %d samples, the maximum: call ~solve", max_samples_);
    return;
  }
  samples_.push_back(s);
}

bool CalibrationNodelet::solveSrv(stereo_terrain_mapping::SolveCalibration::Request& req,
                                  stereo_terrain_mapping::SolveCalibration::Response& res) {
  std::vector<CalibrationSample> samples;
  int width, height;
  SolverOptions options;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    samples = samples_;
    options = options_;
    width = width_;
    height = height_;
  }
  res.samples = static_cast<int>(samples.size());
  const StereoSolution sol = solveStereo(samples, CameraModel(), CameraModel(), false, options);
  res.rms_left_px = sol.left.rms_px;
  res.rms_right_px = sol.right.rms_px;
  res.iterations = std::max(sol.left.iterations, sol.right.iterations);
  if (!sol.ok()) {
    res.success = false;
    res.message = !sol.left.ok ? "left camera: " + sol.left.error : "right camera: " + sol.right.error;
    NODELET_ERROR("calibration: not solved: %s", res.message.c_str());
    std::lock_guard<std::mutex> lock(mutex_);
    last_result_ = res.message;
    return true;
  }
  HeadCalibration cal = head_;
  applyStereoSolution(sol.left.model, sol.right.model, reference_frame_, &cal);
  for (const StaticTransform& t : cal.transforms) {
    if (t.child != "camera_link") continue;
    const Eigen::Quaterniond q(t.T_parent_child.linear());
    res.camera_link.position.x = t.T_parent_child.translation().x();
    res.camera_link.position.y = t.T_parent_child.translation().y();
    res.camera_link.position.z = t.T_parent_child.translation().z();
    res.camera_link.orientation.x = q.x();
    res.camera_link.orientation.y = q.y();
    res.camera_link.orientation.z = q.z();
    res.camera_link.orientation.w = q.w();
  }
  res.position_sigma_m = {sol.left.stddev[0], sol.left.stddev[1], sol.left.stddev[2]};
  res.rotation_sigma_rad = {sol.left.stddev[3], sol.left.stddev[4], sol.left.stddev[5]};
  res.success = true;
  char msg[256];
  std::snprintf(msg, sizeof(msg), "%d samples: rms %.3f / %.3f px (left / right), position 1-sigma %.2f mm",
                res.samples, res.rms_left_px, res.rms_right_px,
                1e3 * std::sqrt(res.position_sigma_m[0] * res.position_sigma_m[0] +
                                res.position_sigma_m[1] * res.position_sigma_m[1] +
                                res.position_sigma_m[2] * res.position_sigma_m[2]));
  res.message = msg;
  if (req.write_files) {
    try {
      // Every file through the one output_dir check the other stages use (created if needed, inside it).
      std::map<std::string, std::string> path;
      for (const char* name : {"calibration.yaml", "left.yaml", "right.yaml", "stereo_model.yaml", "samples.txt"}) {
        std::string why;
        if (!resolveOutputPath(output_dir_, name, &path[name], &why))
          throw std::runtime_error("~output_dir " + output_dir_ + ": " + why);
      }
      saveCalibrationYaml(path["calibration.yaml"], cal, "written by stereo_terrain_mapping/calibration: " + res.message);
      std::string warning;
      saveCameraInfoYamls(path["left.yaml"], path["right.yaml"], sol.left.model, sol.right.model, width, height, &warning);
      if (!warning.empty()) NODELET_WARN("calibration: %s", warning.c_str());
      saveSolutionYaml(path["stereo_model.yaml"], sol, reference_frame_);
      writeSamplesFile(path["samples.txt"], samples);
      res.files = {path["calibration.yaml"], path["left.yaml"], path["right.yaml"], path["stereo_model.yaml"],
                   path["samples.txt"]};
      if (!have_head_) res.message += "; calibration.yaml holds the camera transforms only (no ~static_transforms given)";
    } catch (const std::exception& e) {
      res.success = false;
      res.message = std::string("solved, but ") + e.what();
    }
  }
  NODELET_INFO("calibration: %s", res.message.c_str());
  std::lock_guard<std::mutex> lock(mutex_);
  last_result_ = res.message;
  return true;
}

void CalibrationNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  if (bad_images_ > 0 && samples_.empty())
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::ERROR, "%s", last_problem_.c_str());
  else if (collecting_)
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "collecting: %zu samples", samples_.size());
  else
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "idle, %zu samples", samples_.size());
  stat.add("collecting", collecting_);
  stat.add("samples", samples_.size());
  stat.add("pairs", pairs_);
  stat.add("callback errors", callback_errors_.load());
  stat.add("marker lost left", lost_left_);
  stat.add("marker lost right", lost_right_);
  stat.add("missing tf", missing_tf_);
  stat.add("bad images", bad_images_);
  stat.add("too close to the previous", too_close_);
  if (!last_problem_.empty()) stat.add("last problem", last_problem_);
  if (!last_result_.empty()) stat.add("last solve", last_result_);
}

}  // namespace stm

PLUGINLIB_EXPORT_CLASS(stm::CalibrationNodelet, nodelet::Nodelet)
