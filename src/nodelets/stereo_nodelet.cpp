// stereo_terrain_mapping/stereo: a (raw or rectified) stereo pair to disparity, depth and points.
// Thin: converts messages, reads parameters and calls the core StereoPipeline. Subscribes only while
// someone listens; publishes shared pointers whose buffers the core wrote into (no copy on the way out).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/image_transport.h>
#include <image_transport/subscriber_filter.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <boost/make_shared.hpp>
#include <nodelet/nodelet.h>
#include <opencv2/core/utility.hpp>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Time.h>
#include <stereo_msgs/DisparityImage.h>

#include "stereo_terrain_mapping/StereoConfig.h"
#include "stereo_terrain_mapping/core/common/downstream_pacer.h"
#include "stereo_terrain_mapping/core/common/latest_worker.h"
#include "stereo_terrain_mapping/core/common/stamp_order.h"
#include "stereo_terrain_mapping/core/common/recent_change.h"
#include "stereo_terrain_mapping/core/common/steady_clock.h"
#include "stereo_terrain_mapping/core/fusion/depth_pyramid.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/hand_over_diagnostics.h"
#include "stereo_terrain_mapping/ros/image_layout.h"
#include "stereo_terrain_mapping/ros/image_views.h"
#include "stereo_terrain_mapping/ros/point_clouds.h"
#include "stereo_terrain_mapping/ros/stage_diagnostics.h"
#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

namespace stm {

namespace enc = sensor_msgs::image_encodings;
using sensor_msgs::CameraInfo;
using sensor_msgs::CameraInfoConstPtr;
using sensor_msgs::Image;
using sensor_msgs::ImageConstPtr;

class StereoNodelet : public nodelet::Nodelet {
 public:
  ~StereoNodelet() override {
    if (pacer_) pacer_->close();
    worker_.stop();
  }

 private:
  // A synchronised pair with its camera_info, as the synchroniser hands it over.
  struct Pair {
    ImageConstPtr l_img, r_img;
    CameraInfoConstPtr l_info, r_info;
  };

  using ExactPolicy = message_filters::sync_policies::ExactTime<Image, CameraInfo, Image, CameraInfo>;
  using ApproxPolicy = message_filters::sync_policies::ApproximateTime<Image, CameraInfo, Image, CameraInfo>;

  void onInit() override;
  void connectCb();
  // Hands the pair to the worker (latest wins: a pair still waiting when a newer one comes is dropped).
  void pairCb(const ImageConstPtr& l_img, const CameraInfoConstPtr& l_info, const ImageConstPtr& r_img,
              const CameraInfoConstPtr& r_info);
  void processPair(const ImageConstPtr& l_img, const CameraInfoConstPtr& l_info, const ImageConstPtr& r_img,
                   const CameraInfoConstPtr& r_info);
  void reconfigureCb(stereo_terrain_mapping::StereoConfig& config, uint32_t level);
  bool viewMono8(const ImageConstPtr& msg, const char* side, cv_bridge::CvImageConstPtr* out);
  void checkSync(const ros::TimerEvent&);
  void mappingReadyCb(const std_msgs::TimeConstPtr& msg);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void dropFrame(std::atomic<uint64_t>& counter) { ++counter; }

  std::unique_ptr<image_transport::ImageTransport> it_;
  image_transport::SubscriberFilter sub_l_image_, sub_r_image_;
  message_filters::Subscriber<CameraInfo> sub_l_info_, sub_r_info_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_sync_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_sync_;
  ros::Publisher pub_disparity_, pub_depth_, pub_points_;
  std::mutex connect_mutex_;
  bool subscribed_ = false;

  std::mutex config_mutex_;  // guards pipeline_ configuration against the reconfigure thread
  std::unique_ptr<dynamic_reconfigure::Server<stereo_terrain_mapping::StereoConfig>> reconfigure_;
  StereoPipeline pipeline_;
  StereoRectifier rectifier_;
  bool approximate_sync_ = false;
  double max_sync_interval_ = 0.005;
  int queue_size_ = 5;
  ros::Time last_stamp_;

