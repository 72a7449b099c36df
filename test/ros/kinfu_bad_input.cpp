// Bad input to the mapping nodelet, one case at a time, each followed by a good frame that must still be
// tracked: a wrong encoding, a size mismatch, an uncalibrated camera_info, all-NaN depth, camera_info
// changing mid-run, time going backwards; and the services' path guard. The nodelet runs with
// base_frame "" (a bare depth camera: map is the first camera frame), fed a room corner rendered exactly.
#include <cstdio>
#include <functional>
#include <map>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>

#include "../core/analytic_depth_scene.h"
#include "wait_for.h"
#include "stereo_terrain_mapping/SaveWorld.h"
#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace {

using stm::test::AnalyticScene;

class KinfuBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    pub_depth_ = nh_.advertise<sensor_msgs::Image>("stereo/depth", 5);
    pub_info_ = nh_.advertise<sensor_msgs::CameraInfo>("stereo/left/camera_info", 5);
    sub_pose_ = nh_.subscribe<geometry_msgs::PoseStamped>("mapping/pose", 20, [this](const geometry_msgs::PoseStampedConstPtr& m) {
      poses_[m->header.stamp.toNSec()] = stm::fromPoseMsg(m->pose);
    });
    sub_odom_ = nh_.subscribe<nav_msgs::Odometry>("mapping/odometry", 20, [this](const nav_msgs::OdometryConstPtr& m) {
      lost_flag_[m->header.stamp.toNSec()] = m->pose.covariance[0] < 0.0;
    });
    sub_diag_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 20,
                                                                [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
      for (const auto& s : m->status)
        if (s.name.find("mapping") != std::string::npos)
          for (const auto& kv : s.values) counters_[kv.key] = kv.value;
    });
    ASSERT_TRUE(waitFor([this] {
      return pub_depth_.getNumSubscribers() > 0 && pub_info_.getNumSubscribers() > 0 &&
             sub_pose_.getNumPublishers() > 0 && sub_odom_.getNumPublishers() > 0;
    })) << "the mapping nodelet and this test never connected";
    camera_.width = 320;
    camera_.height = 240;
    camera_.fx = camera_.fy = 262.5;
    camera_.cx = 159.5;
    camera_.cy = 119.5;
    scene_ = stm::test::roomCornerScene();
  }

  bool waitFor(const std::function<bool()>& done, double timeout_s = 20.0) { return stm::test::waitFor(done, timeout_s); }
  int counter(const std::string& key) { return counters_.count(key) ? std::stoi(counters_[key]) : 0; }
  bool waitCounter(const std::string& key, int at_least) {
    return waitFor([&] { return counter(key) >= at_least; });
  }

  ros::Time next() { return stamp_ = stamp_ + ros::Duration(0.05); }

  sensor_msgs::CameraInfo info(const stm::PinholeCamera& c, const ros::Time& t) {
    stm::StereoCamera sc;
    sc.left = c;
    return stm::toCameraInfo(sc, false, "camera_left_optical_frame", t);
  }

  void publish(const cv::Mat& depth, const std::string& encoding, const sensor_msgs::CameraInfo& ci, const ros::Time& t) {
    sensor_msgs::CameraInfo c = ci;
    c.header.stamp = t;
    pub_info_.publish(c);
    pub_depth_.publish(stm::toImageMsg(depth, encoding, "camera_left_optical_frame", t));
  }

  // The camera `x_m` to the right of where it started; returns the pose the nodelet published for it.
  Eigen::Isometry3d frameAt(double x_m, const stm::PinholeCamera& cam, bool* tracked) {
    const ros::Time t = next();
    const Eigen::Isometry3d T = stm::transformFromXyzRpy(Eigen::Vector3d(x_m, 0, 0), Eigen::Vector3d::Zero());
    publish(scene_.render(cam, T), "32FC1", info(cam, t), t);
    EXPECT_TRUE(waitFor([&] { return poses_.count(t.toNSec()) && lost_flag_.count(t.toNSec()); }))
        << "no pose for the frame at " << t.toSec();
    *tracked = lost_flag_.count(t.toNSec()) && !lost_flag_[t.toNSec()];
    return poses_.count(t.toNSec()) ? poses_[t.toNSec()] : Eigen::Isometry3d::Identity();
  }

  void expectTrackedAt(double x_m, double expected_x_m, const char* when) {
    bool tracked = false;
    const Eigen::Isometry3d pose = frameAt(x_m, camera_, &tracked);
    EXPECT_TRUE(tracked) << when;
    // 4 mm: ICP on these 320x240 frames is good to about 2 mm; a pose held instead of tracked is 10 mm off.
    EXPECT_NEAR(pose.translation().x(), expected_x_m, 0.004) << when;
    EXPECT_NEAR(pose.translation().y(), 0.0, 0.004) << when;
  }

  ros::NodeHandle nh_;
  ros::Publisher pub_depth_, pub_info_;
  ros::Subscriber sub_pose_, sub_odom_, sub_diag_;
  std::map<uint64_t, Eigen::Isometry3d> poses_;
  std::map<uint64_t, bool> lost_flag_;
  std::map<std::string, std::string> counters_;
  stm::PinholeCamera camera_;
  AnalyticScene scene_;
  ros::Time stamp_{1000.0};
};

