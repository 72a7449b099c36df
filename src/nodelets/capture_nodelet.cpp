// stereo_terrain_mapping/capture: two GenICam cameras through Aravis as one synchronised stereo pair.
// Thin: parameters, camera_info_manager, image_transport; the Aravis wrapper and the pairing live in
// core/capture.
//
// Zero copy from the driver: every stream buffer's memory is the pixel array of a sensor_msgs::Image made
// once at open; Aravis writes each frame into it, the nodelet publishes that very message through a
// shared pointer whose deleter gives the buffer back to the stream when the last subscriber lets go. No
// frame is copied between the camera and a subscriber in the same manager (Bayer images debayered on
// request are the exception, and are counted in diagnostics as copied bytes).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include <boost/make_shared.hpp>
#include <camera_info_manager/camera_info_manager.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/image_transport.h>
#include <nodelet/nodelet.h>
#include <opencv2/imgproc.hpp>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/image_encodings.h>

#include "stereo_terrain_mapping/CaptureConfig.h"
#include "stereo_terrain_mapping/core/common/steady_clock.h"
#include "stereo_terrain_mapping/core/capture/aravis_camera.h"
#include "stereo_terrain_mapping/core/capture/clock_mapper.h"
#include "stereo_terrain_mapping/core/capture/frame_pairer.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/stage_diagnostics.h"
#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

namespace stm {

namespace {
using ImagePtr = boost::shared_ptr<sensor_msgs::Image>;
namespace enc = sensor_msgs::image_encodings;

int64_t hostNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// GenICam pixel format -> ROS encoding (the ones a stereo head uses).
std::string rosEncoding(const std::string& pf) {
  if (pf == "Mono8") return enc::MONO8;
  if (pf == "Mono16") return enc::MONO16;
  if (pf == "RGB8" || pf == "RGB8Packed") return enc::RGB8;
  if (pf == "BGR8" || pf == "BGR8Packed") return enc::BGR8;
  if (pf == "BayerRG8") return enc::BAYER_RGGB8;
  if (pf == "BayerBG8") return enc::BAYER_BGGR8;
  if (pf == "BayerGB8") return enc::BAYER_GBRG8;
  if (pf == "BayerGR8") return enc::BAYER_GRBG8;
  return std::string();
}

int debayerCode(const std::string& encoding) {
  if (encoding == enc::BAYER_RGGB8) return cv::COLOR_BayerBG2BGR;  // OpenCV names Bayer by the second row
  if (encoding == enc::BAYER_BGGR8) return cv::COLOR_BayerRG2BGR;
  if (encoding == enc::BAYER_GBRG8) return cv::COLOR_BayerGR2BGR;
  return cv::COLOR_BayerGB2BGR;
}
}  // namespace

class CaptureNodelet : public nodelet::Nodelet {
 public:
  ~CaptureNodelet() override;

 private:
  struct Side {
    explicit Side(const char* n) : name(n) {}
    const char* name;
    std::string device_id, frame_id;
    AravisCamera camera;
    ClockMapper clock;
    std::unique_ptr<camera_info_manager::CameraInfoManager> info;
    image_transport::CameraPublisher pub;
    double last_frame = 0.0;  // steady seconds
    double next_open = 0.0, backoff = 0.0;
    uint64_t reconnects = 0, opens = 0, published = 0;
    double rate_hz = 0.0;
    uint64_t rate_count = 0;
    double rate_start = 0.0;
    std::string error;
    CameraStats stats;        // copies for diagnostics, under mutex_
    double offset_ms = 0.0;
  };

