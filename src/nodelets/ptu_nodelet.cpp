// stereo_terrain_mapping/ptu: the pan/tilt unit that keeps the camera's gaze still while the robot trots
// (paper section IV-C). Thin: reads parameters and messages, runs the ROS-free driver and gaze controller in
// a control thread at the unit's rate, and publishes what the unit reports.
//
// In: imu/data (the attitude and rate, moved into ~base_frame through tf; without an orientation, REP-145's
// covariance[0] = -1, the attitude comes from its gyro and accelerometer through stm::AttitudeFilter), ptu/cmd (JointState, manual positioning:
// suspends compensation for ~manual_timeout). Out: ptu/joint_states stamped when the unit read its encoders,
// tf ptu_base_link -> ptu_pan_link -> ptu_tilt_link with ~publish_tf (else robot_state_publisher's job), diagnostics. The serial link is reopened, with
// back-off, whenever it fails; resolution and limits are read again each time.
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>
#include <thread>

#include <boost/make_shared.hpp>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/TransformStamped.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include "stereo_terrain_mapping/PtuConfig.h"
#include "stereo_terrain_mapping/core/common/attitude_filter.h"
#include "stereo_terrain_mapping/core/common/steady_clock.h"
#include "stereo_terrain_mapping/core/ptu/gaze_controller.h"
#include "stereo_terrain_mapping/core/ptu/imu_mounting.h"
#include "stereo_terrain_mapping/core/ptu/ptu_driver.h"
#include "stereo_terrain_mapping/ros/calibration_yaml.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/guarded_callback.h"
#include "stereo_terrain_mapping/ros/stage_diagnostics.h"
#include "stereo_terrain_mapping/ros/tf_lookup.h"

namespace stm {

namespace {
constexpr double kDeg = M_PI / 180.0;
}  // namespace

class PtuNodelet : public nodelet::Nodelet {
 public:
  ~PtuNodelet() override;

 private:
  enum class Mode { kCompensating, kManual, kHolding };

  void onInit() override;
  void imuCb(const sensor_msgs::ImuConstPtr& imu);  // guarded: imuCbUnguarded's exceptions are counted
  void imuCbUnguarded(const sensor_msgs::ImuConstPtr& imu);
  void cmdCb(const sensor_msgs::JointStateConstPtr& cmd);  // guarded: cmdCbUnguarded's exceptions are counted
  void cmdCbUnguarded(const sensor_msgs::JointStateConstPtr& cmd);
  void reconfigureCb(stereo_terrain_mapping::PtuConfig& config, uint32_t level);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void controlLoop();
  bool ensureConnected(double now);
  void publish(const PtuJointReading& reading, double now);
  bool loadHead(ros::NodeHandle& pnh, CameraHeadConfig* head);

  // Set at start.
  PtuDriverConfig driver_config_;
  double control_rate_ = 60.0;
  int max_timeouts_ = 3;
  double reconnect_min_ = 0.5, reconnect_max_ = 5.0, reconnect_silent_max_ = 1.0;
  bool park_on_shutdown_ = true;
  std::string ptu_base_frame_, pan_frame_, tilt_frame_, pan_joint_, tilt_joint_;
  bool publish_tf_ = false;
  CameraHeadConfig head_;

  std::unique_ptr<PtuDriver> driver_;  // the control thread's own, as are the two below
  double next_try_ = 0.0, backoff_ = 0.0;  // reconnect back-off, steady clock
  std::unique_ptr<GazeController> controller_;
  std::thread thread_;
  std::atomic<bool> running_{false};

  std::mutex mutex_;  // everything below: callbacks, reconfigure, diagnostics and the control thread
  stereo_terrain_mapping::PtuConfig config_;
  bool have_imu_ = false;
  Eigen::Quaterniond q_world_base_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_base_ = Eigen::Vector3d::Zero();
  double imu_received_ = 0.0;  // steady clock
  ros::Time last_imu_stamp_;
  bool heading_reset_ = false;
  PanTilt manual_target_;
  double manual_until_ = -1.0;  // steady clock
  // Diagnostics.
  Mode mode_ = Mode::kHolding;
  bool connected_ = false;
  std::string link_error_, why_holding_;
  uint64_t cycles_ = 0, failed_exchanges_ = 0, reconnects_ = 0, connects_ = 0, bad_imu_ = 0, bad_cmd_ = 0;
  uint64_t imu_time_jumps_ = 0;
  // For an IMU that gives rates and accelerations only.
  AttitudeFilter attitude_filter_;
  std::string attitude_source_ = "none yet";
  double round_trip_ms_ = 0.0, cycle_rate_ = 0.0;
  PtuJointReading last_reading_;
  std::size_t timeouts_ = 0, error_replies_ = 0, dropped_bytes_ = 0;