  std::unique_ptr<StageDiagnostics> diagnostics_;  // published on a wall-clock timer
  ros::Timer sync_timer_;
  std::atomic<uint64_t> frames_{0}, left_seen_{0}, right_seen_{0};
  std::atomic<uint64_t> bad_encoding_{0}, bad_size_{0}, bad_info_{0}, time_jumps_{0}, stale_stamps_{0}, unsynced_{0};
  uint64_t pairs_at_last_check_ = 0, left_at_last_check_ = 0;
  double last_ms_ = 0.0;

  RecentChange recent_errors_;  // WARN while bad input came within the last 10 s, not for the node's life

  // ~pace_to_mapping: while the mapping is overloaded, the next pair starts for its next take
  // (mapping/ready_at). Null without pace_to_mapping.
  ros::Subscriber sub_mapping_ready_;
  std::unique_ptr<DownstreamPacer> pacer_;

  // Last member: stopped (joined) first, before anything its work uses is destroyed.
  LatestWorker<Pair> worker_;
};

void StereoNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  pnh.param("queue_size", queue_size_, 5);

  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<stereo_terrain_mapping::StereoConfig>>(pnh);
  reconfigure_->setCallback([this](stereo_terrain_mapping::StereoConfig& c, uint32_t level) { reconfigureCb(c, level); });

  // Under config_mutex_, as processPair: diagnose() reads the rectifier and the pipeline.
  diagnostics_ = std::make_unique<StageDiagnostics>(nh, pnh, getName(), "stereo", &config_mutex_);
  diagnostics_->add("stereo", this, &StereoNodelet::diagnose);
  sync_timer_ = nh.createTimer(ros::Duration(2.0), &StereoNodelet::checkSync, this);

  int worker_nice = 0;
  pnh.param("worker_nice", worker_nice, 0);
  bool pace_to_mapping = false;
  pnh.param("pace_to_mapping", pace_to_mapping, false);
  if (pace_to_mapping) {
    DownstreamPacerConfig pc;
    pnh.param("pace_lead", pc.lead_fraction, 0.0);
    pc.lead_fraction = std::min(1.0, std::max(0.0, pc.lead_fraction));
    pacer_ = std::make_unique<DownstreamPacer>(pc);
    worker_.setBeforeTake([this] {
      // Paced (the mapping is the bottleneck): rather than start on a pair that has aged more than half a
      // camera period, wait (at most a period) for the next: the mapping then idles up to half a period,
      // but the frame it gets is fresh.
      const bool paced = pacer_->waitForStart();
      const double period_ms = pacer_->inputPeriodMs();
      if (paced && period_ms > 0.0)
        worker_.waitFresh(std::chrono::duration<double, std::milli>(0.5 * period_ms),
                          std::chrono::duration<double, std::milli>(period_ms));
    });
    sub_mapping_ready_ = nh.subscribe<std_msgs::Time>("mapping/ready_at", 2, &StereoNodelet::mappingReadyCb, this);
  }
  if (worker_nice != 0) {
    // Threads inherit their creator's niceness, and OpenCV's pool (TBB) starts its workers at the first
    // parallel_for_, on whichever thread calls it. From the niced stereo worker, the pool's worker then ran
    // the mapping's and the terrain's parallel halves at nice 10 as well (ps -L on the 2-core VM), and the
    // mapping slowed whenever stereo had work. Started here, on the manager's thread, they stay at its nice.
    cv::parallel_for_(cv::Range(0, 8 * std::max(1, cv::getNumThreads())), [](const cv::Range&) {});
  }
  worker_.start([this](Pair& p) { processPair(p.l_img, p.l_info, p.r_img, p.r_info); },
                [this](const std::string& what) {
                  NODELET_ERROR_THROTTLE(5.0, "stereo: pair processing failed: %s; the pair is dropped", what.c_str());
                },
                worker_nice);
  auto connect = [this](const ros::SingleSubscriberPublisher&) { connectCb(); };
  std::lock_guard<std::mutex> lock(connect_mutex_);
  pub_disparity_ = nh.advertise<stereo_msgs::DisparityImage>("stereo/disparity", 2, connect, connect);
  pub_depth_ = nh.advertise<Image>("stereo/depth", 2, connect, connect);
  pub_points_ = nh.advertise<sensor_msgs::PointCloud2>("stereo/points", 2, connect, connect);
}

