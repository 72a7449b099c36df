// Checks the pipeline on real stereo (EuRoC V1_01's first 95 frames, converted by stm_dataset_to_bag and
// replayed): depth on every pair at a useful density, every frame the mapping takes tracked, the still
// camera near its first pose, and the map levelled from the accelerometer (the bag's IMU has no orientation).
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "wait_for.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace {

using stm::test::waitFor;

TEST(EurocReplay, DepthTrackingStillnessAndLevelling) {
  ros::NodeHandle nh, pnh("~");
  int min_frames = 40;
  double min_density = 0.5, max_move_m = 0.008, max_turn_deg = 0.25, wait_s = 240.0;
  pnh.param("min_frames", min_frames, min_frames);
  pnh.param("min_density", min_density, min_density);
  pnh.param("max_move_m", max_move_m, max_move_m);
  pnh.param("max_turn_deg", max_turn_deg, max_turn_deg);
  pnh.param("wait_s", wait_s, wait_s);

  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> density;
  int lost = 0, odom = 0;
  double last_pose_wall = 0.0;
  std::map<std::string, std::string> diag;
  ros::Subscriber s1 = nh.subscribe<geometry_msgs::PoseStamped>("mapping/pose", 200, [&](const geometry_msgs::PoseStampedConstPtr& m) {
    poses.push_back(stm::fromPoseMsg(m->pose));
    last_pose_wall = ros::WallTime::now().toSec();
  });
  ros::Subscriber s2 = nh.subscribe<nav_msgs::Odometry>("mapping/odometry", 200, [&](const nav_msgs::OdometryConstPtr& m) {
    ++odom;
    lost += m->pose.covariance[0] < 0.0;
  });
  ros::Subscriber s3 = nh.subscribe<sensor_msgs::Image>("stereo/depth", 200, [&](const sensor_msgs::ImageConstPtr& m) {
    const float* z = reinterpret_cast<const float*>(m->data.data());
    const size_t n = static_cast<size_t>(m->width) * m->height;
    size_t valid = 0;
    for (size_t i = 0; i < n && i * 4 < m->data.size(); ++i) valid += std::isfinite(z[i]) && z[i] > 0.0f;
    density.push_back(static_cast<double>(valid) / n);
  });
  ros::Subscriber s4 = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& s : m->status)
      if (s.name.find("mapping") != std::string::npos)
        for (const auto& kv : s.values) diag[kv.key] = kv.value;
  });
  ASSERT_TRUE(waitFor([&] { return static_cast<int>(poses.size()) >= min_frames; }, wait_s))
      << "only " << poses.size() << " poses on mapping/pose";
  // The rest of the bag: until no pose came for 2 s.
  ASSERT_TRUE(waitFor([&] { return ros::WallTime::now().toSec() - last_pose_wall > 2.0; }, 60.0));
  ASSERT_TRUE(waitFor([&] { return !diag.empty(); }, 10.0));

  double max_t = 0.0, max_r = 0.0;
  for (const Eigen::Isometry3d& T : poses) {
    const Eigen::Isometry3d d = poses.front().inverse() * T;
    max_t = std::max(max_t, d.translation().norm());
    max_r = std::max(max_r, Eigen::AngleAxisd(d.linear()).angle() * 180.0 / M_PI);
  }
  std::sort(density.begin(), density.end());
  const double median_density = density.empty() ? 0.0 : density[density.size() / 2];
  std::printf("EuRoC replay: %zu depth frames, median density %.2f; %zu poses, %d of %d lost; still camera moved at "
              "most %.2f mm and %.3f deg; levelled from: %s (roll, pitch %s deg)\n",
              density.size(), median_density, poses.size(), lost, odom, 1000 * max_t, max_r,
              diag["levelled from"].c_str(), diag["levelling roll, pitch (deg)"].c_str());
  EXPECT_GT(median_density, min_density);
  EXPECT_EQ(lost, 0);
  EXPECT_LT(max_t, max_move_m);
  EXPECT_LT(max_r, max_turn_deg);
  EXPECT_EQ(diag["map levelled by the IMU"], "yes");
  EXPECT_NE(diag["levelled from"].find("accelerometer"), std::string::npos) << diag["levelled from"];
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "euroc_checker");
  return RUN_ALL_TESTS();
}