  ros::Subscriber sub_imu_, sub_cmd_;
  ros::Publisher pub_joints_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_broadcaster_;
  // The IMU's mounting in base_frame_ (static: looked up once per IMU frame), so that an IMU not at identity
  // in base_link gives the body's attitude and rates, not its own.
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  std::string base_frame_, imu_mount_frame_;
  Eigen::Matrix3d R_base_imu_ = Eigen::Matrix3d::Identity();
  uint64_t imu_without_tf_ = 0;
  std::unique_ptr<dynamic_reconfigure::Server<stereo_terrain_mapping::PtuConfig>> reconfigure_;
  std::unique_ptr<StageDiagnostics> diagnostics_;  // published on a wall-clock timer
  std::atomic<uint64_t> callback_errors_{0};  // exceptions caught in guarded subscriber callbacks
};

PtuNodelet::~PtuNodelet() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}

bool PtuNodelet::loadHead(ros::NodeHandle& pnh, CameraHeadConfig* head) {
  HeadCalibration cal;
  std::string why;
  try {
    if (headCalibrationFromParams(pnh, &cal, &why)) {
      *head = cameraHeadFromCalibration(cal);
      return true;
    }
  } catch (const std::exception& e) {
    why = e.what();
  }
  NODELET_WARN("ptu: %s; pointing with the default head geometry", why.c_str());
  return false;
}

void PtuNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  pnh.param<std::string>("port", driver_config_.device, "/dev/ttyUSB0");
  pnh.param("baud", driver_config_.baud, 38400);
  pnh.param("reply_timeout", driver_config_.reply_timeout_s, 0.1);
  int accel = 8000;
  pnh.param("acceleration", accel, 8000);
  driver_config_.acceleration = std::max(0, accel);
  pnh.param("control_rate", control_rate_, 60.0);
  if (!(control_rate_ > 0.0 && control_rate_ <= 200.0)) {
    NODELET_WARN("ptu: control_rate %.1f Hz out of (0, 200]; using 60", control_rate_);
    control_rate_ = 60.0;
  }
  driver_config_.stop_horizon_s = 2.0 / control_rate_;
  pnh.param("max_timeouts", max_timeouts_, 3);
  pnh.param("reconnect_min", reconnect_min_, 0.5);
  pnh.param("reconnect_max", reconnect_max_, 5.0);
  pnh.param("reconnect_silent_max", reconnect_silent_max_, 1.0);
  pnh.param("park_on_shutdown", park_on_shutdown_, true);
  pnh.param<std::string>("base_frame", base_frame_, "base_link");
  pnh.param<std::string>("ptu_base_frame", ptu_base_frame_, "ptu_base_link");
  pnh.param<std::string>("pan_frame", pan_frame_, "ptu_pan_link");
  pnh.param<std::string>("tilt_frame", tilt_frame_, "ptu_tilt_link");
  pnh.param<std::string>("pan_joint", pan_joint_, "ptu_pan");
  pnh.param<std::string>("tilt_joint", tilt_joint_, "ptu_tilt");
  // robot_state_publisher owns the joints' tf when the head's URDF is loaded (the launch files' default);
  // this is for a system without one. Never both: two owners of one transform.
  pnh.param("publish_tf", publish_tf_, false);
  loadHead(pnh, &head_);

  controller_ = std::make_unique<GazeController>(GazeConfig(), PdGains(), head_);
  driver_ = std::make_unique<PtuDriver>(driver_config_, steadySeconds);
  tf_broadcaster_ = std::make_unique<tf2_ros::TransformBroadcaster>();
  tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, getNodeHandle());
  pub_joints_ = nh.advertise<sensor_msgs::JointState>("ptu/joint_states", 10);

  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<stereo_terrain_mapping::PtuConfig>>(pnh);
  reconfigure_->setCallback([this](stereo_terrain_mapping::PtuConfig& c, uint32_t level) { reconfigureCb(c, level); });

  diagnostics_ = std::make_unique<StageDiagnostics>(nh, pnh, getName(), "PTU-D46 on " + driver_config_.device, &mutex_);
  diagnostics_->add("ptu", this, &PtuNodelet::diagnose);

  sub_imu_ = nh.subscribe<sensor_msgs::Imu>("imu/data", 20, &PtuNodelet::imuCb, this);
  sub_cmd_ = nh.subscribe<sensor_msgs::JointState>("ptu/cmd", 5, &PtuNodelet::cmdCb, this);
  NODELET_INFO("ptu: %s at %d baud, %.0f Hz loop, gaze from %s", driver_config_.device.c_str(), driver_config_.baud,
               control_rate_, sub_imu_.getTopic().c_str());
  running_ = true;
  // The control loop's own thread: nothing it throws may reach std::terminate (one manager for every stage).
  thread_ = std::thread([this] {
    while (running_ && ros::ok()) {
      try {
        controlLoop();
        return;
      } catch (const std::exception& e) {
        ++callback_errors_;
        NODELET_ERROR_THROTTLE(5.0, "ptu: control loop: %s; restarting it", e.what());
        // A fault that recurs at once must not turn the restart into a busy loop on the robot's CPU.
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    }
  });
}

