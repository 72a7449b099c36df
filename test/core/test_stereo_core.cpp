// Stereo core: matcher accuracy against StereoBM and against the synthetic ground truth, sub-pixel,
// the paper's hole filler, the speckle filter, rectification and parameter repair.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/common/simd_targets.h"
#include "stereo_terrain_mapping/core/common/speckle_filter.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/disparity_metrics.h"
#include "stereo_terrain_mapping/core/stereo/opencv_matchers.h"
#include "stereo_terrain_mapping/core/stereo/stereo_datasets.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"

extern std::string g_data_dir;

namespace stm {
namespace {

const float kNan = std::numeric_limits<float>::quiet_NaN();

TEST(StereoConfigRepair, ForcesOddWindowInRangeAndDisparitiesToSixteen) {
  StereoConfig c;
  c.window_size = 8;
  c.num_disparities = 50;
  c.min_disparity = -3;
  c.repair();
  EXPECT_EQ(c.window_size, 9);
  EXPECT_EQ(c.num_disparities, 64);
  EXPECT_EQ(c.min_disparity, 0);
  c.window_size = 40;
  c.repair();
  EXPECT_EQ(c.window_size, 21);
  c.window_size = 2;
  c.repair();
  EXPECT_EQ(c.window_size, 5);
}

// On Middlebury our matcher must beat StereoBM's bad-1.0 at equal or higher density.
TEST(StereoAccuracy, BeatsStereoBmOnEveryMiddleburyScene) {
  std::vector<StereoSample> scenes;
  ASSERT_NO_THROW(scenes = loadMiddlebury(g_data_dir)) << "data dir " << g_data_dir;
  ASSERT_EQ(scenes.size(), 4u);
  for (const StereoSample& s : scenes) {
    StereoConfig c;
    c.min_disparity = s.min_disparity;
    c.num_disparities = s.num_disparities;
    c.temporal_fill = false;
    cv::Mat ours, bm;
    StereoPipeline(c).process(s.left, s.right, ours);
    OpenCvMatcher(OpenCvMatcher::Kind::kBm, c).compute(s.left, s.right, bm);
    const DisparityScore so = scoreDisparity(ours, s.truth), sb = scoreDisparity(bm, s.truth);
    ASSERT_GT(so.gt_pixels, 50000) << s.name;
    EXPECT_LT(so.bad1, sb.bad1) << s.name << ": ours " << so.bad1 << ", StereoBM " << sb.bad1;
    EXPECT_GE(so.density, sb.density) << s.name;
    EXPECT_LT(so.bad2, 0.30) << s.name;
  }
}

class SyntheticStereoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SequenceConfig c;
    c.scene.type = SceneType::kRocks;
    c.scene.x_max_m = 5.0;
    c.num_frames = 4;
    seq_ = new SyntheticSequence(c);
  }
  static void TearDownTestSuite() {
    delete seq_;
    seq_ = nullptr;
  }
  static SyntheticSequence* seq_;
};
SyntheticSequence* SyntheticStereoTest::seq_ = nullptr;

// The paper's accuracy on its own kind of scene: textured ground at 1-2 m.
TEST_F(SyntheticStereoTest, QuarterPixelDisparityAndOnePercentDepthAtOneToTwoMetres) {
  const StereoCamera cam = seq_->stereoCamera();
  StereoPipeline pipeline;  // defaults: 10..74 px, window 9
  cv::Mat disparity, depth;
  for (int k = 0; k < 3; ++k) {
    const StereoFrame f = seq_->renderFrame(k);
    pipeline.process(f.left, f.right, disparity);
    disparityToDepth(disparity, cam.left.fx, cam.baseline_m, depth);
    std::vector<double> d_err, z_rel;
    int gt = 0;
    // Left of min + num - 1 = 73 px the right image cannot hold every candidate: that band is invalid by
    // design (as in StereoBM), and density is judged where a match is possible.
    const int band = pipeline.config().min_disparity + pipeline.config().num_disparities - 1;
    for (int v = 0; v < f.depth.rows; ++v)
      for (int u = 0; u < band; ++u) ASSERT_TRUE(std::isnan(disparity.at<float>(v, u))) << u << " " << v;
    for (int v = 0; v < f.depth.rows; ++v)
      for (int u = band; u < f.depth.cols; ++u) {
        const float z_gt = f.depth.at<float>(v, u);
        if (!(z_gt >= 1.0f && z_gt <= 2.0f)) continue;
        ++gt;
        const float d = disparity.at<float>(v, u);
        if (std::isnan(d)) continue;
        d_err.push_back(std::abs(d - cam.disparityFromDepth(z_gt)));
        z_rel.push_back(std::abs(depth.at<float>(v, u) - z_gt) / z_gt);
      }
    ASSERT_GT(gt, 100000);
    EXPECT_GT(static_cast<double>(d_err.size()) / gt, 0.9) << "density at 1-2 m, frame " << k;
    std::nth_element(d_err.begin(), d_err.begin() + d_err.size() / 2, d_err.end());
    std::nth_element(z_rel.begin(), z_rel.begin() + z_rel.size() / 2, z_rel.end());
    EXPECT_LE(d_err[d_err.size() / 2], 0.25) << "median |d - d_gt|, frame " << k;
    EXPECT_LE(z_rel[z_rel.size() / 2], 0.01) << "median relative depth error, frame " << k;
  }
}

