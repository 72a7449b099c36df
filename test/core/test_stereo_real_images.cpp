// Real images' troubles on the stereo core: saturated windows (an over-exposed window: flat 255 in both
// images, any shift matches), textureless ones, and the two cameras' different gain and offset. Rendered
// synthetic frames with known disparity.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/stereo/edge_prefilter.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/stereo/window_masks.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"

namespace stm {
namespace {

struct Scored {
  double bad1 = 0.0, density = 0.0;
};

// bad-1.0 over the pixels with a true depth (missing counts as bad), and the density of the output.
Scored score(const cv::Mat& disparity, const cv::Mat& depth, double fb, const cv::Rect& roi) {
  int truth = 0, bad = 0, valid = 0;
  for (int y = roi.y; y < roi.y + roi.height; ++y)
    for (int x = roi.x; x < roi.x + roi.width; ++x) {
      const float d = disparity.at<float>(y, x), z = depth.at<float>(y, x);
      valid += std::isfinite(d);
      if (!(z > 0.0f) || !std::isfinite(z)) continue;
      ++truth;
      bad += !std::isfinite(d) || std::fabs(d - fb / z) > 1.0;
    }
  return {truth ? static_cast<double>(bad) / truth : 1.0, static_cast<double>(valid) / roi.area()};
}

class RealImages : public ::testing::Test {
 protected:
  void SetUp() override {
    SequenceConfig sc;
    sc.num_frames = 2;
    const SyntheticSequence seq(sc);
    frame_ = seq.renderFrame(0);
    const StereoCamera cam = seq.stereoCamera();
    fb_ = cam.left.fx * cam.baseline_m;
    // Away from the left band the matcher cannot cover (min + num disparities) and the image border.
    roi_ = cv::Rect(90, 10, frame_.left.cols - 100, frame_.left.rows - 20);
  }
  cv::Mat match(const cv::Mat& left, const cv::Mat& right, const StereoConfig& config = StereoConfig()) {
    StereoPipeline stereo(config);
    cv::Mat disparity;
    stereo.process(left, right, disparity);
    return disparity;
  }
  StereoFrame frame_;
  double fb_ = 0.0;
  cv::Rect roi_;
};

TEST_F(RealImages, NoDepthFromASaturatedWindow) {
  const cv::Rect blown(300, 150, 140, 100);
  cv::Mat left = frame_.left.clone(), right = frame_.right.clone();
  left(blown).setTo(255);
  right(blown - cv::Point(20, 0)).setTo(255);  // the same glare, seen 20 px to the left
  const cv::Rect inner(blown.x + 8, blown.y + 8, blown.width - 16, blown.height - 16);
  StereoConfig off;
  off.saturation_level = 0;
  const Scored unmasked = score(match(left, right, off), frame_.depth, fb_, inner);
  const cv::Mat masked_disparity = match(left, right);
  const Scored masked = score(masked_disparity, frame_.depth, fb_, inner);
  std::printf("saturated window: density %.2f without the mask, %.2f with it\n", unmasked.density, masked.density);
  EXPECT_GT(unmasked.density, 0.2);  // the failure the mask exists for: the matcher returns something there
  EXPECT_EQ(masked.density, 0.0);
  // Elsewhere the mask changes nothing.
  const Scored outside_off = score(match(left, right, off), frame_.depth, fb_, cv::Rect(90, 300, 500, 150));
  const Scored outside_on = score(masked_disparity, frame_.depth, fb_, cv::Rect(90, 300, 500, 150));
  EXPECT_NEAR(outside_on.density, outside_off.density, 1e-9);
}

TEST_F(RealImages, TextureThresholdClearsAFlatPatchOnlyWhenAskedFor) {
  const cv::Rect flat(250, 200, 120, 90);
  cv::Mat left = frame_.left.clone(), right = frame_.right.clone();
  left(flat).setTo(128);
  right(flat - cv::Point(15, 0)).setTo(128);
  const cv::Rect inner(flat.x + 8, flat.y + 8, flat.width - 16, flat.height - 16);
  StereoConfig textured;
  textured.texture_threshold = 2.0;
  const Scored off = score(match(left, right), frame_.depth, fb_, inner);
  const Scored on = score(match(left, right, textured), frame_.depth, fb_, inner);
  std::printf("flat patch: density %.2f without the texture threshold, %.2f with 2 grey levels\n", off.density,
              on.density);
  EXPECT_EQ(on.density, 0.0);
  // Off by default: the rendered texture keeps its depth.
  EXPECT_GT(score(match(frame_.left, frame_.right, textured), frame_.depth, fb_, roi_).density, 0.8);
}

TEST_F(RealImages, GainAndOffsetBetweenTheCamerasAreTolerated) {
  const Scored nominal = score(match(frame_.left, frame_.right), frame_.depth, fb_, roi_);
  for (const double gain : {0.7, 1.0, 1.4})
    for (const double offset : {-25.0, 0.0, 25.0}) {
      cv::Mat right;
      frame_.right.convertTo(right, CV_8U, gain, offset);  // saturates at 0 and 255, as a camera would
      const Scored s = score(match(frame_.left, right), frame_.depth, fb_, roi_);
      std::printf("right gain %.1f offset %+.0f: bad-1.0 %.3f (nominal %.3f), density %.2f\n", gain, offset, s.bad1,
                  nominal.bad1, s.density);
      EXPECT_LT(s.bad1, nominal.bad1 + 0.05) << "gain " << gain << " offset " << offset;
    }
}

// 255 where the disparity was cleared (NaN).
cv::Mat clearedMask(const cv::Mat& disparity) {
  cv::Mat mask(disparity.size(), CV_8UC1);
  for (int y = 0; y < disparity.rows; ++y)
    for (int x = 0; x < disparity.cols; ++x) mask.at<uint8_t>(y, x) = std::isnan(disparity.at<float>(y, x)) ? 255 : 0;
  return mask;
}

TEST(WindowMasks, LookOnlyNearSaturatedPixelsAndClearTheSameAsOverTheWholeImage) {
  // A textured image with a flat saturated patch (a lamp): the mask looks only at the patch's bounding box
  // grown by half a window. It must clear exactly what it clears when the box is the whole image (lone
  // saturated pixels in the middle of each border, whose own windows, even with the border replicated,
  // are 5 of 81 pixels saturated and clear nothing).
  cv::Mat left(120, 160, CV_8UC1);
  cv::RNG rng(5);
  rng.fill(left, cv::RNG::UNIFORM, 0, 200);
  left(cv::Rect(60, 40, 30, 20)).setTo(255);
  left.at<uint8_t>(60, 20) = 252;  // a lone bright pixel beside the patch: in its box, clears nothing
  cv::Mat edges;
  xSobelPrefilter(left, edges, 31);
  const WindowMaskConfig config;
  cv::Mat a, b;
  cv::Mat near = cv::Mat(left.size(), CV_32FC1, cv::Scalar(20.0f));
  const int cleared = maskUnreliableWindows(left, edges, config, &near, &a, &b);
  // The patch's inside, where the window is flat (its edge image's rim is not): 20 x 10 pixels.
  EXPECT_EQ(cleared, 200);
  const cv::Mat cleared_mask = clearedMask(near);
  EXPECT_EQ(cv::countNonZero(cleared_mask(cv::Rect(60, 40, 30, 20))), cleared) << "all of them in the patch";
  cv::Mat borders = left.clone();
  for (const cv::Point& p : {cv::Point(80, 0), cv::Point(80, 119), cv::Point(0, 60), cv::Point(159, 60)})
    borders.at<uint8_t>(p) = 255;
  cv::Mat wide = cv::Mat(left.size(), CV_32FC1, cv::Scalar(20.0f));
  maskUnreliableWindows(borders, edges, config, &wide, &a, &b);
  EXPECT_EQ(cv::countNonZero(clearedMask(wide) != cleared_mask), 0);
  // A lower share and no flatness test: windows centred outside the patch (4 of their 9 columns in it) are
  // cleared too, and still exactly as over the whole image.
  WindowMaskConfig loose = config;
  loose.max_saturated_fraction = 0.3;
  loose.saturated_texture = 1e9;
  cv::Mat loose_near = cv::Mat(left.size(), CV_32FC1, cv::Scalar(20.0f)), loose_wide = loose_near.clone();
  EXPECT_GT(maskUnreliableWindows(left, edges, loose, &loose_near, &a, &b), 20 * 30);
  maskUnreliableWindows(borders, edges, loose, &loose_wide, &a, &b);
  EXPECT_EQ(cv::countNonZero(clearedMask(loose_wide) != clearedMask(loose_near)), 0);
  // Nothing saturated: nothing cleared, the disparity untouched.
  cv::Mat plain = left.clone();
  plain.setTo(100, plain > 200);
  cv::Mat untouched = cv::Mat(left.size(), CV_32FC1, cv::Scalar(20.0f));
  EXPECT_EQ(maskUnreliableWindows(plain, edges, config, &untouched, &a, &b), 0);
  EXPECT_EQ(cv::countNonZero(untouched != 20.0f), 0);
}

}  // namespace
}  // namespace stm