  void onInit() override;
  void reconfigureCb(stereo_terrain_mapping::CaptureConfig& c, uint32_t level);
  void loop();
  bool ensureOpen(Side& s, double now);
  void closeSide(Side& s, const std::string& why);
  // The frame as a message: the stream buffer's own Image, lent until the last reference goes.
  ImagePtr lend(Side& s, const Frame& f, const ros::Time& stamp);
  void diagnose(Side& s, diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnosePair(diagnostic_updater::DiagnosticStatusWrapper& stat);
  bool wanted() const;

  std::mutex mutex_;  // config_, reopen_, the stats the diagnostics read
  stereo_terrain_mapping::CaptureConfig config_;
  bool config_set_ = false, reopen_ = false;
  bool lazy_ = true;
  double reconnect_min_ = 0.5, reconnect_max_ = 5.0;
  Side left_{"left"}, right_{"right"};
  CameraSettings static_settings_;  // hardware_trigger_source, buffers, packet_size: read once at start
  std::unique_ptr<FramePairer<ImagePtr>> pairer_;
  PairingStats pairing_;
  uint64_t bytes_copied_ = 0, frames_captured_ = 0, pairs_published_ = 0, incomplete_ = 0;
  bool acquiring_ = false;
  std::string state_ = "starting";

  std::thread thread_;
  std::atomic<bool> running_{false};
  std::unique_ptr<image_transport::ImageTransport> it_;
  std::unique_ptr<dynamic_reconfigure::Server<stereo_terrain_mapping::CaptureConfig>> reconfigure_;
  std::unique_ptr<StageDiagnostics> diagnostics_;  // published on a wall-clock timer
};

CaptureNodelet::~CaptureNodelet() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

void CaptureNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  pnh.param<std::string>("left_device_id", left_.device_id, "");
  pnh.param<std::string>("right_device_id", right_.device_id, "");
  // No default camera: a forgotten id on the robot must not open whichever camera comes first, nor Aravis'
  // test pattern. Throwing from onInit makes the manager refuse the load; the launch files mark capture
  // required, so the whole launch stops with this message.
  for (const Side* s : {&left_, &right_})
    if (s->device_id.empty()) {
      const std::string why = std::string("capture: no ~") + s->name + "_device_id: set " + s->name +
                              "_device_id:=ID (arv-tool-0.8 lists the cameras Aravis sees; Fake_1 with "
                              "enable_fake_interface:=true is Aravis' test pattern)";
      NODELET_FATAL("%s", why.c_str());
      throw std::runtime_error(why);
    }
  pnh.param<std::string>("left_frame_id", left_.frame_id, "camera_left_optical_frame");
  pnh.param<std::string>("right_frame_id", right_.frame_id, "camera_right_optical_frame");
  bool fake = false;
  pnh.param("enable_fake_interface", fake, false);
  if (fake) AravisCamera::enableFakeInterface();
  // Static camera settings (config/capture.yaml), applied at each open.
  pnh.param<std::string>("hardware_trigger_source", static_settings_.hardware_trigger_source,
                         static_settings_.hardware_trigger_source);
  pnh.param("buffers", static_settings_.buffers, static_settings_.buffers);
  pnh.param("packet_size", static_settings_.packet_size, static_settings_.packet_size);
  if (static_settings_.buffers < 2 || static_settings_.buffers > 64) {
    NODELET_WARN("capture: ~buffers %d outside 2..64; using 8", static_settings_.buffers);
    static_settings_.buffers = 8;
  }
  if (static_settings_.packet_size < 0 || static_settings_.packet_size > 16384) {
    NODELET_WARN("capture: ~packet_size %d outside 0..16384 bytes; using the camera's (0)", static_settings_.packet_size);
    static_settings_.packet_size = 0;
  }
  pnh.param("lazy", lazy_, true);
  pnh.param("reconnect_min", reconnect_min_, 0.5);
  pnh.param("reconnect_max", reconnect_max_, 5.0);
  std::string left_url, right_url;
  pnh.param<std::string>("left_camera_info_url", left_url, "");
  pnh.param<std::string>("right_camera_info_url", right_url, "");
  left_.info = std::make_unique<camera_info_manager::CameraInfoManager>(ros::NodeHandle(nh, "stereo/left"), "stereo_left", left_url);
  right_.info = std::make_unique<camera_info_manager::CameraInfoManager>(ros::NodeHandle(nh, "stereo/right"), "stereo_right", right_url);
  pairer_ = std::make_unique<FramePairer<ImagePtr>>(10000000);

  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  left_.pub = it_->advertiseCamera("stereo/left/image_raw", 2);
  right_.pub = it_->advertiseCamera("stereo/right/image_raw", 2);

  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<stereo_terrain_mapping::CaptureConfig>>(pnh);
  reconfigure_->setCallback([this](stereo_terrain_mapping::CaptureConfig& c, uint32_t level) { reconfigureCb(c, level); });

