// The stereo pair from camera_info as image_geometry reads it: baseline and the principal points'
// difference (a pair rectified without zero disparity at infinity), and depth from disparity that agrees
// with image_geometry::StereoCameraModel::getZ.
#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <image_geometry/stereo_camera_model.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/image_views.h"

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

TEST(StereoConversions, AFisheyeCameraInfoIsRectifiedAsImageGeometryDoes) {
  // camera_info with distortion_model "equidistant" (k1..k4: a fisheye lens, Kalibr's equidistant) and a
  // rectifying R and P: our rectifier must give the image image_geometry's PinholeCameraModel gives, and
  // refuse a model neither knows rather than take it for plumb_bob.
  sensor_msgs::CameraInfo c = info(190.0, 255.5, 255.5, 0.0);
  c.width = c.height = 512;
  c.distortion_model = "equidistant";
  c.D = {0.0035, 0.0007, -0.002, 0.0002};
  const double a = 3.0 * M_PI / 180.0;  // R: a small turn about y, as a stereo rectification has
  c.R = {std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)};
  c.P = {150.0, 0, 255.5, 0, 0, 150.0, 255.5, 0, 0, 0, 1, 0};
  const CameraCalibration cal = calibrationFromInfo(c);
  EXPECT_EQ(cal.model, LensModel::kEquidistant);
  cv::Mat raw(512, 512, CV_8UC1);  // smooth, so that interpolation differences stay small
  for (int y = 0; y < raw.rows; ++y)
    for (int x = 0; x < raw.cols; ++x)
      raw.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(128 + 60 * std::sin(x / 9.0) + 50 * std::cos(y / 13.0));
  StereoRectifier rect;
  std::string why;
  ASSERT_TRUE(rect.setCalibration(cal, cal, &why)) << why;
  cv::Mat ours, unused;
  rect.rectify(raw, raw, ours, unused);
  image_geometry::PinholeCameraModel model;
  ASSERT_TRUE(model.fromCameraInfo(c));
  cv::Mat theirs;
  model.rectifyImage(raw, theirs, cv::INTER_LINEAR);
  cv::Mat diff;
  cv::absdiff(ours, theirs, diff);
  EXPECT_LT(cv::mean(diff)[0], 0.5) << "mean grey-level difference";
  // Where our rectified pixel comes from, checked against image_geometry's unrectifyPoint at a few pixels
  // near the corners and the centre (through the content: a pixel's grey level matches the raw image's at
  // the point image_geometry names, within the interpolation's rounding).
  for (const cv::Point2d uv : {cv::Point2d(100, 120), cv::Point2d(256, 256), cv::Point2d(400, 380)}) {
    const cv::Point2d src = model.unrectifyPoint(uv);
    cv::Mat sample;
    cv::getRectSubPix(raw, cv::Size(1, 1), cv::Point2f(static_cast<float>(src.x), static_cast<float>(src.y)), sample);
    EXPECT_NEAR(ours.at<uint8_t>(static_cast<int>(uv.y), static_cast<int>(uv.x)), sample.at<uint8_t>(0, 0), 3.0)
        << "at (" << uv.x << ", " << uv.y << ")";
  }
  c.distortion_model = "fov";
  EXPECT_FALSE(rect.setCalibration(calibrationFromInfo(c), calibrationFromInfo(c), &why));
  EXPECT_NE(why.find("'fov'"), std::string::npos) << why;
}

}  // namespace
}  // namespace stm