void StereoNodelet::connectCb() {
  std::lock_guard<std::mutex> lock(connect_mutex_);
  const bool wanted = pub_disparity_.getNumSubscribers() + pub_depth_.getNumSubscribers() +
                          pub_points_.getNumSubscribers() > 0;
  if (!wanted && subscribed_) {
    sub_l_image_.unsubscribe();
    sub_l_info_.unsubscribe();
    sub_r_image_.unsubscribe();
    sub_r_info_.unsubscribe();
    subscribed_ = false;
    return;
  }
  if (!wanted || subscribed_) return;
  ros::NodeHandle& nh = getNodeHandle();
  const image_transport::TransportHints hints("raw", ros::TransportHints(), getPrivateNodeHandle());
  sub_l_image_.subscribe(*it_, "stereo/left/image_raw", 2, hints);
  sub_l_info_.subscribe(nh, "stereo/left/camera_info", 2);
  sub_r_image_.subscribe(*it_, "stereo/right/image_raw", 2, hints);
  sub_r_info_.subscribe(nh, "stereo/right/camera_info", 2);
  sub_l_image_.registerCallback(boost::function<void(const ImageConstPtr&)>([this](const ImageConstPtr&) { ++left_seen_; }));
  sub_r_image_.registerCallback(boost::function<void(const ImageConstPtr&)>([this](const ImageConstPtr&) { ++right_seen_; }));
  if (approximate_sync_) {
    approx_sync_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(
        ApproxPolicy(queue_size_), sub_l_image_, sub_l_info_, sub_r_image_, sub_r_info_);
    approx_sync_->setMaxIntervalDuration(ros::Duration(max_sync_interval_));
    approx_sync_->registerCallback(&StereoNodelet::pairCb, this);
  } else {
    exact_sync_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(
        ExactPolicy(queue_size_), sub_l_image_, sub_l_info_, sub_r_image_, sub_r_info_);
    exact_sync_->registerCallback(&StereoNodelet::pairCb, this);
  }
  subscribed_ = true;
}

void StereoNodelet::reconfigureCb(stereo_terrain_mapping::StereoConfig& c, uint32_t) {
  StereoConfig core;
  core.min_disparity = c.min_disparity;
  core.num_disparities = c.num_disparities;
  core.window_size = c.window_size;
  core.prefilter_cap = c.prefilter_cap;
  core.subpixel = c.subpixel == 1 ? SubpixelMethod::kParabola : SubpixelMethod::kEquiangular;
  core.uniqueness_ratio = c.uniqueness_ratio;
  core.left_right_check = c.left_right_check;
  core.left_right_max_diff = c.left_right_max_diff;
  core.temporal_fill = c.temporal_fill;
  core.median_fill = c.median_fill;
  core.speckle_window_size = c.speckle_window_size;
  core.saturation_level = c.saturation_level;
  core.max_saturated_fraction = c.max_saturated_fraction;
  core.texture_threshold = c.texture_threshold;
  core.speckle_range = c.speckle_range;
  core.matcher = c.matcher == 1 ? MatcherType::kSemiGlobal : MatcherType::kSad;
  core.sgm_paths = c.sgm_paths;
  core.sgm_cost = c.sgm_cost == 1 ? SgmCost::kCensus : SgmCost::kEdgeSad;
  core.sgm_window_size = c.sgm_window_size;
  core.census_width = c.census_width;
  core.census_height = c.census_height;
  core.sgm_p1 = c.sgm_p1;
  core.sgm_p1_vertical = c.sgm_p1_vertical;
  core.sgm_p2 = c.sgm_p2;
  core.sgm_p2_edge = c.sgm_p2_edge;
  core.sgm_left_border = c.sgm_left_border;
  core.sgm_border_uniqueness = c.sgm_border_uniqueness;
  core.repair();
  // Repair rather than fail: report the values actually used back to the client.
  c.window_size = core.window_size;
  c.num_disparities = core.num_disparities;
  c.sgm_paths = core.sgm_paths;
  c.sgm_window_size = core.sgm_window_size;
  c.census_width = core.census_width;
  c.census_height = core.census_height;
  c.sgm_p1 = core.sgm_p1;
  c.sgm_p1_vertical = core.sgm_p1_vertical;
  c.sgm_p2 = core.sgm_p2;
  std::lock_guard<std::mutex> lock(config_mutex_);
  pipeline_.setConfig(core);
  approximate_sync_ = c.approximate_sync;
  max_sync_interval_ = c.max_sync_interval;
}