  diagnostics_ = std::make_unique<StageDiagnostics>(nh, pnh, getName(), left_.device_id + " + " + right_.device_id, &mutex_);
  diagnostics_->add("capture left", [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnose(left_, s); });
  diagnostics_->add("capture right", [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnose(right_, s); });
  diagnostics_->add("capture pair", [this](diagnostic_updater::DiagnosticStatusWrapper& s) { diagnosePair(s); });
  NODELET_INFO("capture: left '%s', right '%s'", left_.device_id.c_str(), right_.device_id.c_str());
  running_ = true;
  thread_ = std::thread([this] { loop(); });
}

void CaptureNodelet::reconfigureCb(stereo_terrain_mapping::CaptureConfig& c, uint32_t level) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (config_set_ && (level & 1)) reopen_ = true;
  config_ = c;
  config_set_ = true;
  pairer_->setTolerance(static_cast<int64_t>(c.pair_tolerance * 1e9));
}

bool CaptureNodelet::wanted() const {
  return !lazy_ || left_.pub.getNumSubscribers() > 0 || right_.pub.getNumSubscribers() > 0;
}

void CaptureNodelet::closeSide(Side& s, const std::string& why) {
  if (s.camera.isOpen()) NODELET_ERROR("capture: %s camera '%s': %s; reconnecting", s.name, s.device_id.c_str(), why.c_str());
  {
    // Reported before closing: releasing a GigE device that stopped answering can itself take seconds.
    std::lock_guard<std::mutex> lock(mutex_);
    s.error = why;
  }
  for (int i = 0; s.camera.owner(i); ++i) {
    auto holder = std::static_pointer_cast<ImagePtr>(s.camera.owner(i));
    forgetDriverMemory((*holder)->data.data());
  }
  s.camera.close();
}

bool CaptureNodelet::ensureOpen(Side& s, double now) {
  if (s.camera.isOpen()) return true;
  if (now < s.next_open) return false;
  stereo_terrain_mapping::CaptureConfig c;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    c = config_;
  }
  CameraSettings cs = static_settings_;
  cs.device_id = s.device_id;
  cs.pixel_format = c.pixel_format;
  cs.exposure_us = c.exposure;
  cs.gain_db = c.gain;
  cs.frame_rate_hz = c.frame_rate;
  cs.trigger = c.trigger == 0 ? TriggerMode::kSoftware : c.trigger == 1 ? TriggerMode::kHardware : TriggerMode::kFreeRunning;
  cs.width = c.width;
  cs.height = c.height;
  if (cs.width == 0 && cs.height == 0 && s.info->isCalibrated()) {
    // No region asked for: the calibrated size, so that images and camera_info agree downstream.
    const sensor_msgs::CameraInfo info = s.info->getCameraInfo();
    cs.width = static_cast<int>(info.width);
    cs.height = static_cast<int>(info.height);
  }
  // Each buffer's memory: the data of an Image that lives as long as the stream or a lease needs it.
  const MemoryFactory memory = [](std::size_t bytes, std::shared_ptr<void>* owner) {
    auto msg = boost::make_shared<sensor_msgs::Image>();
    msg->data.resize(bytes);
    auto holder = std::make_shared<ImagePtr>(msg);
    *owner = holder;
    return msg->data.data();
  };
  std::string error;
  if (rosEncoding(cs.pixel_format).empty()) {
    error = "pixel format '" + cs.pixel_format + "' has no ROS encoding here (Mono8, Mono16, RGB8, BGR8, Bayer*8)";
  } else if (s.camera.open(cs, memory, &error)) {
    for (int i = 0; s.camera.owner(i); ++i) {
      auto holder = std::static_pointer_cast<ImagePtr>(s.camera.owner(i));
      noteDriverMemory((*holder)->data.data(), (*holder)->data.size());
    }
    std::lock_guard<std::mutex> lock(mutex_);
    s.reconnects += s.opens > 0 ? 1 : 0;
    ++s.opens;
    s.backoff = 0.0;
    s.error.clear();
    s.clock.reset();
    s.last_frame = steadySeconds();  // opening took a while (device discovery): the frame timeout starts now
    NODELET_INFO("capture: %s camera '%s' open, %s, %zu bytes a frame", s.name, s.device_id.c_str(),
                 cs.pixel_format.c_str(), s.camera.payloadBytes());
    return true;
  }
  s.backoff = s.backoff <= 0.0 ? reconnect_min_ : std::min(reconnect_max_, 2.0 * s.backoff);
  s.next_open = now + s.backoff;
  std::lock_guard<std::mutex> lock(mutex_);
  if (s.error != error) NODELET_ERROR("capture: %s camera: %s (retrying, at most every %.1f s)", s.name, error.c_str(), reconnect_max_);
  s.error = error;
  return false;
}

