// launch/robot.launch really starts: capture (Aravis' in-process fake cameras), PTU (against
// stm_ptu_simulator on a pseudo-terminal), stereo, mapping and terrain in one manager, robot_state_publisher
// on the head's URDF. Checks that image pairs, depth and joint states flow, that the head's tf comes from the
// joint states, and that /diagnostics_agg shows the Capture and PTU groups.
#include <cmath>
#include <set>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "wait_for.h"

namespace {

using stm::test::waitFor;

TEST(RobotLaunch, EveryStageRunsInOneManager) {
  ros::NodeHandle nh;
  int left = 0, right = 0, depth = 0, joints = 0;
  ros::Time last_left, last_right;
  std::set<std::string> groups;
  auto s1 = nh.subscribe<sensor_msgs::Image>("stereo/left/image_raw", 5, [&](const sensor_msgs::ImageConstPtr& m) { ++left; last_left = m->header.stamp; });
  auto s2 = nh.subscribe<sensor_msgs::Image>("stereo/right/image_raw", 5, [&](const sensor_msgs::ImageConstPtr& m) { ++right; last_right = m->header.stamp; });
  auto s3 = nh.subscribe<sensor_msgs::Image>("stereo/depth", 5, [&](const sensor_msgs::ImageConstPtr&) { ++depth; });
  auto s4 = nh.subscribe<sensor_msgs::JointState>("ptu/joint_states", 5, [&](const sensor_msgs::JointStateConstPtr& m) {
    if (m->position.size() == 2) ++joints;
  });
  auto s5 = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics_agg", 5, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& st : m->status) groups.insert(st.name);
  });
  ASSERT_TRUE(waitFor([&] { return left >= 10 && right >= 10; }, 60.0)) << left << " left, " << right << " right images";
  ASSERT_TRUE(waitFor([&] { return depth >= 3; }, 30.0)) << depth << " depth images";
  ASSERT_TRUE(waitFor([&] { return joints >= 20; }, 30.0)) << joints << " joint states";
  ASSERT_TRUE(waitFor([&] { return groups.count("/Capture") && groups.count("/PTU") && groups.count("/Stereo"); }, 30.0))
      << groups.size() << " groups in /diagnostics_agg";
  // The head's tf, static and moving, from the URDF and ptu/joint_states (robot_state_publisher; the PTU
  // nodelet's own tf is off): base_link reaches both optical frames, 12 cm apart.
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  std::string why;
  ASSERT_TRUE(waitFor([&] {
    return buffer.canTransform("base_link", "camera_left_optical_frame", ros::Time(0), &why) &&
           buffer.canTransform("base_link", "camera_right_optical_frame", ros::Time(0), &why);
  }, 30.0)) << why;
  const auto l = buffer.lookupTransform("base_link", "camera_left_optical_frame", ros::Time(0)).transform.translation;
  const auto r = buffer.lookupTransform("base_link", "camera_right_optical_frame", ros::Time(0)).transform.translation;
  EXPECT_NEAR(std::hypot(l.x - r.x, l.y - r.y, l.z - r.z), 0.12, 1e-6);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "robot_launch_smoke");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