TEST_F(KinfuBadInput, EveryBadFrameIsDroppedOrHeldAndTrackingGoesOn) {
  expectTrackedAt(0.0, 0.0, "first frame");
  expectTrackedAt(0.01, 0.01, "second frame");

  // A colour image on the depth topic.
  cv::Mat rgb(camera_.height, camera_.width, CV_8UC3, cv::Scalar(1, 2, 3));
  ros::Time t = next();
  publish(rgb, "rgb8", info(camera_, t), t);
  EXPECT_TRUE(waitCounter("dropped: encoding", 1));
  expectTrackedAt(0.02, 0.02, "after a wrong encoding");

  // Depth smaller than its camera_info says.
  t = next();
  publish(cv::Mat(120, 160, CV_32FC1, cv::Scalar(1.0f)), "32FC1", info(camera_, t), t);
  EXPECT_TRUE(waitCounter("dropped: size mismatch", 1));
  expectTrackedAt(0.03, 0.03, "after a size mismatch");

  // An uncalibrated camera (all-zero K and P).
  t = next();
  sensor_msgs::CameraInfo zero = info(camera_, t);
  zero.K.fill(0.0);
  zero.P.fill(0.0);
  publish(scene_.render(camera_, Eigen::Isometry3d::Identity()), "32FC1", zero, t);
  EXPECT_TRUE(waitCounter("dropped: camera_info", 1));
  expectTrackedAt(0.04, 0.04, "after an uncalibrated camera_info");

  // 16-bit millimetres (REP-118) are taken as well.
  {
    t = next();
    const Eigen::Isometry3d T = stm::transformFromXyzRpy(Eigen::Vector3d(0.05, 0, 0), Eigen::Vector3d::Zero());
    cv::Mat mm;
    scene_.render(camera_, T).convertTo(mm, CV_16UC1, 1000.0);
    publish(mm, "16UC1", info(camera_, t), t);
    ASSERT_TRUE(waitFor([&] { return poses_.count(t.toNSec()) && lost_flag_.count(t.toNSec()); }));
    EXPECT_FALSE(lost_flag_[t.toNSec()]);
    EXPECT_NEAR(poses_[t.toNSec()].translation().x(), 0.05, 0.004);
  }

  // All-NaN depth: a pose is still published (held), flagged lost; the next good frame tracks.
  t = next();
  publish(cv::Mat(camera_.height, camera_.width, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN())),
          "32FC1", info(camera_, t), t);
  ASSERT_TRUE(waitFor([&] { return lost_flag_.count(t.toNSec()) > 0; }));
  EXPECT_TRUE(lost_flag_[t.toNSec()]);
  EXPECT_NEAR(poses_[t.toNSec()].translation().x(), 0.05, 0.004) << "the pose is held";
  expectTrackedAt(0.06, 0.06, "after an all-NaN frame");

  // camera_info changes mid-run (another focal length): the map restarts, so the pose starts again at the
  // origin even though the camera is 7 cm from where the first map began.
  stm::PinholeCamera zoomed = camera_;
  zoomed.fx = zoomed.fy = 300.0;
  bool tracked = false;
  Eigen::Isometry3d pose = frameAt(0.07, zoomed, &tracked);
  EXPECT_TRUE(waitCounter("reinitialised (camera_info changed)", 1));
  EXPECT_TRUE(tracked);
  EXPECT_LT(pose.translation().norm(), 1e-6);
  pose = frameAt(0.08, zoomed, &tracked);
  EXPECT_TRUE(tracked);
  EXPECT_NEAR(pose.translation().x(), 0.01, 0.004) << "the new map tracks with the new intrinsics";

  // The same stamp again (a message delivered twice): dropped and counted; the map goes on, no restart.
  const ros::Time repeated = stamp_;
  publish(scene_.render(zoomed, stm::transformFromXyzRpy(Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d::Zero())), "32FC1",
          info(zoomed, repeated), repeated);
  EXPECT_TRUE(waitCounter("repeated or out-of-order stamps dropped", 1));
  pose = frameAt(0.09, zoomed, &tracked);
  EXPECT_TRUE(tracked);
  EXPECT_NEAR(pose.translation().x(), 0.02, 0.004) << "the repeat neither restarted the map nor moved it";
  EXPECT_EQ(counter("time jumps"), 0);

  // Time going backwards (a looped bag): the map restarts at the origin.
  stamp_ = ros::Time(900.0);
  pose = frameAt(0.05, zoomed, &tracked);
  EXPECT_TRUE(waitCounter("time jumps", 1));
  EXPECT_LT(pose.translation().norm(), 1e-6);
  pose = frameAt(0.06, zoomed, &tracked);
  EXPECT_TRUE(tracked);
  EXPECT_NEAR(pose.translation().x(), 0.01, 0.004);
}