void PtuNodelet::reconfigureCb(stereo_terrain_mapping::PtuConfig& c, uint32_t /*level*/) {
  std::lock_guard<std::mutex> lock(mutex_);
  config_ = c;
  GazeConfig gaze;
  gaze.gaze_pitch_rad = c.gaze_pitch * kDeg;
  gaze.heading_time_constant_s = c.heading_time_constant;
  PdGains gains;
  gains.kp = c.kp;
  gains.kd = c.kd;
  gains.feedforward = c.feedforward;
  gains.lead_s = c.lead;
  gains.rate_filter_s = c.rate_filter;
  controller_->setGaze(gaze);
  controller_->setGains(gains);
}

void PtuNodelet::imuCb(const sensor_msgs::ImuConstPtr& imu) {
  runGuarded("ptu: imu/data", &callback_errors_, [&] { imuCbUnguarded(imu); });
}

void PtuNodelet::imuCbUnguarded(const sensor_msgs::ImuConstPtr& imu) {
  const auto& o = imu->orientation;
  const auto& w = imu->angular_velocity;
  const auto& a = imu->linear_acceleration;
  Eigen::Quaterniond q(o.w, o.x, o.y, o.z);
  std::lock_guard<std::mutex> lock(mutex_);
  const bool went_back = have_imu_ && imu->header.stamp < last_imu_stamp_;
  const bool rate_ok = std::isfinite(w.x) && std::isfinite(w.y) && std::isfinite(w.z);
  // REP-145: covariance[0] = -1 says the IMU has no orientation estimate: roll and pitch from its
  // accelerometer, yaw from its gyro (stm::AttitudeFilter).
  if (imu->orientation_covariance[0] == -1.0 && rate_ok) {
    if (went_back) attitude_filter_.reset();
    if (!attitude_filter_.update(imu->header.stamp.toSec(), Eigen::Vector3d(w.x, w.y, w.z), Eigen::Vector3d(a.x, a.y, a.z)) ||
        !attitude_filter_.initialised()) {
      ++bad_imu_;
      NODELET_WARN_THROTTLE(5.0, "ptu: imu/data has no orientation and its acceleration (%.2f m/s^2) is no gravity to "
                                 "level from yet: dropped (%lu so far)",
                            std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z), static_cast<unsigned long>(bad_imu_));
      return;
    }
    q = attitude_filter_.orientation();
    attitude_source_ = "gyro and accelerometer (attitude filter)";
  } else if (imu->orientation_covariance[0] == -1.0 || !std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 0.01 ||
             !rate_ok) {
    ++bad_imu_;
    NODELET_WARN_THROTTLE(5.0, "ptu: imu/data without a usable orientation (|q| = %.3f, covariance[0] = %.1f) or "
                               "with a non-finite rate: dropped (%lu so far)",
                          q.norm(), imu->orientation_covariance[0], static_cast<unsigned long>(bad_imu_));
    return;
  } else {
    attitude_source_ = "IMU orientation";
  }
  if (went_back) {
    ++imu_time_jumps_;
    heading_reset_ = true;
    NODELET_WARN("ptu: imu/data went back in time by %.3f s (a bag looped?): the gaze heading restarts",
                 (last_imu_stamp_ - imu->header.stamp).toSec());
  }
  // Into base_frame_ (imuInBase).
  const std::string& imu_frame = imu->header.frame_id;
  if (!imu_frame.empty() && imu_frame != base_frame_ && imu_frame != imu_mount_frame_) {
    // The mounting is static: the latest transform (time 0), without waiting (the IMU's rate is the
    // control loop's; the next sample tries again).
    Eigen::Isometry3d T_base_imu;
    std::string why;
    if (!lookupTransformWall(*tf_buffer_, base_frame_, imu_frame, ros::Time(0), 0.0, &T_base_imu, &why)) {
      ++imu_without_tf_;
      NODELET_WARN_THROTTLE(5.0, "ptu: no tf %s -> %s yet (%s): imu/data dropped, a wrong mounting would "
                                 "misdirect the gaze", base_frame_.c_str(), imu_frame.c_str(), why.c_str());
      return;
    }
    R_base_imu_ = T_base_imu.linear();
    imu_mount_frame_ = imu_frame;
    NODELET_INFO("ptu: imu/data is in %s, mounted in %s as tf says", imu_frame.c_str(), base_frame_.c_str());
  }
  const Eigen::Matrix3d R_base_imu =
      imu_frame.empty() || imu_frame == base_frame_ ? Eigen::Matrix3d::Identity() : R_base_imu_;
  last_imu_stamp_ = imu->header.stamp;
  const BodyImu body = imuInBase(R_base_imu, q, Eigen::Vector3d(w.x, w.y, w.z));
  q_world_base_ = body.q_world_base;
  omega_base_ = body.omega_base;
  imu_received_ = steadySeconds();
  have_imu_ = true;
}