bool StereoNodelet::viewMono8(const ImageConstPtr& msg, const char* side, cv_bridge::CvImageConstPtr* out) {
  const std::string& e = msg->encoding;
  if (e == enc::MONO16 || e == enc::TYPE_16UC1) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: %s image has 16-bit encoding '%s', which the matcher does not take; "
                                "publish mono8 (or bgr8/rgb8, converted here)", side, e.c_str());
    dropFrame(bad_encoding_);
    return false;
  }
  if (e != enc::MONO8 && e != enc::BGR8 && e != enc::RGB8 && e != enc::BGRA8 && e != enc::RGBA8) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: %s image has unsupported encoding '%s' (expected mono8, bgr8 or rgb8)",
                           side, e.c_str());
    dropFrame(bad_encoding_);
    return false;
  }
  ImageLayout layout;
  std::string why;
  if (!parseImageLayout(*msg, &layout, &why)) {  // 64-bit size checks before any view of the pixels
    NODELET_ERROR_THROTTLE(5.0, "stereo: %s image: %s; dropping the pair", side, why.c_str());
    dropFrame(bad_size_);
    return false;
  }
  try {
    *out = cv_bridge::toCvShare(msg, enc::MONO8);  // a view for mono8, a converted copy for colour
  } catch (const cv_bridge::Exception& ex) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: %s image: %s", side, ex.what());
    dropFrame(bad_encoding_);
    return false;
  }
  return true;
}

void StereoNodelet::pairCb(const ImageConstPtr& l_img, const CameraInfoConstPtr& l_info, const ImageConstPtr& r_img,
                           const CameraInfoConstPtr& r_info) {
  ++frames_;  // pairs formed (the sync check counts these); the worker may drop stale ones
  if (pacer_) pacer_->inputArrived();
  worker_.put(Pair{l_img, r_img, l_info, r_info});
}