ImagePtr CaptureNodelet::lend(Side& s, const Frame& f, const ros::Time& stamp) {
  auto holder = std::static_pointer_cast<ImagePtr>(s.camera.owner(f.slot));
  if (!holder) {
    releaseFrame(f);
    return nullptr;
  }
  ImagePtr storage = *holder;
  // data of exactly height * step (cv_bridge and every consumer check it): the payload may be longer (chunk
  // data, padding). Shrinking a vector keeps its buffer, so the message still holds the driver's memory
  // (zero copy); the size is the same for every complete frame of one open stream, so it never grows back.
  const std::size_t image_bytes = static_cast<std::size_t>(f.height) * static_cast<std::size_t>(f.stride);
  if (f.width <= 0 || f.height <= 0 || image_bytes > storage->data.size()) {
    releaseFrame(f);
    return nullptr;  // a frame larger than its buffer: nothing safe to publish
  }
  if (storage->data.size() > image_bytes) storage->data.resize(image_bytes);
  // Only this thread touches the message while its buffer is in the stream or here.
  storage->header.stamp = stamp;
  storage->header.frame_id = s.frame_id;
  storage->width = static_cast<uint32_t>(f.width);
  storage->height = static_cast<uint32_t>(f.height);
  storage->step = static_cast<uint32_t>(f.stride);
  storage->encoding = rosEncoding(f.pixel_format);
  storage->is_bigendian = 0;
  return ImagePtr(storage.get(), [storage, f](sensor_msgs::Image*) { releaseFrame(f); });
}

void CaptureNodelet::loop() {
  double next_trigger = 0.0;
  while (running_ && ros::ok()) {
    const double now = steadySeconds();
    stereo_terrain_mapping::CaptureConfig c;
    bool reopen;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      c = config_;
      reopen = reopen_;
      reopen_ = false;
    }
    if (reopen) {
      closeSide(left_, "settings changed");
      closeSide(right_, "settings changed");
      left_.next_open = right_.next_open = 0.0;
      pairer_->clear();
    }
    if (!wanted()) {
      if (acquiring_) {
        left_.camera.stop();
        right_.camera.stop();
        pairer_->clear();
        acquiring_ = false;
        NODELET_INFO("capture: no subscribers, acquisition stopped");
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        state_ = "idle: no subscribers";
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    const bool l_ok = ensureOpen(left_, now), r_ok = ensureOpen(right_, now);
    if (!l_ok || !r_ok) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        state_ = "waiting for the " + std::string(!l_ok ? "left" : "right") + " camera";
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      acquiring_ = false;
      continue;
    }
    for (Side* s : {&left_, &right_}) {
      std::string error;
      if (!s->camera.acquiring() && !s->camera.start(&error)) closeSide(*s, error);
    }
    acquiring_ = left_.camera.acquiring() && right_.camera.acquiring();
    if (!acquiring_) continue;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      state_ = "acquiring";
    }
    const double period = 1.0 / std::max(0.5, c.frame_rate);
    if (c.trigger == 0 && now >= next_trigger) {
      std::string error;
      for (Side* s : {&left_, &right_})
        if (!s->camera.softwareTrigger(&error)) closeSide(*s, error);
      next_trigger = std::max(next_trigger + period, now);
    }
    const double wait = c.trigger == 0 ? std::max(0.001, std::min(period, next_trigger - now)) : std::min(period, 0.1);
    for (Side* s : {&left_, &right_}) {
      Frame f;
      if (!s->camera.isOpen() || !s->camera.pop(s == &left_ ? wait : 0.002, &f)) continue;
      const int64_t host = hostNowNs();
      // Host time of the exposure: the camera's clock mapped through the fastest arrivals.
      s->clock.observe(f.camera_ns, host);
      const int64_t stamp_ns = s->clock.toHost(f.camera_ns);
      s->last_frame = steadySeconds();
      ros::Time stamp;
      stamp.fromNSec(static_cast<uint64_t>(stamp_ns));
      ImagePtr msg = lend(*s, f, stamp);
      if (!msg) continue;
      std::size_t copied = 0;
      if (enc::isBayer(msg->encoding) && c.debayer) {
        // The one copy: debayering makes new pixels.
        const cv::Mat raw(msg->height, msg->width, CV_8UC1, const_cast<uint8_t*>(msg->data.data()), msg->step);
        auto bgr = boost::make_shared<sensor_msgs::Image>();
        bgr->header = msg->header;
        bgr->height = msg->height;
        bgr->width = msg->width;
        bgr->encoding = enc::BGR8;
        bgr->step = msg->width * 3;
        bgr->data.resize(static_cast<size_t>(bgr->step) * bgr->height);
        cv::Mat out(bgr->height, bgr->width, CV_8UC3, bgr->data.data(), bgr->step);
        cv::cvtColor(raw, out, debayerCode(msg->encoding));
        copied = bgr->data.size();
        msg = bgr;
      }
      {
        // Together, so that the diagnostics never see a frame without its copied bytes.
        std::lock_guard<std::mutex> lock(mutex_);
        ++frames_captured_;
        bytes_copied_ += copied;
      }
      auto pair = pairer_->push(s == &left_, stamp_ns, msg);
      if (!pair) continue;
      // One stamp for both (exact-time sync downstream): the left camera's.
      const ros::Time t = pair->first->header.stamp;
      pair->second->header.stamp = t;
      for (auto [side, image] : {std::make_pair(&left_, pair->first), std::make_pair(&right_, pair->second)}) {
        // A region smaller than the calibration is its top-left crop (the camera's region starts at 0, 0).
        auto info = boost::make_shared<sensor_msgs::CameraInfo>(
            cameraInfoForRegion(side->info->getCameraInfo(), image->width, image->height));
        info->header = image->header;
        noteZeroCopyPublished(image.get(), image->header.stamp);
        side->pub.publish(image, info);
      }
      std::lock_guard<std::mutex> lock(mutex_);  // diagnose() reads these under it
      ++left_.published;
      ++right_.published;
      ++pairs_published_;
      pairing_ = pairer_->stats();
      for (Side* x : {&left_, &right_}) {
        ++x->rate_count;
        if (now - x->rate_start >= 2.0) {
          x->rate_hz = x->rate_count / (now - x->rate_start);
          x->rate_start = now;
          x->rate_count = 0;
        }
      }
    }
    // A camera that stopped answering: reconnect it.
    const double checked = steadySeconds();
    for (Side* s : {&left_, &right_}) {
      if (!s->camera.isOpen()) continue;
      if (s->camera.controlLost()) closeSide(*s, "control lost (heartbeat)");
      else if (checked - s->last_frame > c.frame_timeout)
        closeSide(*s, "no frame for " + std::to_string(checked - s->last_frame) + " s (" +
                          std::to_string(s->camera.stats().frames) + " frames, " +
                          std::to_string(s->camera.stats().incomplete) + " incomplete buffers since open)");
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      incomplete_ = left_.camera.stats().incomplete + right_.camera.stats().incomplete;
      for (Side* s : {&left_, &right_}) {
        s->stats = s->camera.stats();
        s->offset_ms = s->clock.offsetNs() * 1e-6;
      }
    }
  }
  left_.camera.close();
  right_.camera.close();
}

