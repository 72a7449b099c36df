// Checks the pipeline under overload (a synthetic bag replayed faster than the stages can take it): every
// frame the mapping takes is tracked, the trajectory stays within max_ate_m of the truth, and the median
// wall-clock latency from an image reaching the pipeline to the cost map made from it stays within the
// sum of the stages' median times plus one camera period (plus slack_ms): latest-wins hand-over, no stale
// queue. Stage times come from the nodelets' diagnostics ("last frame ms", "last update ms").
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "wait_for.h"
#include "stereo_terrain_mapping/core/common/trajectory_io.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace {

using stm::test::waitFor;

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(Overload, EveryTakenFrameTrackedAndLatencyBoundedByWork) {
  ros::NodeHandle nh, pnh("~");
  int bag_frames = 90, min_frames = 10;
  double max_ate_m = 0.03, rate = 3.0, camera_hz = 15.0, slack_ms = 10.0, wait_s = 240.0;
  pnh.param("bag_frames", bag_frames, bag_frames);
  pnh.param("min_frames", min_frames, min_frames);
  pnh.param("max_ate_m", max_ate_m, max_ate_m);
  pnh.param("rate", rate, rate);
  pnh.param("camera_hz", camera_hz, camera_hz);
  pnh.param("slack_ms", slack_ms, slack_ms);
  pnh.param("wait_s", wait_s, wait_s);

  std::vector<stm::StampedPose> estimate, truth;
  std::map<uint64_t, bool> lost;
  std::map<uint64_t, double> image_wall;  // stamp -> wall time the image reached the pipeline
  std::vector<double> latencies_ms;
  std::map<std::string, std::vector<double>> stage_ms;
  std::map<std::string, std::vector<double>> wait_ms;  // hand-over wait of the input each stage took last
  std::map<std::string, double> stage_count;  // the stage's processed count at its last report
  std::map<std::string, std::string> mapping_diag;
  double last_pose_wall = 0.0;
  ros::Subscriber s1 = nh.subscribe<geometry_msgs::PoseStamped>("mapping/pose", 500, [&](const geometry_msgs::PoseStampedConstPtr& m) {
    estimate.push_back({m->header.stamp.toSec(), stm::fromPoseMsg(m->pose)});
    last_pose_wall = ros::WallTime::now().toSec();
  });
  ros::Subscriber s2 = nh.subscribe<geometry_msgs::PoseStamped>("ground_truth/camera_pose", 500, [&](const geometry_msgs::PoseStampedConstPtr& m) {
    truth.push_back({m->header.stamp.toSec(), stm::fromPoseMsg(m->pose)});
  });
  ros::Subscriber s3 = nh.subscribe<nav_msgs::Odometry>("mapping/odometry", 500, [&](const nav_msgs::OdometryConstPtr& m) {
    lost[m->header.stamp.toNSec()] = m->pose.covariance[0] < 0.0;
  });
  ros::Subscriber s4 = nh.subscribe<sensor_msgs::Image>("stereo/left/image_raw", 500, [&](const sensor_msgs::ImageConstPtr& m) {
    image_wall[m->header.stamp.toNSec()] = ros::WallTime::now().toSec();
  });
  ros::Subscriber s5 = nh.subscribe<nav_msgs::OccupancyGrid>("terrain/cost_map", 500, [&](const nav_msgs::OccupancyGridConstPtr& m) {
    const auto it = image_wall.find(m->header.stamp.toNSec());
    if (it != image_wall.end()) latencies_ms.push_back(1e3 * (ros::WallTime::now().toSec() - it->second));
  });
  ros::Subscriber s6 = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 200, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& s : m->status) {
      // A stage's time is sampled only when it processed something since its last report: diagnostics come
      // on a wall-clock timer, and after the bag the last frame's time would repeat until the test ends.
      std::string stage, key, count_key;
      if (s.name.find("stereo") != std::string::npos) stage = "stereo", key = "last frame ms", count_key = "pairs processed";
      else if (s.name.find("mapping") != std::string::npos) stage = "mapping", key = "last frame ms", count_key = "frames";
      else if (s.name.find("terrain") != std::string::npos) stage = "terrain", key = "last update ms", count_key = "updates";
      else continue;
      double ms = 0.0, count = -1.0, wait = -1.0;
      for (const auto& kv : s.values) {
        if (stage == "mapping") mapping_diag[kv.key] = kv.value;
        if (kv.key == key) ms = std::stod(kv.value);
        if (kv.key == count_key) count = std::stod(kv.value);
        if (kv.key == "hand-over wait, last input (ms)") wait = std::stod(kv.value);
      }
      if (ms > 0.0 && count > stage_count[stage]) stage_ms[stage].push_back(ms);
      if (wait >= 0.0 && count > stage_count[stage]) wait_ms[stage].push_back(wait);
      stage_count[stage] = std::max(stage_count[stage], count);
    }
  });

  // The whole bag is played (its last truth pose seen), then the pipeline has gone quiet for 2 s.
  ASSERT_TRUE(waitFor([&] { return static_cast<int>(truth.size()) >= bag_frames; }, wait_s))
      << "only " << truth.size() << " of " << bag_frames << " ground-truth poses: the bag did not play";
  ASSERT_TRUE(waitFor([&] { return ros::WallTime::now().toSec() - last_pose_wall > 2.0; }, 60.0));

  std::vector<stm::StampedPose> est_m, truth_m;
  stm::matchByStamp(estimate, truth, 1e-4, &est_m, &truth_m);
  ASSERT_GE(static_cast<int>(est_m.size()), min_frames) << "the mapping took too few frames to judge";
  const double ate = stm::trajectoryRmseFirstAligned(est_m, truth_m);
  int tracked = 0;
  for (const auto& kv : lost) tracked += !kv.second;
  const double bound_ms = median(stage_ms["stereo"]) + median(stage_ms["mapping"]) + median(stage_ms["terrain"]) +
                          1e3 / (camera_hz * rate) + slack_ms;
  std::printf("overload at %.1fx: mapping took %zu of %d frames, %d tracked, ATE %.2f mm; model updates skipped %s, "
              "stale frames dropped by the mapping %s\n",
              rate, est_m.size(), bag_frames, tracked, 1000.0 * ate,
              mapping_diag["model updates skipped (behind)"].c_str(),
              mapping_diag["stale inputs dropped (a newer one came first)"].c_str());
  std::printf("stage medians: stereo %.1f, mapping %.1f, terrain %.1f ms; latency image -> cost map median %.1f ms over "
              "%zu maps, bound %.1f ms\n",
              median(stage_ms["stereo"]), median(stage_ms["mapping"]), median(stage_ms["terrain"]),
              median(latencies_ms), latencies_ms.size(), bound_ms);
  std::printf("hand-over waits (median): stereo %.1f, mapping %.1f, terrain %.1f ms\n", median(wait_ms["stereo"]),
              median(wait_ms["mapping"]), median(wait_ms["terrain"]));
  for (const auto& kv : mapping_diag)  // how the frames were tracked: for telling a slow machine from a bug
    if (kv.first.find("guess") != std::string::npos || kv.first.find("prior") != std::string::npos ||
        kv.first.find("missing tf") != std::string::npos || kv.first.find("levelled") != std::string::npos)
      std::printf("mapping: %s = %s\n", kv.first.c_str(), kv.second.c_str());
  EXPECT_EQ(tracked, static_cast<int>(lost.size())) << "frames the mapping took but did not track";
  EXPECT_LT(ate, max_ate_m);
  ASSERT_GE(latencies_ms.size(), 5u) << "too few cost maps to judge the latency";
  ASSERT_FALSE(std::isnan(bound_ms)) << "a stage reported no time in its diagnostics";
  EXPECT_LT(median(latencies_ms), bound_ms);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "overload_checker");
  return RUN_ALL_TESTS();
}