void StereoNodelet::processPair(const ImageConstPtr& l_img, const CameraInfoConstPtr& l_info_msg,
                                const ImageConstPtr& r_img, const CameraInfoConstPtr& r_info_msg) {
  const ros::WallTime t0 = ros::WallTime::now();
  // The calibration of the images as published: a binned or ROI camera's camera_info describes the full
  // sensor (imageCameraInfo folds binning and ROI in, as image_geometry does).
  CameraInfo l_image_info, r_image_info;
  const CameraInfo* const l_info = &l_image_info;
  const CameraInfo* const r_info = &r_image_info;
  std::string why;
  if (!imageCameraInfo(*l_info_msg, &l_image_info, &why) || !imageCameraInfo(*r_info_msg, &r_image_info, &why)) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: %s; dropping the pair", why.c_str());
    dropFrame(bad_info_);
    return;
  }
  if (l_img->width != r_img->width || l_img->height != r_img->height) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: left image is %ux%u but right is %ux%u; dropping the pair", l_img->width,
                           l_img->height, r_img->width, r_img->height);
    dropFrame(bad_size_);
    return;
  }
  if (!hasIntrinsics(*l_info) || !hasIntrinsics(*r_info)) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: camera_info has an all-zero K or P (the camera is not calibrated); "
                                "dropping the pair");
    dropFrame(bad_info_);
    return;
  }
  if (l_info->width != l_img->width || l_info->height != l_img->height) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: camera_info is for %ux%u but the image is %ux%u; dropping the pair",
                           l_info->width, l_info->height, l_img->width, l_img->height);
    dropFrame(bad_info_);
    return;
  }
  StereoCamera camera;
  if (!stereoCameraFromInfo(*l_info, *r_info, &camera, &why)) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: %s; dropping the pair", why.c_str());
    dropFrame(bad_info_);
    return;
  }
  cv_bridge::CvImageConstPtr left, right;
  if (!viewMono8(l_img, "left", &left) || !viewMono8(r_img, "right", &right)) return;

  std::lock_guard<std::mutex> lock(config_mutex_);
  const StampOrder order = classifyStamp(last_stamp_.toSec(), l_img->header.stamp.toSec());
  if (order == StampOrder::kRepeated || order == StampOrder::kOutOfOrder) {
    NODELET_WARN_THROTTLE(5.0, "stereo: pair %s (%.3f s after %.3f s): dropped", toString(order),
                          l_img->header.stamp.toSec(), last_stamp_.toSec());
    dropFrame(stale_stamps_);
    return;
  }
  if (order == StampOrder::kWentBack) {
    NODELET_WARN_THROTTLE(5.0, "stereo: time went backwards (%.3f s after %.3f s): forgetting the previous frame",
                          l_img->header.stamp.toSec(), last_stamp_.toSec());
    ++time_jumps_;
    pipeline_.reset();
  }
  last_stamp_ = l_img->header.stamp;
  if (!rectifier_.setCalibration(calibrationFromInfo(*l_info), calibrationFromInfo(*r_info), &why)) {
    NODELET_ERROR_THROTTLE(5.0, "stereo: camera_info cannot be used for rectification (%s); dropping the pair",
                           why.c_str());
    dropFrame(bad_info_);
    return;
  }
  cv::Mat left_rect, right_rect;
  rectifier_.rectify(left->image, right->image, left_rect, right_rect);

  // Disparity is computed straight into the message that will be published.
  auto disparity_msg = boost::make_shared<stereo_msgs::DisparityImage>();
  disparity_msg->header = l_img->header;
  disparity_msg->image.header = l_img->header;
  cv::Mat disparity = allocateImageMessage(disparity_msg->image, l_img->height, l_img->width, CV_32FC1, enc::TYPE_32FC1);
  pipeline_.process(left_rect, right_rect, disparity);
  const StereoConfig& cfg = pipeline_.config();
  disparity_msg->f = static_cast<float>(camera.left.fx);
  disparity_msg->T = static_cast<float>(camera.baseline_m);
  disparity_msg->min_disparity = static_cast<float>(cfg.min_disparity);
  disparity_msg->max_disparity = static_cast<float>(cfg.min_disparity + cfg.num_disparities - 1);
  disparity_msg->delta_d = 0.0625f;  // sub-pixel output is continuous; 1/16 px is what downstream may assume
  // The leftmost min + num - 1 columns have no disparity (the search leaves the right image there).
  const uint32_t invalid_left =
      std::min<uint32_t>(l_img->width, static_cast<uint32_t>(std::max(0, cfg.min_disparity + cfg.num_disparities - 1)));
  disparity_msg->valid_window.x_offset = invalid_left;
  disparity_msg->valid_window.y_offset = 0;
  disparity_msg->valid_window.width = l_img->width - invalid_left;
  disparity_msg->valid_window.height = l_img->height;
  // stereo_msgs/DisparityImage (as stereo_image_proc publishes it): d minus the principal points'
  // difference, so that Z = f T / d holds for it too.
  if (camera.doffs_px != 0.0) {
    disparity -= camera.doffs_px;  // NaN stays NaN
    disparity_msg->min_disparity -= static_cast<float>(camera.doffs_px);
    disparity_msg->max_disparity -= static_cast<float>(camera.doffs_px);
  }
  if (pub_disparity_.getNumSubscribers() > 0) {
    noteZeroCopyPublished(disparity_msg.get(), disparity_msg->header.stamp);
    pub_disparity_.publish(disparity_msg);
  }

  const bool want_depth = pub_depth_.getNumSubscribers() > 0, want_points = pub_points_.getNumSubscribers() > 0;
  if (want_depth || want_points) {
    auto depth_msg = boost::make_shared<Image>();
    depth_msg->header = l_img->header;
    cv::Mat depth = allocateImageMessage(*depth_msg, l_img->height, l_img->width, CV_32FC1, enc::TYPE_32FC1);
    disparityToDepth(disparity, camera.left.fx, camera.baseline_m, depth);  // already offset by doffs above
    if (want_depth) {
      noteZeroCopyPublished(depth_msg.get(), depth_msg->header.stamp);
      // Before the publish: in one manager the mapping may take the frame and answer (mapping/ready_at)
      // before publish() returns here; the answer must find the hand-over recorded.
      if (pacer_) pacer_->handedOver((ros::WallTime::now() - t0).toSec() * 1000.0);
      pub_depth_.publish(depth_msg);
    }
    if (want_points) {
      // The core's back-projection and the one organised-cloud builder (ros/point_clouds.h); NaN depth stays
      // a NaN point, so the cloud keeps its holes.
      cv::Mat vertices;
      computeVertexMap(depth, camera.left, &vertices);
      sensor_msgs::PointCloud2Ptr cloud = surfaceCloud(vertices, cv::Mat(), 1);
      cloud->header = l_img->header;
      noteZeroCopyPublished(cloud.get(), cloud->header.stamp);
      pub_points_.publish(cloud);
    }
  }
  last_ms_ = (ros::WallTime::now() - t0).toSec() * 1000.0;
}