void CaptureNodelet::diagnose(Side& s, diagnostic_updater::DiagnosticStatusWrapper& stat) {
  if (!s.error.empty()) stat.summaryf(diagnostic_msgs::DiagnosticStatus::ERROR, "%s", s.error.c_str());
  else stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%s", state_.c_str());
  stat.add("device", s.device_id);
  stat.add("state", state_);
  stat.add("frame rate (Hz)", s.rate_hz);
  stat.add("published", s.published);
  stat.add("frames", s.stats.frames);
  stat.add("incomplete buffers", s.stats.incomplete);
  stat.add("pop timeouts", s.stats.timeouts);
  stat.add("opens", s.opens);
  stat.add("reconnects", s.reconnects);
  stat.add("clock offset (ms)", s.offset_ms);
}

void CaptureNodelet::diagnosePair(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const bool ok = left_.error.empty() && right_.error.empty();
  stat.summaryf(ok ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::ERROR, "%s",
                ok ? state_.c_str() : "a camera is down");
  stat.add("pairs", pairs_published_);
  stat.add("dropped left (unpaired)", pairing_.dropped_left);
  stat.add("dropped right (unpaired)", pairing_.dropped_right);
  stat.add("incomplete buffers", incomplete_);
  stat.add("frames captured", frames_captured_);
  stat.add("bytes copied per frame", frames_captured_ ? static_cast<double>(bytes_copied_) / frames_captured_ : 0.0);
}

}  // namespace stm

PLUGINLIB_EXPORT_CLASS(stm::CaptureNodelet, nodelet::Nodelet)