void PtuNodelet::cmdCb(const sensor_msgs::JointStateConstPtr& cmd) {
  runGuarded("ptu: ptu/cmd", &callback_errors_, [&] { cmdCbUnguarded(cmd); });
}

void PtuNodelet::cmdCbUnguarded(const sensor_msgs::JointStateConstPtr& cmd) {
  double pan = NAN, tilt = NAN;
  if (cmd->name.empty() && cmd->position.size() == 2) {
    pan = cmd->position[0];
    tilt = cmd->position[1];
  } else {
    for (std::size_t i = 0; i < cmd->name.size() && i < cmd->position.size(); ++i) {
      if (cmd->name[i] == pan_joint_) pan = cmd->position[i];
      if (cmd->name[i] == tilt_joint_) tilt = cmd->position[i];
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (!std::isfinite(pan) || !std::isfinite(tilt)) {
    ++bad_cmd_;
    NODELET_WARN("ptu: ptu/cmd needs finite positions for '%s' and '%s' (radians), or two unnamed positions: ignored",
                 pan_joint_.c_str(), tilt_joint_.c_str());
    return;
  }
  manual_target_ = {pan, tilt};
  manual_until_ = steadySeconds() + config_.manual_timeout;
}

bool PtuNodelet::ensureConnected(double now) {
  if (driver_->connected()) return true;
  if (now < next_try_) return false;
  if (driver_->connect()) {
    const JointRange pan = driver_->panRange(), tilt = driver_->tiltRange();
    std::lock_guard<std::mutex> lock(mutex_);
    controller_->setRanges(pan, tilt);
    controller_->reset();
    reconnects_ += connects_ > 0 ? 1 : 0;
    ++connects_;
    connected_ = true;
    link_error_.clear();
    backoff_ = 0.0;
    NODELET_INFO("ptu: connected to %s: pan %.1f..%.1f deg, tilt %.1f..%.1f deg (down positive), %.0f deg/s, %s",
                 driver_config_.device.c_str(), pan.min_rad / kDeg, pan.max_rad / kDeg, tilt.min_rad / kDeg,
                 tilt.max_rad / kDeg, pan.max_speed_rad_s / kDeg,
                 driver_->hasCombinedQuery() ? "combined position query" : "separate position queries");
    return true;
  }
  // A port that opens but a unit that does not answer (unpowered, or in its power-up reset) is asked again
  // at least every reconnect_silent_max, so that the head is back within about that of the unit's reset;
  // a missing device backs off up to reconnect_max.
  const double cap = driver_->lastConnectReachedPort() ? std::min(reconnect_max_, reconnect_silent_max_) : reconnect_max_;
  backoff_ = backoff_ <= 0.0 ? std::min(cap, reconnect_min_) : std::min(cap, 2.0 * backoff_);
  next_try_ = now + backoff_;
  std::lock_guard<std::mutex> lock(mutex_);
  connected_ = false;
  if (link_error_ != driver_->error())
    NODELET_ERROR("ptu: %s; retrying every %.1f s at most", driver_->error().c_str(), reconnect_max_);
  link_error_ = driver_->error();
  return false;
}

void PtuNodelet::controlLoop() {
  const double period = 1.0 / control_rate_;
  double next = steadySeconds();
  PtuJointReading reading;
  bool have_reading = false;
  int consecutive_failures = 0;
  double rate_window_start = next;
  uint64_t rate_window_cycles = 0;
  while (running_ && ros::ok()) {
    next += period;
    const double now = steadySeconds();
    if (next < now - period) next = now;  // fell behind (a reconnect): do not try to catch up
    if (!ensureConnected(now)) {
      have_reading = false;
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(0.1, period)));
      next = steadySeconds();
      continue;
    }
    // The set-point for this cycle, by mode.
    GazeSetpoint sp;
    PanTilt cmd;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const bool imu_fresh = have_imu_ && now - imu_received_ <= config_.imu_timeout;
      if (heading_reset_) {
        controller_->reset();
        heading_reset_ = false;
      }
      if (now < manual_until_) {
        mode_ = Mode::kManual;
        sp = GazeController::fixedSetpoint(manual_target_);
      } else if (config_.compensate && imu_fresh) {
        mode_ = Mode::kCompensating;
        controller_->updateHeading(q_world_base_, imu_received_);
        sp = controller_->setpoint(q_world_base_, omega_base_);
      } else {
        mode_ = Mode::kHolding;
        why_holding_ = !config_.compensate ? "compensation off" : !have_imu_ ? "no imu/data yet" : "imu/data stale";
        // The nominal joints: the gaze for a level body at the current heading.
        const Eigen::Quaterniond level(Eigen::AngleAxisd(controller_->heading(), Eigen::Vector3d::UnitZ()));
        sp = GazeController::fixedSetpoint(controller_->setpoint(level, Eigen::Vector3d::Zero()).position);
        if (config_.compensate && have_imu_)
          NODELET_WARN_THROTTLE(5.0, "ptu: imu/data %.2f s old (timeout %.2f s): holding the nominal joints",
                                now - imu_received_, config_.imu_timeout);
      }
      const double limit = config_.speed_limit * kDeg;
      if (have_reading) {
        cmd = controller_->command(sp, reading, now);
      }
      cmd.pan = std::clamp(cmd.pan, -limit, limit);
      cmd.tilt = std::clamp(cmd.tilt, -limit, limit);
    }
    const double sent = steadySeconds();
    PtuJointReading fresh;
    if (driver_->exchange(cmd.pan, cmd.tilt, &fresh)) {
      reading = fresh;
      have_reading = true;
      consecutive_failures = 0;
      publish(reading, steadySeconds());
      std::lock_guard<std::mutex> lock(mutex_);
      round_trip_ms_ = 1e3 * (steadySeconds() - sent);
      ++cycles_;
      ++rate_window_cycles;
      const double t = steadySeconds();
      if (t - rate_window_start >= 1.0) {
        cycle_rate_ = rate_window_cycles / (t - rate_window_start);
        rate_window_start = t;
        rate_window_cycles = 0;
      }
    } else {
      ++consecutive_failures;
      std::lock_guard<std::mutex> lock(mutex_);
      ++failed_exchanges_;
      NODELET_WARN_THROTTLE(2.0, "ptu: exchange failed: %s", driver_->error().c_str());
      if (!driver_->connected() || consecutive_failures >= max_timeouts_) {
        NODELET_ERROR("ptu: link to %s lost (%s); reconnecting", driver_config_.device.c_str(), driver_->error().c_str());
        driver_->disconnect();
        connected_ = false;
        link_error_ = driver_->error();
        have_reading = false;
        consecutive_failures = 0;
      }
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      timeouts_ = driver_->timeouts();
      error_replies_ = driver_->errorReplies();
      dropped_bytes_ = driver_->droppedBytes();
    }
    sleepUntilSteady(next);
  }
  if (park_on_shutdown_ && driver_->connected()) {
    const Eigen::Quaterniond level(Eigen::AngleAxisd(controller_->heading(), Eigen::Vector3d::UnitZ()));
    const PanTilt nominal = controller_->setpoint(level, Eigen::Vector3d::Zero()).position;
    driver_->moveTo(nominal.pan, nominal.tilt, 30.0 * kDeg);
  }
  driver_->disconnect();
}

