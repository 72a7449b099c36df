// launch/robot.launch really starts: capture (Aravis' in-process fake cameras), PTU (against
// stm_ptu_simulator on a pseudo-terminal), static tf, stereo, mapping and terrain in one manager. Checks that
// image pairs, depth and joint states flow and that /diagnostics_agg shows the Capture and PTU groups.
#include <set>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>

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
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "robot_launch_smoke");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