// Sub-pixel: a texture shifted by a known fractional disparity is recovered to better than 1/4 px.
TEST(StereoSubpixel, RecoversFractionalShiftsBetterThanQuarterPixel) {
  cv::Mat base(120, 400, CV_32FC1);
  cv::RNG rng(42);
  rng.fill(base, cv::RNG::NORMAL, 128, 40);
  cv::GaussianBlur(base, base, cv::Size(0, 0), 1.2);
  for (double shift : {20.0, 20.25, 20.5, 20.75, 33.4}) {
    cv::Mat left8, right8;
    base.convertTo(left8, CV_8UC1);
    const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, -shift, 0, 1, 0);  // right(x) = left(x + shift)
    cv::Mat right;
    cv::warpAffine(base, right, M, base.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
    right.convertTo(right8, CV_8UC1);
    for (SubpixelMethod method : {SubpixelMethod::kEquiangular, SubpixelMethod::kParabola}) {
      StereoConfig c;
      c.subpixel = method;
      c.temporal_fill = false;
      StereoPipeline p(c);
      cv::Mat d;
      p.process(left8, right8, d);
      std::vector<double> err;
      for (int y = 10; y < 110; ++y)
        for (int x = 120; x < 390; ++x)
          if (!std::isnan(d.at<float>(y, x))) err.push_back(std::abs(d.at<float>(y, x) - shift));
      ASSERT_GT(err.size(), 20000u);
      std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
      EXPECT_LT(err[err.size() / 2], 0.125) << "shift " << shift << " method " << static_cast<int>(method);
    }
  }
}

TEST(StereoMatcher, OptionalChecksOnlyRemovePixels) {
  std::vector<StereoSample> scenes = loadMiddlebury(g_data_dir);
  const StereoSample& s = scenes[2];  // teddy
  StereoConfig c;
  c.min_disparity = 0;
  c.num_disparities = 64;
  c.median_fill = c.temporal_fill = false;
  c.speckle_window_size = 0;
  cv::Mat plain, checked;
  SadMatcher m(c);
  cv::Mat l, r;
  StereoPipeline(c).process(s.left, s.right, plain);
  c.left_right_check = true;
  c.uniqueness_ratio = 10;
  StereoPipeline(c).process(s.left, s.right, checked);
  const DisparityScore a = scoreDisparity(plain, s.truth), b = scoreDisparity(checked, s.truth);
  EXPECT_LT(b.density, a.density - 0.05) << "the checks must reject something";
  EXPECT_LT(b.mae, a.mae) << "and what they reject must be mostly wrong";
}

TEST(DisparityHoleFilling, TemporalThenMedianAsThePaperWrites) {
  cv::Mat d(5, 5, CV_32FC1, cv::Scalar(10.0f));
  d.at<float>(2, 2) = kNan;                 // one hole in a valid neighbourhood: median fill
  d.at<float>(0, 0) = kNan;                 // a corner hole with 3 valid neighbours: stays a hole
  d.at<float>(4, 4) = kNan;                 // a hole where the previous frame was valid: temporal fill
  d.at<float>(4, 3) = 12.0f;
  cv::Mat prev(5, 5, CV_32FC1, cv::Scalar(kNan));
  prev.at<float>(4, 4) = 7.5f;
  cv::Mat a = d.clone();
  fillDisparityHoles(a, prev, true, true);
  EXPECT_FLOAT_EQ(a.at<float>(2, 2), 10.0f);
  EXPECT_TRUE(std::isnan(a.at<float>(0, 0)));
  EXPECT_FLOAT_EQ(a.at<float>(4, 4), 7.5f);
  cv::Mat b = d.clone();
  fillDisparityHoles(b, prev, false, true);  // temporal off: the corner-like (4,4) has 3 valid neighbours
  EXPECT_TRUE(std::isnan(b.at<float>(4, 4)));
  cv::Mat c = d.clone();
  fillDisparityHoles(c, prev, true, false);  // median off
  EXPECT_TRUE(std::isnan(c.at<float>(2, 2)));
}