TEST_F(KinfuBadInput, SaveWorldWritesOnlyInsideTheOutputFolder) {
  bool tracked = false;
  for (int k = 0; k < 3; ++k) frameAt(0.005 * k, camera_, &tracked);  // the world keeps voxels seen twice
  ros::ServiceClient save = nh_.serviceClient<stereo_terrain_mapping::SaveWorld>("kinfu/save_world");
  ASSERT_TRUE(save.waitForExistence(ros::Duration(20.0)));
  std::string output_dir;
  ASSERT_TRUE(ros::param::get("kinfu/output_dir", output_dir));
  for (const char* bad : {"../escape.bt", "/tmp/absolute.bt", "a/../../escape.bt"}) {
    stereo_terrain_mapping::SaveWorld srv;
    srv.request.filename = bad;
    ASSERT_TRUE(save.call(srv));
    EXPECT_FALSE(srv.response.success) << bad;
    EXPECT_NE(srv.response.message.find("refused"), std::string::npos) << srv.response.message;
  }
  stereo_terrain_mapping::SaveWorld ok;
  ok.request.filename = "runs/world.bt";
  ASSERT_TRUE(save.call(ok));
  EXPECT_TRUE(ok.response.success) << ok.response.message;
  EXPECT_EQ(ok.response.path.rfind(output_dir, 0), 0u) << ok.response.path;
  FILE* f = std::fopen(ok.response.path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  std::fseek(f, 0, SEEK_END);
  EXPECT_GT(std::ftell(f), 100);
  std::fclose(f);

  ros::ServiceClient reset = nh_.serviceClient<std_srvs::Trigger>("kinfu/reset");
  std_srvs::Trigger trigger;
  ASSERT_TRUE(reset.call(trigger));
  EXPECT_TRUE(trigger.response.success);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "kinfu_bad_input");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
