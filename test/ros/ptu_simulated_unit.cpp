// The PTU nodelet against the simulated unit on a pseudo-terminal, hosted by this test: it starts with the
// device missing (the nodelet retries), compensates a pitched body from imu/data, follows ptu/cmd, holds
// the nominal joints when the IMU stops, drops bad IMU messages, survives the unit being power-cycled
// under it (reconnects, re-reads the limits, resumes), and compensates from an IMU without an orientation. The joint states it publishes are checked against the
// simulator's own axis positions.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <thread>
#include <map>
#include <memory>
#include <string>

#include <Eigen/Geometry>
#include <boost/make_shared.hpp>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "stereo_terrain_mapping/core/common/steady_clock.h"
#include "stereo_terrain_mapping/core/ptu/pty_simulator_server.h"
#include "wait_for.h"

namespace {

using stm::test::waitFor;
constexpr double kDeg = M_PI / 180.0;

class PtuSimulatedUnit : public ::testing::Test {
 protected:
  void SetUp() override {
    ros::NodeHandle pnh("~");
    stm::PtySimulatorConfig c;
    pnh.param<std::string>("port", c.link_path, "/tmp/stm_ptu_rostest");
    ::unlink(c.link_path.c_str());  // a link left by an earlier run must not stand in for the missing device
    server_ = std::make_unique<stm::PtySimulatorServer>(c);
    sub_joints_ = nh_.subscribe<sensor_msgs::JointState>("ptu/joint_states", 50, [this](const sensor_msgs::JointStateConstPtr& m) {
      joints_ = m;
      ++joint_msgs_;
      last_joint_steady_ = stm::steadySeconds();
    });
    sub_diag_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 20,
                                                                [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
      for (const auto& s : m->status) {
        if (s.name.find("ptu") == std::string::npos) continue;
        level_ = s.level;
        message_ = s.message;
        for (const auto& kv : s.values) diag_[kv.key] = kv.value;
        ++diag_msgs_;
      }
    });
    pub_imu_ = nh_.advertise<sensor_msgs::Imu>("imu/data", 50);
    pub_cmd_ = nh_.advertise<sensor_msgs::JointState>("ptu/cmd", 5);
    tf_ = std::make_unique<tf2_ros::Buffer>();
    listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_, nh_);
    // The IMU: the attitude in pitch_, at 200 Hz, while imu_on_; on its own thread, so that it keeps its
    // rate whatever the test's main thread is doing.
    imu_thread_ = std::thread([this] {
      ros::WallRate rate(200.0);
      while (!stop_imu_ && ros::ok()) {
        if (imu_on_) {
          auto m = boost::make_shared<sensor_msgs::Imu>();
          m->header.stamp = ros::Time::now();
          m->header.frame_id = "base_link";
          const Eigen::Quaterniond q(Eigen::AngleAxisd(pitch_, Eigen::Vector3d::UnitY()));
          if (no_orientation_) {
            // A bare IMU (REP-145): rates and the specific force of a still body only.
            m->orientation_covariance[0] = -1.0;
            const Eigen::Vector3d f = q.conjugate() * Eigen::Vector3d(0.0, 0.0, 9.80665);
            m->linear_acceleration.x = f.x();
            m->linear_acceleration.y = f.y();
            m->linear_acceleration.z = f.z();
          } else {
            m->orientation.w = q.w();
            m->orientation.y = q.y();
            m->orientation.x = bad_imu_ ? NAN : 0.0;
          }
          pub_imu_.publish(m);
        }
        rate.sleep();
      }
    });
  }
  void TearDown() override {
    stop_imu_ = true;
    imu_thread_.join();
  }

  double diagNumber(const std::string& key) const {
    auto it = diag_.find(key);
    return it == diag_.end() ? -1.0 : std::stod(it->second);
  }
  // The last joint state is within tol of (pan, tilt), and so is the unit itself.
  bool jointsAt(double pan, double tilt, double tol) {
    if (!joints_ || joints_->position.size() != 2) return false;
    return std::abs(joints_->position[0] - pan) < tol && std::abs(joints_->position[1] - tilt) < tol;
  }
  void expectUnitAt(double pan, double tilt, double tol) {
    double up, ut;
    server_->unitPositions(&up, &ut);
    const double res = 185.1428 / 3600.0 * kDeg;
    EXPECT_NEAR(up * res, pan, tol);
    EXPECT_NEAR(-ut * res, tilt, tol);  // the unit's tilt is positive up
  }
  // Twenty more joint states (a third of a second).
  void settle() {
    const int n = joint_msgs_ + 20;
    ASSERT_TRUE(waitFor([&] { return joint_msgs_ >= n; }, 5.0));
  }
  void command(double pan, double tilt) {
    auto m = boost::make_shared<sensor_msgs::JointState>();
    m->header.stamp = ros::Time::now();
    m->name = {"ptu_pan", "ptu_tilt"};
    m->position = {pan, tilt};
    pub_cmd_.publish(m);
  }

  ros::NodeHandle nh_;
  std::unique_ptr<stm::PtySimulatorServer> server_;
  ros::Subscriber sub_joints_, sub_diag_;
  ros::Publisher pub_imu_, pub_cmd_;
  std::thread imu_thread_;
  std::atomic<bool> stop_imu_{false}, imu_on_{false}, bad_imu_{false}, no_orientation_{false};
  std::atomic<double> pitch_{0.0};
  std::unique_ptr<tf2_ros::Buffer> tf_;
  std::unique_ptr<tf2_ros::TransformListener> listener_;
  sensor_msgs::JointStateConstPtr joints_;
  int joint_msgs_ = 0, diag_msgs_ = 0, level_ = -1;
  double last_joint_steady_ = 0.0;  // when the last joint state arrived (steady clock, as the simulator)
  std::string message_;
  std::map<std::string, std::string> diag_;
};