void PtuNodelet::publish(const PtuJointReading& reading, double now) {
  // The reading's stamp is on the steady clock: carry it to ROS time by its age.
  // On sim time before the first /clock, now is 0: an age subtracted from it would be a negative time, which
  // ros::Time refuses by throwing (in this thread: the end of the manager).
  const ros::Time ros_now = ros::Time::now();
  const double age = std::max(0.0, now - reading.stamp);
  const ros::Time stamp = ros_now.toSec() > age ? ros_now - ros::Duration(age) : ros_now;
  auto js = boost::make_shared<sensor_msgs::JointState>();
  js->header.stamp = stamp;
  js->name = {pan_joint_, tilt_joint_};
  js->position = {reading.pan_rad, reading.tilt_rad};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    last_reading_ = reading;
  }
  pub_joints_.publish(js);
  if (!publish_tf_) return;

  // The joints' kinematics are the head model's (CameraHead), as the URDF's and the renderer's.
  const CameraHead head(head_);
  const std::vector<geometry_msgs::TransformStamped> tfs = {
      toTransformStamped(head.T_ptu_base_ptu_pan(reading.pan_rad), ptu_base_frame_, pan_frame_, stamp),
      toTransformStamped(head.T_ptu_pan_ptu_tilt(reading.tilt_rad), pan_frame_, tilt_frame_, stamp)};
  tf_broadcaster_->sendTransform(tfs);
}

void PtuNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const char* mode = mode_ == Mode::kCompensating ? "compensating" : mode_ == Mode::kManual ? "manual" : "holding";
  if (!connected_) {
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::ERROR, "link down: %s", link_error_.c_str());
  } else if (mode_ == Mode::kHolding && config_.compensate) {
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "holding the nominal joints: %s", why_holding_.c_str());
  } else if (cycle_rate_ > 0.0 && cycle_rate_ < 0.8 * control_rate_) {
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "%s at %.1f Hz of %.0f Hz", mode, cycle_rate_, control_rate_);
  } else {
    stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "%s", mode);
  }
  stat.add("device", driver_config_.device);
  stat.add("link", connected_ ? "connected" : "down");
  stat.add("mode", mode);
  stat.add("cycle rate (Hz)", cycle_rate_);
  stat.add("round trip (ms)", round_trip_ms_);
  stat.add("pan (deg)", last_reading_.pan_rad / kDeg);
  stat.add("tilt (deg)", last_reading_.tilt_rad / kDeg);
  stat.add("cycles", cycles_);
  stat.add("connects", connects_);
  stat.add("reconnects", reconnects_);
  stat.add("failed exchanges", failed_exchanges_);
  stat.add("reply timeouts", timeouts_);
  stat.add("error replies", error_replies_);
  stat.add("noise bytes dropped", dropped_bytes_);
  stat.add("attitude from", attitude_source_);
  stat.add("bad imu messages", bad_imu_);
  stat.add("callback errors", callback_errors_.load());
  stat.add("imu messages without a mounting tf", imu_without_tf_);
  stat.add("imu time jumps", imu_time_jumps_);
  stat.add("bad ptu/cmd messages", bad_cmd_);
  if (!link_error_.empty()) stat.add("last link error", link_error_);
}

}  // namespace stm

PLUGINLIB_EXPORT_CLASS(stm::PtuNodelet, nodelet::Nodelet)
