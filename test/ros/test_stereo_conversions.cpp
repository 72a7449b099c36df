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

TEST(StereoConversions, BinningAndRoiAreFoldedIntoTheImagesCalibration) {
  // A 1280x960 sensor calibrated at full resolution (plumb_bob, a rectifying R, P with a baseline), its
  // images published 2x2-binned: the image's K and P are image_geometry's.
  sensor_msgs::CameraInfo full = info(900.0, 650.0, 470.0, -900.0 * 0.12);
  full.width = 1280;
  full.height = 960;
  full.D = {-0.2, 0.05, 0.001, -0.0005, 0.0};
  const double a = 1.0 * M_PI / 180.0;
  full.R = {std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a)};
  full.P[2] = 640.0;
  sensor_msgs::CameraInfo binned = full, out;
  binned.binning_x = binned.binning_y = 2;
  std::string why;
  ASSERT_TRUE(imageCameraInfo(binned, &out, &why)) << why;
  image_geometry::PinholeCameraModel model;
  ASSERT_TRUE(model.fromCameraInfo(binned));
  EXPECT_EQ(cv::Size(static_cast<int>(out.width), static_cast<int>(out.height)), model.reducedResolution());
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(out.K[i], model.intrinsicMatrix().val[i], 1e-12) << "K[" << i << "]";
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(out.P[i], model.projectionMatrix().val[i], 1e-12) << "P[" << i << "]";
  EXPECT_EQ(out.binning_x, 0u);
  StereoCamera cam;
  sensor_msgs::CameraInfo left = binned, left_out;
  left.P[3] = 0.0;
  ASSERT_TRUE(imageCameraInfo(left, &left_out, &why));
  ASSERT_TRUE(stereoCameraFromInfo(left_out, out, &cam, &why)) << why;
  EXPECT_NEAR(cam.baseline_m, 0.12, 1e-12) << "the baseline does not change with binning";
  EXPECT_NEAR(cam.left.fx, 450.0, 1e-12);

  // A 640x480 ROI at (320, 200) of the full image: the rectified crop is the full rectified image's crop
  // at the same place (where its pixels come from inside the crop).
  cv::Mat raw(960, 1280, CV_8UC1);
  for (int y = 0; y < raw.rows; ++y)
    for (int x = 0; x < raw.cols; ++x)
      raw.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(128 + 60 * std::sin(x / 7.0) + 50 * std::cos(y / 11.0));
  sensor_msgs::CameraInfo roi = full;
  roi.roi.x_offset = 320;
  roi.roi.y_offset = 200;
  roi.roi.width = 640;
  roi.roi.height = 480;
  ASSERT_TRUE(imageCameraInfo(roi, &out, &why)) << why;
  ASSERT_EQ(out.width, 640u);
  StereoRectifier whole, crop;
  const CameraCalibration c_full = calibrationFromInfo(full), c_crop = calibrationFromInfo(out);
  ASSERT_TRUE(whole.setCalibration(c_full, c_full, &why)) << why;
  ASSERT_TRUE(crop.setCalibration(c_crop, c_crop, &why)) << why;
  cv::Mat rect_full, rect_crop, unused;
  whole.rectify(raw, raw, rect_full, unused);
  const cv::Rect r(320, 200, 640, 480);
  crop.rectify(raw(r).clone(), raw(r).clone(), rect_crop, unused);
  cv::Mat diff;
  cv::absdiff(rect_full(r)(cv::Rect(40, 40, 560, 400)), rect_crop(cv::Rect(40, 40, 560, 400)), diff);
  double worst = 0.0;
  cv::minMaxLoc(diff, nullptr, &worst);
  EXPECT_LE(worst, 1.0) << "grey levels, the interior of the crop";

  // Refused: a ROI past the image, a binning that leaves no pixel.
  sensor_msgs::CameraInfo bad = roi;
  bad.roi.x_offset = 700;
  EXPECT_FALSE(imageCameraInfo(bad, &out, &why));
  EXPECT_NE(why.find("lies outside its 1280x960"), std::string::npos) << why;
  bad = full;
  bad.binning_x = 4096;
  EXPECT_FALSE(imageCameraInfo(bad, &out, &why));
  EXPECT_NE(why.find("leaves no pixel"), std::string::npos) << why;
  // None of either: copied.
  ASSERT_TRUE(imageCameraInfo(full, &out, &why));
  EXPECT_EQ(out.width, full.width);
  EXPECT_EQ(out.K, full.K);
}

TEST(StereoConversions, ACameraRegionSmallerThanTheCalibrationIsItsTopLeftCrop) {
  // The capture asks its cameras for a region from (0, 0): a 640x480 region of a camera calibrated at
  // 1280x960 is published with that crop as the ROI, which the stereo nodelet folds in (the same K, the
  // published size); the calibrated size is left as it is, a larger image too, an uncalibrated camera
  // gets the image's size.
  sensor_msgs::CameraInfo full = info(900.0, 650.0, 470.0, 0.0);
  full.width = 1280;
  full.height = 960;
  sensor_msgs::CameraInfo region = cameraInfoForRegion(full, 640, 480), out;
  EXPECT_EQ(region.roi.x_offset, 0u);
  EXPECT_EQ(region.roi.width, 640u);
  EXPECT_EQ(region.roi.height, 480u);
  std::string why;
  ASSERT_TRUE(imageCameraInfo(region, &out, &why)) << why;
  EXPECT_EQ(out.width, 640u);
  EXPECT_EQ(out.height, 480u);
  EXPECT_EQ(out.K, full.K);
  EXPECT_EQ(cameraInfoForRegion(full, 1280, 960).roi.width, 0u) << "the calibrated size";
  EXPECT_EQ(cameraInfoForRegion(full, 2000, 960).roi.width, 0u) << "larger: left to the stereo nodelet to refuse";
  sensor_msgs::CameraInfo none;
  const sensor_msgs::CameraInfo uncalibrated = cameraInfoForRegion(none, 640, 480);
  EXPECT_EQ(uncalibrated.width, 640u);
  EXPECT_EQ(uncalibrated.roi.width, 0u);
}

}  // namespace
}  // namespace stm
