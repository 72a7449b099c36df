// Checks the stereo nodelet on a synthetic bag: published depth against ground_truth/depth (median relative
// error at 1-2 m within ~max_median_relative_error), and zero copy to the sink nodelet in the same manager.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Int32MultiArray.h>
#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

namespace {

TEST(StereoNodeletOnBag, DepthMatchesGroundTruthAndReachesNodeletsWithoutCopy) {
  ros::NodeHandle nh, pnh("~");
  int min_frames = 20;
  double max_err = 0.01;
  pnh.param("min_frames", min_frames, 20);
  pnh.param("max_median_relative_error", max_err, 0.01);
  std::map<ros::Time, sensor_msgs::ImageConstPtr> truth, estimate;
  int sink_received = 0, sink_shared = 0;
  ros::Subscriber s1 = nh.subscribe<sensor_msgs::Image>("ground_truth/depth", 50,
                                                        [&](const sensor_msgs::ImageConstPtr& m) { truth[m->header.stamp] = m; });
  ros::Subscriber s2 = nh.subscribe<sensor_msgs::Image>("stereo/depth", 50,
                                                        [&](const sensor_msgs::ImageConstPtr& m) { estimate[m->header.stamp] = m; });
  ros::Subscriber s3 = nh.subscribe<std_msgs::Int32MultiArray>("zero_copy/report", 10,
                                                               [&](const std_msgs::Int32MultiArrayConstPtr& m) {
                                                                 sink_received = m->data[0];
                                                                 sink_shared = m->data[1];
                                                               });
  auto matched = [&] {
    int n = 0;
    for (const auto& e : estimate) n += truth.count(e.first);
    return n;
  };
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(120.0);
  // The sink's shared count needs the audit compiled in (stm::kZeroCopyAudit; scripts/run_tests.sh).
  const int sink_needed = stm::kZeroCopyAudit ? min_frames : 0;
  while (ros::ok() && (matched() < min_frames || sink_received < sink_needed) && ros::WallTime::now() < deadline)
    ros::spinOnce(), ros::WallDuration(0.01).sleep();
  ASSERT_GE(matched(), min_frames) << "depth frames matched to ground truth";

  std::vector<double> frame_medians, densities;
  for (const auto& e : estimate) {
    const auto t = truth.find(e.first);
    if (t == truth.end()) continue;
    const cv::Mat z = cv_bridge::toCvShare(e.second)->image, zt = cv_bridge::toCvShare(t->second)->image;
    ASSERT_EQ(e.second->encoding, "32FC1") << "REP-118 depth in metres";
    ASSERT_EQ(z.size(), zt.size());
    std::vector<double> rel;
    int gt = 0;
    for (int v = 0; v < z.rows; ++v)
      for (int u = 0; u < z.cols; ++u) {
        const float g = zt.at<float>(v, u);
        if (!(g >= 1.0f && g <= 2.0f)) continue;
        ++gt;
        if (std::isfinite(z.at<float>(v, u))) rel.push_back(std::abs(z.at<float>(v, u) - g) / g);
      }
    ASSERT_GT(gt, 10000);
    ASSERT_GT(rel.size(), 0.8 * gt) << "depth density at 1-2 m";
    densities.push_back(static_cast<double>(rel.size()) / gt);
    std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
    frame_medians.push_back(rel[rel.size() / 2]);
  }
  std::sort(frame_medians.begin(), frame_medians.end());
  std::sort(densities.begin(), densities.end());
  std::printf("stereo on the bag: %zu frames; median relative depth error at 1-2 m %.4f (worst frame %.4f), "
              "density there %.3f (median)\n",
              frame_medians.size(), frame_medians[frame_medians.size() / 2], frame_medians.back(),
              densities[densities.size() / 2]);
  EXPECT_LE(frame_medians[frame_medians.size() / 2], max_err) << "median over frames of the median relative error";
  EXPECT_LE(frame_medians.back(), 2 * max_err) << "worst frame";
  if (stm::kZeroCopyAudit) {
    EXPECT_GE(sink_received, min_frames);
    EXPECT_EQ(sink_shared, sink_received) << "stereo/depth was copied on its way to a nodelet of the same manager";
  }
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "stereo_bag_checker");
  return RUN_ALL_TESTS();
}