TEST_F(PtuSimulatedUnit, CompensatesFollowsCommandsAndSurvivesAPowerCycle) {
  // The nodelet started before the unit exists: it reports the link down and keeps retrying.
  ASSERT_TRUE(waitFor([this] { return diag_msgs_ > 0 && diag_["link"] == "down"; }, 20.0)) << message_;
  EXPECT_EQ(level_, diagnostic_msgs::DiagnosticStatus::ERROR);
  EXPECT_EQ(joint_msgs_, 0);

  ASSERT_TRUE(server_->start()) << server_->error();
  ASSERT_TRUE(waitFor([this] { return joint_msgs_ > 10; }, 15.0)) << "no joint states after the unit appeared";

  // No IMU yet: the nominal joints (55 deg gaze = 25 deg tilt on the 30 deg mount), with a warning.
  ASSERT_TRUE(waitFor([this] { return jointsAt(0.0, 25.0 * kDeg, 0.2 * kDeg); }, 10.0));
  ASSERT_TRUE(waitFor([this] { return diag_["link"] == "connected" && diag_["mode"] == "holding"; }, 5.0));
  EXPECT_EQ(level_, diagnostic_msgs::DiagnosticStatus::WARN) << message_;

  // Body pitched 6 deg nose up: the head tilts 6 deg further down to keep the gaze.
  pitch_ = -6.0 * kDeg;
  imu_on_ = true;
  ASSERT_TRUE(waitFor([this] { return jointsAt(0.0, 31.0 * kDeg, 0.2 * kDeg); }, 10.0))
      << "tilt " << (joints_ ? joints_->position[1] / kDeg : NAN) << " deg";
  ASSERT_TRUE(waitFor([this] { return diag_["mode"] == "compensating"; }, 5.0));
  expectUnitAt(0.0, 31.0 * kDeg, 0.5 * kDeg);
  // The joints as tf, for the rest of the pipeline.
  ASSERT_TRUE(waitFor([this] { return tf_->canTransform("ptu_base_link", "ptu_tilt_link", ros::Time(0)); }, 5.0));
  const auto tf = tf_->lookupTransform("ptu_pan_link", "ptu_tilt_link", ros::Time(0));
  EXPECT_NEAR(2.0 * std::asin(tf.transform.rotation.y), 31.0 * kDeg, 0.3 * kDeg);

  // NaN in the orientation: dropped and counted; the loop keeps running (on the last good attitude, then,
  // past imu_timeout, on the nominal joints).
  bad_imu_ = true;
  ASSERT_TRUE(waitFor([this] { return diagNumber("bad imu messages") > 5; }, 5.0));
  bad_imu_ = false;
  const int before = joint_msgs_;
  ASSERT_TRUE(waitFor([&] { return joint_msgs_ > before + 10; }, 5.0));

  // Manual positioning suspends compensation.
  command(0.5, 0.2);
  ASSERT_TRUE(waitFor([this] { return jointsAt(0.5, 0.2, 0.005); }, 10.0));
  ASSERT_TRUE(waitFor([this] { return diag_["mode"] == "manual"; }, 5.0));
  settle();  // and it stays there: no overshoot past the target
  EXPECT_TRUE(jointsAt(0.5, 0.2, 0.005));
  expectUnitAt(0.5, 0.2, 0.005);
  // Out of range: clamped to the unit's limits (pan 159 deg, tilt 47 deg down), never refused by it.
  command(4.0, 2.0);
  ASSERT_TRUE(waitFor([this] { return jointsAt(159.0 * kDeg, 47.0 * kDeg, 0.2 * kDeg); }, 10.0))
      << (joints_ ? joints_->position[0] / kDeg : NAN) << " " << (joints_ ? joints_->position[1] / kDeg : NAN);
  EXPECT_EQ(diagNumber("error replies"), 0.0);
  command(0.0, 0.3);
  ASSERT_TRUE(waitFor([this] { return jointsAt(0.0, 0.3, 0.005); }, 10.0));

  // The unit is power-cycled: the link goes down, comes back, and the limits are read again.
  server_->stop();
  ASSERT_TRUE(waitFor([this] { return diag_["link"] == "down"; }, 10.0));
  EXPECT_EQ(level_, diagnostic_msgs::DiagnosticStatus::ERROR);
  ASSERT_TRUE(server_->start()) << server_->error();
  ASSERT_TRUE(waitFor([this] { return diag_["link"] == "connected" && diagNumber("reconnects") >= 1.0; }, 15.0))
      << message_;
  // It came back at home (0, 0); once the manual hold has expired, compensation drives it back to the gaze.
  ASSERT_TRUE(waitFor([this] { return diag_["mode"] == "compensating"; }, 10.0));
  ASSERT_TRUE(waitFor([this] { return jointsAt(0.0, 31.0 * kDeg, 0.2 * kDeg); }, 10.0));
  expectUnitAt(0.0, 31.0 * kDeg, 0.5 * kDeg);

  // The unit itself is power-cycled, its serial line staying up (as the independent simulator does it):
  // 3 s unpowered, then its 6 s power-up reset; the head must answer again within 2 s of the reset's end.
  const double reset_end = server_->powerCycle(3.0, 6.0);
  ASSERT_TRUE(waitFor([this] { return stm::steadySeconds() - last_joint_steady_ > 1.0; }, 10.0))
      << "joint states went on while the unit was unpowered";
  ASSERT_TRUE(waitFor([&] { return last_joint_steady_ > reset_end; }, 20.0)) << message_;
  const double recovery_s = last_joint_steady_ - reset_end;
  std::printf("PTU back %.2f s after the end of its power-up reset\n", recovery_s);
  RecordProperty("power_up_recovery_s", std::to_string(recovery_s));
  EXPECT_LT(recovery_s, 2.0);
  ASSERT_TRUE(waitFor([this] { return jointsAt(0.0, 31.0 * kDeg, 0.2 * kDeg); }, 10.0)) << "the gaze again";
  std::printf("error replies after the power cycle: %.0f\n", diagNumber("error replies"));

  // The IMU stops: after its timeout the head holds the nominal joints.
  imu_on_ = false;
  ASSERT_TRUE(waitFor([this] { return diag_["mode"] == "holding"; }, 15.0));
  ASSERT_TRUE(waitFor([this] { return jointsAt(0.0, 25.0 * kDeg, 0.2 * kDeg); }, 10.0));
  EXPECT_EQ(diag_["attitude from"], "IMU orientation");

  // An IMU that gives rates and accelerations only (orientation covariance[0] = -1): the attitude from its
  // accelerometer (stm::AttitudeFilter) compensates the same pitch.
  no_orientation_ = true;
  imu_on_ = true;
  ASSERT_TRUE(waitFor([this] { return diag_["mode"] == "compensating"; }, 10.0)) << message_;
  ASSERT_TRUE(waitFor([this] { return jointsAt(0.0, 31.0 * kDeg, 0.2 * kDeg); }, 10.0))
      << "tilt " << (joints_ ? joints_->position[1] / kDeg : NAN) << " deg";
  ASSERT_TRUE(waitFor([this] { return diag_["attitude from"] == "gyro and accelerometer (attitude filter)"; }, 5.0))
      << diag_["attitude from"];
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "ptu_simulated_unit");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
