// Checks the mapping nodelet on a synthetic bag played through the whole pipeline (stereo -> kinfu in one
// manager): the camera trajectory against ground truth (ATE, first pose aligned), tf agreeing with
// mapping/pose, the fused surface against the scene's true heights, and zero copy of the depth frames.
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
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include "wait_for.h"
#include "stereo_terrain_mapping/core/common/trajectory_io.h"
#include "stereo_terrain_mapping/core/synthetic/terrain_scene.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

namespace {

using stm::test::waitFor;

TEST(KinfuBag, TrajectorySurfaceTfAndZeroCopy) {
  ros::NodeHandle nh, pnh("~");
  int min_frames = 30;
  double max_ate_m = 0.02, max_surface_err_m = 0.01, min_tracked = 0.9;
  std::string scene_name = "stairs";
  pnh.param("min_frames", min_frames, min_frames);
  pnh.param("max_ate_m", max_ate_m, max_ate_m);
  pnh.param("max_median_surface_error_m", max_surface_err_m, max_surface_err_m);
  pnh.param("min_tracked_fraction", min_tracked, min_tracked);
  pnh.param<std::string>("scene", scene_name, scene_name);
  double wait_s = 240.0;  // for min_frames poses: the bag is rendered first, then played
  pnh.param("wait_s", wait_s, wait_s);

  std::vector<stm::StampedPose> estimate, truth;
  std::map<uint64_t, bool> lost;
  std::map<std::string, std::string> diag;
  sensor_msgs::PointCloud2ConstPtr surface;
  tf2_ros::Buffer tf_buffer(ros::Duration(60.0));
  tf2_ros::TransformListener listener(tf_buffer, nh);
  ros::Subscriber s1 = nh.subscribe<geometry_msgs::PoseStamped>("mapping/pose", 200, [&](const geometry_msgs::PoseStampedConstPtr& m) {
    estimate.push_back({m->header.stamp.toSec(), stm::fromPoseMsg(m->pose)});
  });
  ros::Subscriber s2 = nh.subscribe<geometry_msgs::PoseStamped>("ground_truth/camera_pose", 200, [&](const geometry_msgs::PoseStampedConstPtr& m) {
    truth.push_back({m->header.stamp.toSec(), stm::fromPoseMsg(m->pose)});
  });
  ros::Subscriber s3 = nh.subscribe<nav_msgs::Odometry>("mapping/odometry", 200, [&](const nav_msgs::OdometryConstPtr& m) {
    lost[m->header.stamp.toNSec()] = m->pose.covariance[0] < 0.0;
  });
  ros::Subscriber s4 = nh.subscribe<sensor_msgs::PointCloud2>("mapping/surface", 5, [&](const sensor_msgs::PointCloud2ConstPtr& m) {
    surface = m;
  });
  ros::Subscriber s5 = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& s : m->status)
      if (s.name.find("mapping") != std::string::npos)
        for (const auto& kv : s.values) diag[kv.key] = kv.value;
  });

  ASSERT_TRUE(waitFor([&] { return static_cast<int>(estimate.size()) >= min_frames; }, wait_s))
      << "only " << estimate.size() << " poses on mapping/pose";
  ASSERT_TRUE(waitFor([&] { return surface && !diag.empty(); }, 30.0));

  std::vector<stm::StampedPose> est_m, truth_m;
  stm::matchByStamp(estimate, truth, 1e-4, &est_m, &truth_m);
  ASSERT_GE(static_cast<int>(est_m.size()), min_frames);
  const double ate = stm::trajectoryRmseFirstAligned(est_m, truth_m);
  int tracked = 0;
  for (const auto& kv : lost) tracked += !kv.second;
  std::printf("kinfu on the %s bag: %zu poses, ATE %.2f mm, %d of %zu tracked, last frame %s ms\n", scene_name.c_str(),
              est_m.size(), 1000.0 * ate, tracked, lost.size(), diag["last frame ms"].c_str());
  EXPECT_LT(ate, max_ate_m);
  EXPECT_GE(tracked, min_tracked * lost.size());

  // tf's chain map -> ... -> camera agrees with the published pose.
  const stm::StampedPose& last = est_m.back();
  const ros::Time t_last(last.t);
  ASSERT_TRUE(tf_buffer.canTransform("map", "camera_left_optical_frame", t_last, ros::Duration(5.0)));
  const Eigen::Isometry3d T_tf = stm::fromTransformMsg(
      tf_buffer.lookupTransform("map", "camera_left_optical_frame", t_last).transform);
  EXPECT_LT((T_tf.translation() - last.pose.translation()).norm(), 1e-3);

  // The surface, moved into the scene's frame with the pose estimate's partner in truth, lies on the
  // terrain: median height error over its points.
  std::vector<stm::StampedPose> one{{surface->header.stamp.toSec(), Eigen::Isometry3d::Identity()}}, e1, t1;
  for (const auto& e : est_m)
    if (std::fabs(e.t - one[0].t) < 1e-4) one[0].pose = e.pose;
  stm::matchByStamp(one, truth, 1e-4, &e1, &t1);
  ASSERT_EQ(t1.size(), 1u);
  const Eigen::Isometry3d T_world_map = t1[0].pose * e1[0].pose.inverse();
  stm::SceneConfig scene_config;
  scene_config.type = stm::sceneTypeFromString(scene_name);
  const stm::TerrainScene scene(scene_config);
  std::vector<double> err;
  for (sensor_msgs::PointCloud2ConstIterator<float> x(*surface, "x"), y(*surface, "y"), z(*surface, "z"); x != x.end();
       ++x, ++y, ++z) {
    if (!std::isfinite(*x)) continue;  // the surface is organised: pixels where the ray missed are NaN
    const Eigen::Vector3d p = T_world_map * Eigen::Vector3d(*x, *y, *z);
    err.push_back(std::fabs(p.z() - scene.height(p.x(), p.y())));
  }
  ASSERT_GT(err.size(), 10000u);
  std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
  std::printf("surface: %zu points, median height error %.2f mm\n", err.size(), 1000.0 * err[err.size() / 2]);
  EXPECT_LT(err[err.size() / 2], max_surface_err_m);

  // Depth reached the mapping as the stereo nodelet's own objects.
  if (stm::kZeroCopyAudit) {  // the count exists only with the audit compiled in (scripts/run_tests.sh)
    EXPECT_GT(std::stoi(diag["zero-copy depth frames"]), 0);
    EXPECT_EQ(diag["zero-copy depth frames"], diag["frames"]);
  }
  // The bag's gyro (imu/data in base_link), through tf to the camera, seeded ICP on every frame but the first.
  EXPECT_GE(std::stoi(diag["frames with an IMU prior"]) + 1, std::stoi(diag["frames"]));
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "kinfu_bag_checker");
  return RUN_ALL_TESTS();
}