void StereoNodelet::checkSync(const ros::TimerEvent&) {
  const uint64_t left = left_seen_, pairs = frames_;
  if (subscribed_ && left > left_at_last_check_ && pairs == pairs_at_last_check_) {
    ++unsynced_;
    NODELET_ERROR_THROTTLE(10.0, "stereo: %lu left and %lu right images arrived but none formed a pair with "
                                 "camera_info in the last 2 s: stamps differ (use approximate_sync) or a topic is "
                                 "missing", static_cast<unsigned long>(left), static_cast<unsigned long>(right_seen_.load()));
  }
  left_at_last_check_ = left;
  pairs_at_last_check_ = pairs;
}

void StereoNodelet::mappingReadyCb(const std_msgs::TimeConstPtr& msg) {
  if (msg->data.isZero()) {  // the mapping took a frame and needs no pacing now
    pacer_->release();
    return;
  }
  // The mapping's wall clock (same machine) into this process' steady clock.
  const double ahead_s = msg->data.toSec() - ros::WallTime::now().toSec();
  if (!std::isfinite(ahead_s) || std::fabs(ahead_s) > 10.0) return;  // not a time of this machine's clock
  pacer_->readyAt(DownstreamPacer::Clock::now() +
                 std::chrono::duration_cast<DownstreamPacer::Clock::duration>(std::chrono::duration<double>(ahead_s)));
}

void StereoNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const uint64_t errors = bad_encoding_ + bad_size_ + bad_info_;
  if (unsynced_ > 0 && frames_ == 0) stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "images never synchronise");
  else if (recent_errors_.grewWithin(errors, steadySeconds()))
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "frames dropped on bad input in the last 10 s");
  else stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "ok");
  stat.add("pairs", frames_.load());
  stat.add("pairs processed", worker_.stats().taken);
  stat.add("dropped: encoding", bad_encoding_.load());
  stat.add("dropped: size mismatch", bad_size_.load());
  stat.add("dropped: camera_info", bad_info_.load());
  stat.add("sync failures", unsynced_.load());
  stat.add("time jumps", time_jumps_.load());
  stat.add("repeated or out-of-order stamps dropped", stale_stamps_.load());
  stat.add("last frame ms", last_ms_);
  stat.add("last pixels masked (saturated or textureless)", pipeline_.lastTimings().masked_pixels);
  stat.add("rectification", rectifier_.passthrough() ? "passthrough (input rectified)" : "remap");
  const StereoConfig& config = pipeline_.config();  // under config_mutex_, as the rectifier above
  if (config.matcher == MatcherType::kSemiGlobal)
    stat.addf("matcher", "semi-global, %d paths, %s", config.sgm_paths,
              config.sgm_cost == SgmCost::kCensus ? "census" : "edge SAD");
  else stat.add("matcher", "SAD (the paper's)");
  addHandOverDiagnostics(worker_.stats(), worker_.errors(), stat);
  if (pacer_) {
    const DownstreamPacerStats p = pacer_->stats();
    stat.add("paced to the mapping", !p.active ? "no (no mapping/ready_at within 1 s)"
                                     : p.bottleneck ? "yes (the mapping is the bottleneck)"
                                                    : "no need (the mapping keeps up with the camera)");
    stat.add("paced starts", p.paced_starts);
    stat.add("pacing wait, last (ms)", p.last_wait_ms);
    stat.add("pacing: mapping answers missed", p.signal_timeouts);
  }
}

}  // namespace stm

PLUGINLIB_EXPORT_CLASS(stm::StereoNodelet, nodelet::Nodelet)