TEST(DisparitySpeckles, RemovesSmallRegionsKeepsLargeOnes) {
  cv::Mat d(60, 60, CV_32FC1, cv::Scalar(20.0f));
  d(cv::Rect(10, 10, 3, 3)).setTo(40.0f);  // 9-pixel speckle
  d(cv::Rect(30, 30, 20, 20)).setTo(30.0f);  // 400-pixel region
  SpeckleScratch scratch;
  EXPECT_EQ(removeSpeckles(&d, 100, 1.0f, &scratch), 9);
  EXPECT_TRUE(std::isnan(d.at<float>(11, 11)));
  EXPECT_FLOAT_EQ(d.at<float>(40, 40), 30.0f);
  EXPECT_FLOAT_EQ(d.at<float>(0, 0), 20.0f);
}

TEST(DisparitySpeckles, RemovesExactlyWhatCvFilterSpecklesRemoves) {
  // Patchy random disparities on OpenCV's 1/16 px grid (so both see the same values), holes included:
  // regions of every size and shape, joined and split by the difference rule. With 4 threads the rows are
  // labelled in 3 bands and joined along 2 seams; with 1, in one band. 333 columns, no multiple of the run
  // masks' 64-pixel words or of any vector width; the trials take the CPU's Highway targets in turn (the
  // masks' kernel), so AVX2's and SSE4's code is checked on an AVX-512 machine too.
  cv::RNG rng(7);
  const int threads_before = cv::getNumThreads();
  const std::vector<std::string> targets = simdTargets();
  for (size_t trial = 0; trial < std::max<size_t>(6, targets.size()); ++trial) {
    ASSERT_TRUE(limitSimd(targets[trial % targets.size()]));
    SCOPED_TRACE(targets[trial % targets.size()]);
    cv::setNumThreads(trial % 2 ? 1 : 4);
    cv::Mat coarse(30, 40, CV_32FC1), d;
    rng.fill(coarse, cv::RNG::UNIFORM, 10.0, 14.0);
    cv::resize(coarse, d, cv::Size(333, 241), 0, 0, cv::INTER_NEAREST);
    cv::Mat noise(d.size(), CV_32FC1);
    rng.fill(noise, cv::RNG::UNIFORM, -0.6, 0.6);
    d += noise;
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x) {
        float& v = d.at<float>(y, x);
        v = rng.uniform(0.0, 1.0) < 0.1 ? kNan : std::round(v * 16.0f) / 16.0f;
      }
    cv::Mat fixed(d.size(), CV_16SC1);
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x)
        fixed.at<int16_t>(y, x) = std::isnan(d.at<float>(y, x)) ? -1 : static_cast<int16_t>(d.at<float>(y, x) * 16.0f);
    cv::filterSpeckles(fixed, -1, 60, 16.0);
    SpeckleScratch scratch;
    const int removed = removeSpeckles(&d, 60, 1.0f, &scratch);
    int expected_removed = 0, mismatches = 0;
    for (int y = 0; y < d.rows; ++y)
      for (int x = 0; x < d.cols; ++x) {
        const bool cv_invalid = fixed.at<int16_t>(y, x) == -1;
        mismatches += cv_invalid != std::isnan(d.at<float>(y, x));
        expected_removed += cv_invalid;
      }
    EXPECT_EQ(mismatches, 0) << "trial " << trial;
    EXPECT_GT(removed, 400) << "trial " << trial;  // the test has speckles to remove (0.5 % of the pixels)
    EXPECT_LT(expected_removed, d.rows * d.cols / 2);  // and large regions to keep
  }
  resetSimd();
  cv::setNumThreads(threads_before);
}

