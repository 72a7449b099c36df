// The stereo pair from camera_info as image_geometry reads it: baseline and the principal points'
// difference (a pair rectified without zero disparity at infinity), and depth from disparity that agrees
// with image_geometry::StereoCameraModel::getZ.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <image_geometry/stereo_camera_model.h>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace stm {
namespace {

sensor_msgs::CameraInfo info(double fx, double cx, double cy, double Tx) {
  sensor_msgs::CameraInfo c;
  c.width = 640;
  c.height = 480;
  c.K = {fx, 0, cx, 0, fx, cy, 0, 0, 1};
  c.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  c.P = {fx, 0, cx, Tx, 0, fx, cy, 0, 0, 0, 1, 0};
  c.distortion_model = "plumb_bob";
  c.D = {0, 0, 0, 0, 0};
  return c;
}

TEST(StereoConversions, PrincipalPointDifferenceAndDepthAsImageGeometryHasThem) {
  const double fx = 450.0, b = 0.11;
  const sensor_msgs::CameraInfo l = info(fx, 330.0, 240.0, 0.0), r = info(fx, 318.5, 240.0, -fx * b);
  StereoCamera cam;
  std::string why;
  ASSERT_TRUE(stereoCameraFromInfo(l, r, &cam, &why)) << why;
  EXPECT_NEAR(cam.baseline_m, b, 1e-12);
  EXPECT_NEAR(cam.doffs_px, 11.5, 1e-12);
  image_geometry::StereoCameraModel model;
  ASSERT_TRUE(model.fromCameraInfo(l, r));
  cv::Mat disparity(1, 4, CV_32FC1), depth;
  const float d[4] = {20.0f, 45.5f, 11.0f, std::nanf("")};
  for (int i = 0; i < 4; ++i) disparity.at<float>(0, i) = d[i];
  disparityToDepth(disparity, cam.left.fx, cam.baseline_m, depth, cam.doffs_px);
  EXPECT_NEAR(depth.at<float>(0, 0), model.getZ(20.0), 1e-4);
  EXPECT_NEAR(depth.at<float>(0, 1), model.getZ(45.5), 1e-4);
  EXPECT_TRUE(std::isnan(depth.at<float>(0, 2)));  // d - doffs <= 0: behind the camera, no depth
  EXPECT_TRUE(std::isnan(depth.at<float>(0, 3)));
  EXPECT_NEAR(cam.depthFromDisparity(20.0), model.getZ(20.0), 1e-9);
  EXPECT_NEAR(cam.disparityFromDepth(model.getZ(20.0)), 20.0, 1e-9);
}

}  // namespace
}  // namespace stm