TEST(DisparityToDepth, ZIsFocalTimesBaselineOverDisparityNanWhereInvalid) {
  cv::Mat d = (cv::Mat_<float>(1, 3) << 48.0f, kNan, 0.0f);
  cv::Mat z;
  disparityToDepth(d, 400.0, 0.12, z);
  EXPECT_FLOAT_EQ(z.at<float>(0, 0), 1.0f);
  EXPECT_TRUE(std::isnan(z.at<float>(0, 1)));
  EXPECT_TRUE(std::isnan(z.at<float>(0, 2)));
}

TEST(StereoRectifier, PassesRectifiedInputThroughAndRemapsDistortedInput) {
  CameraCalibration l;
  l.size = cv::Size(64, 48);
  l.K = cv::Matx33d(40, 0, 31.5, 0, 40, 23.5, 0, 0, 1);
  l.P = cv::Matx34d(40, 0, 31.5, 0, 0, 40, 23.5, 0, 0, 0, 1, 0);
  CameraCalibration r = l;
  r.P(0, 3) = -40 * 0.12;
  StereoRectifier rect;
  ASSERT_TRUE(rect.setCalibration(l, r));
  EXPECT_TRUE(rect.passthrough());
  cv::Mat a(48, 64, CV_8UC1, cv::Scalar(1)), b = a.clone(), ra, rb;
  rect.rectify(a, b, ra, rb);
  EXPECT_EQ(ra.data, a.data) << "no copy for rectified input";
  l.D = (cv::Mat_<double>(1, 5) << -0.2, 0.05, 0, 0, 0);
  ASSERT_TRUE(rect.setCalibration(l, r));
  EXPECT_FALSE(rect.passthrough());
  EXPECT_EQ(rect.mapComputations(), 1);
  ASSERT_TRUE(rect.setCalibration(l, r));
  EXPECT_EQ(rect.mapComputations(), 1) << "maps are computed once per calibration change";
  rect.rectify(a, b, ra, rb);
  EXPECT_NE(ra.data, a.data);
  CameraCalibration zero = l;
  zero.K = cv::Matx33d::zeros();
  EXPECT_FALSE(rect.setCalibration(zero, r));
}

TEST(StereoRectifier, AnEquidistantLensIsRemappedWithItsOwnModel) {
  // A fisheye camera (512x512, f 190 px, TUM-VI-like k1..k4) sees bright dots up to 45 deg off its
  // axis, drawn where the equidistant model puts them. Rectified to a pinhole camera (f 150 px), each dot
  // must lie at its pinhole projection. The radial-tangential model with the same coefficients (what
  // camera_info's plumb_bob would make of them) puts the outer dots pixels away.
  CameraCalibration fish;
  fish.size = cv::Size(512, 512);
  fish.K = cv::Matx33d(190.0, 0, 255.5, 0, 190.0, 255.5, 0, 0, 1);
  fish.D = (cv::Mat_<double>(1, 4) << 0.0035, 0.0007, -0.002, 0.0002);
  fish.model = lensModelFromName("equidistant");
  fish.P = cv::Matx34d(150.0, 0, 255.5, 0, 0, 150.0, 255.5, 0, 0, 0, 1, 0);
  ASSERT_EQ(fish.model, LensModel::kEquidistant);
  EXPECT_FALSE(fish.isRectified());
  CameraCalibration no_coefficients = fish;
  no_coefficients.D = cv::Mat();
  no_coefficients.P = cv::Matx34d(190.0, 0, 255.5, 0, 0, 190.0, 255.5, 0, 0, 0, 1, 0);
  EXPECT_FALSE(no_coefficients.isRectified()) << "an equidistant lens is no pinhole one, even with k = 0";
  std::vector<cv::Point3d> dots;
  for (double a = -0.9; a <= 0.91; a += 0.3)
    for (double b = -0.9; b <= 0.91; b += 0.3)
      if (std::hypot(a, b) < 1.0) dots.emplace_back(a, b, 1.0);  // up to 45 deg
  std::vector<cv::Point2d> raw;
  cv::fisheye::projectPoints(dots, raw, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), fish.K, fish.D);
  cv::Mat image(fish.size, CV_32FC1, cv::Scalar(0));  // Gaussian dots, sigma 1.2 px, at sub-pixel places
  for (const cv::Point2d& p : raw)
    for (int y = static_cast<int>(p.y) - 5; y <= static_cast<int>(p.y) + 5; ++y)
      for (int x = static_cast<int>(p.x) - 5; x <= static_cast<int>(p.x) + 5; ++x)
        image.at<float>(y, x) += 250.0f * std::exp(-((x - p.x) * (x - p.x) + (y - p.y) * (y - p.y)) / (2 * 1.44));
  cv::Mat raw8;
  image.convertTo(raw8, CV_8UC1);
  // The dots found in a rectified image, against their pinhole projections: the worst distance in px.
  auto worstOffset = [&](const CameraCalibration& c) {
    StereoRectifier rect;
    std::string why;
    EXPECT_TRUE(rect.setCalibration(c, c, &why)) << why;
    cv::Mat l, r;
    rect.rectify(raw8, raw8, l, r);
    double worst = 0.0;
    for (const cv::Point3d& d : dots) {
      const cv::Point2d want(150.0 * d.x / d.z + 255.5, 150.0 * d.y / d.z + 255.5);
      double sw = 0.0, sx = 0.0, sy = 0.0;  // the centroid within 8 px of where the dot should be
      for (int y = static_cast<int>(want.y) - 8; y <= static_cast<int>(want.y) + 8; ++y)
        for (int x = static_cast<int>(want.x) - 8; x <= static_cast<int>(want.x) + 8; ++x) {
          if (x < 0 || y < 0 || x >= l.cols || y >= l.rows) continue;
          const double w = l.at<uint8_t>(y, x) > 20 ? l.at<uint8_t>(y, x) : 0.0;
          sw += w, sx += w * x, sy += w * y;
        }
      worst = std::max(worst, sw > 0.0 ? std::hypot(sx / sw - want.x, sy / sw - want.y) : 99.0);
    }
    return worst;
  };
  CameraCalibration as_plumb_bob = fish;
  as_plumb_bob.model = LensModel::kRadialTangential;
  const double with_model = worstOffset(fish), as_radial_tangential = worstOffset(as_plumb_bob);
  std::printf("dots off their pinhole projection, at most: %.3f px with the equidistant model; as plumb_bob %s\n",
              with_model, as_radial_tangential > 8.0 ? "some not within 8 px" : "within 8 px");
  EXPECT_LT(with_model, 0.25);
  EXPECT_GT(as_radial_tangential, 3.0);
}

TEST(StereoRectifier, RefusesLensModelsAndCoefficientsItCannotUse) {
  CameraCalibration c;
  c.size = cv::Size(64, 48);
  c.K = cv::Matx33d(40, 0, 31.5, 0, 40, 23.5, 0, 0, 1);
  c.P = cv::Matx34d(40, 0, 31.5, 0, 0, 40, 23.5, 0, 0, 0, 1, 0);
  EXPECT_EQ(lensModelFromName(""), LensModel::kRadialTangential);
  EXPECT_EQ(lensModelFromName("plumb_bob"), LensModel::kRadialTangential);
  EXPECT_EQ(lensModelFromName("rational_polynomial"), LensModel::kRadialTangential);
  EXPECT_EQ(lensModelFromName("equidistant"), LensModel::kEquidistant);
  StereoRectifier rect;
  std::string why;
  auto refused = [&](CameraCalibration l) {
    why.clear();
    return !rect.setCalibration(l, c, &why);
  };
  CameraCalibration fov = c;
  fov.model_name = "fov";
  fov.model = lensModelFromName(fov.model_name);
  EXPECT_TRUE(refused(fov));
  EXPECT_NE(why.find("'fov'"), std::string::npos) << why;
  CameraCalibration three = c;
  three.D = (cv::Mat_<double>(1, 3) << 0.1, 0.01, 0.0);
  EXPECT_TRUE(refused(three));
  EXPECT_NE(why.find("3 distortion coefficients"), std::string::npos) << why;
  CameraCalibration fish5 = c;
  fish5.model = LensModel::kEquidistant;
  fish5.D = (cv::Mat_<double>(1, 5) << 0.1, 0.01, 0.0, 0.0, 0.0);
  EXPECT_TRUE(refused(fish5));
  EXPECT_NE(why.find("equidistant"), std::string::npos) << why;
  CameraCalibration nan = c;
  nan.D = (cv::Mat_<double>(1, 5) << 0.1, std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 0.0);
  EXPECT_TRUE(refused(nan));
  EXPECT_NE(why.find("not finite"), std::string::npos) << why;
  for (int n : {4, 5, 8, 12, 14}) {
    CameraCalibration ok = c;
    ok.D = cv::Mat::zeros(1, n, CV_64F);
    ok.D.at<double>(0, 0) = -0.1;
    EXPECT_FALSE(refused(ok)) << n << " coefficients: " << why;
  }
}

}  // namespace
}  // namespace stm
