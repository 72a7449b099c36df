// The semi-global mode (StereoConfig::matcher = kSemiGlobal) against ground truth: the real pairs (on a
// par with cv::StereoSGBM, better than our SAD everywhere), the synthetic ground's sub-pixel accuracy, the
// cameras' gain and offset, its options and its thread bands.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/simd_targets.h"
#include "stereo_terrain_mapping/core/stereo/disparity_metrics.h"
#include "stereo_terrain_mapping/core/stereo/opencv_matchers.h"
#include "stereo_terrain_mapping/core/stereo/stereo_datasets.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"

extern std::string g_data_dir;

namespace stm {
namespace {

StereoConfig semiGlobal(int min_disparity, int num_disparities) {
  StereoConfig c;
  c.matcher = MatcherType::kSemiGlobal;
  c.min_disparity = min_disparity;
  c.num_disparities = num_disparities;
  c.temporal_fill = false;
  return c;
}

// The Middlebury 2001/2003 scenes, then the KITTI pairs.
std::vector<StereoSample> realPairs() {
  std::vector<StereoSample> scenes = loadMiddlebury(g_data_dir);
  for (const StereoSample& k : loadKitti(g_data_dir)) scenes.push_back(k);
  return scenes;
}

cv::Mat run(const StereoConfig& c, const cv::Mat& left, const cv::Mat& right) {
  cv::Mat d;
  StereoPipeline(c).process(left, right, d);
  return d;
}

// Middlebury 2001/2003 and the KITTI pairs: with every path count bad-1.0 below our SAD's on every scene;
// with 3 and 4 paths below SGBM's (3-way, same range and speckle filter) on each of the seven, with 8
// within 0.04 of it (KITTI 000146: 0.328 against 0.320). Over the seven, 3 and 4 paths are at 0.199 and
// 0.200, 8 paths 0.210, SGBM 0.256 (0.197, 0.197 and 0.204 before the border's uniqueness test,
// sgm_border_uniqueness). Most of the margin is the left border SGBM leaves empty (sgm_left_border);
// without it the means were 0.248, 0.250 and 0.257, with 3 paths above SGBM on KITTI 000045 and 000062.
TEST(SemiGlobalAccuracy, BeatsSadAndSgbmOnEachRealPair) {
  std::vector<StereoSample> scenes;
  ASSERT_NO_THROW(scenes = realPairs()) << "data dir " << g_data_dir;
  ASSERT_EQ(scenes.size(), 7u);
  for (const int paths : {3, 4, 8}) {
    double sum_sgm = 0.0, sum_sgbm = 0.0;
    for (const StereoSample& s : scenes) {
      StereoConfig c = semiGlobal(s.min_disparity, s.num_disparities);
      c.sgm_paths = paths;
      const DisparityScore sgm = scoreDisparity(run(c, s.left, s.right), s.truth);
      c.matcher = MatcherType::kSad;
      const DisparityScore sad = scoreDisparity(run(c, s.left, s.right), s.truth);
      cv::Mat d;
      OpenCvMatcher(OpenCvMatcher::Kind::kSgbm, c).compute(s.left, s.right, d);
      const DisparityScore sgbm = scoreDisparity(d, s.truth);
      ASSERT_GT(sgm.gt_pixels, 50000) << s.name;
      EXPECT_LT(sgm.bad1, sad.bad1) << s.name << ", " << paths << " paths";
      EXPECT_LT(sgm.bad1, sgbm.bad1 + (paths == 8 ? 0.04 : 0.0)) << s.name << ", " << paths << " paths";
      sum_sgm += sgm.bad1;
      sum_sgbm += sgbm.bad1;
    }
    std::printf("%d paths: mean bad-1.0 %.3f, SGBM's %.3f\n", paths, sum_sgm / scenes.size(), sum_sgbm / scenes.size());
    EXPECT_LT(sum_sgm / scenes.size(), sum_sgbm / scenes.size() - 0.04) << paths << " paths";
  }
}

class SemiGlobalSynthetic : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SequenceConfig c;
    c.scene.type = SceneType::kRocks;
    c.scene.x_max_m = 5.0;
    c.num_frames = 2;
    const SyntheticSequence seq(c);
    frame_ = new StereoFrame(seq.renderFrame(0));
    const StereoCamera cam = seq.stereoCamera();
    fb_ = cam.left.fx * cam.baseline_m;
  }
  static void TearDownTestSuite() {
    delete frame_;
    frame_ = nullptr;
  }
  // Median |d - d_gt| and density over the ground at 1-2 m, right of the band no matcher covers.
  static void accuracy(const cv::Mat& d, double* median_error, double* density) {
    std::vector<double> err;
    int gt = 0;
    for (int v = 0; v < d.rows; ++v)
      for (int u = 80; u < d.cols; ++u) {
        const float z = frame_->depth.at<float>(v, u);
        if (!(z >= 1.0f && z <= 2.0f)) continue;
        ++gt;
        if (std::isfinite(d.at<float>(v, u))) err.push_back(std::abs(d.at<float>(v, u) - fb_ / z));
      }
    ASSERT_GT(gt, 100000);
    ASSERT_FALSE(err.empty());
    std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
    *median_error = err[err.size() / 2];
    *density = static_cast<double>(err.size()) / gt;
  }
  // Signed mean of d - d_gt over the ground at 1-2 m in rows [v0, v1), right of the uncovered band, over
  // the pixels off by at most 2 px (the lag, not the outliers); *n: how many.
  static double signedGroundError(const cv::Mat& d, int v0, int v1, int* n) {
    double sum = 0.0;
    *n = 0;
    for (int v = v0; v < v1; ++v)
      for (int u = 80; u < d.cols; ++u) {
        const float z = frame_->depth.at<float>(v, u), x = d.at<float>(v, u);
        if (!(z >= 1.0f && z <= 2.0f) || !std::isfinite(x) || std::abs(x - fb_ / z) > 2.0) continue;
        sum += x - fb_ / z;
        ++*n;
      }
    return sum / std::max(*n, 1);
  }
  static StereoFrame* frame_;
  static double fb_;
};
StereoFrame* SemiGlobalSynthetic::frame_ = nullptr;
double SemiGlobalSynthetic::fb_ = 0.0;

// The robot's ground, slanted in the image: no staircase beyond a quarter pixel with either cost and
// either path count.
TEST_F(SemiGlobalSynthetic, QuarterPixelOnTheGroundWithEveryCostAndPathCount) {
  for (const SgmCost cost : {SgmCost::kEdgeSad, SgmCost::kCensus})
    for (const int paths : {3, 4, 8}) {
      StereoConfig c = semiGlobal(10, 64);
      c.sgm_cost = cost;
      c.sgm_paths = paths;
      double median = 0.0, density = 0.0;
      accuracy(run(c, frame_->left, frame_->right), &median, &density);
      const std::string what = (cost == SgmCost::kCensus ? "census, " : "edge SAD, ") + std::to_string(paths) + " paths";
      EXPECT_LT(median, 0.25) << what;
      EXPECT_GT(density, 0.9) << what;
    }
}

// The right camera's gain and offset: the edge SAD loses little, the census nothing.
TEST_F(SemiGlobalSynthetic, GainAndOffsetBetweenTheCamerasAreTolerated) {
  for (const SgmCost cost : {SgmCost::kEdgeSad, SgmCost::kCensus}) {
    StereoConfig c = semiGlobal(10, 64);
    c.sgm_cost = cost;
    double nominal = 0.0, density = 0.0;
    accuracy(run(c, frame_->left, frame_->right), &nominal, &density);
    for (const double gain : {0.7, 1.4})
      for (const double offset : {-25.0, 25.0}) {
        cv::Mat right;
        frame_->right.convertTo(right, CV_8U, gain, offset);
        double median = 0.0, dens = 0.0;
        accuracy(run(c, frame_->left, right), &median, &dens);
        EXPECT_LT(median, nominal + 0.05) << "gain " << gain << " offset " << offset;
        EXPECT_GT(dens, density - 0.05) << "gain " << gain << " offset " << offset;
      }
  }
}

// Bands: one thread, two and four (warm-up rows) agree on the accuracy with every path count, and without
// sgm_left_border the left band that no full candidate set covers stays invalid.
TEST_F(SemiGlobalSynthetic, ThreadBandsGiveTheSameAccuracy) {
  const int threads = cv::getNumThreads();
  for (const int paths : {3, 4, 8}) {
    std::vector<double> medians;
    for (const int n : {1, 2, 4}) {
      cv::setNumThreads(n);
      StereoConfig c = semiGlobal(10, 64);
      c.sgm_paths = paths;
      c.sgm_left_border = false;
      const cv::Mat d = run(c, frame_->left, frame_->right);
      for (int v = 0; v < d.rows; v += 7)
        for (int u = 0; u < 73; ++u) ASSERT_TRUE(std::isnan(d.at<float>(v, u))) << u << " " << v;
      double median = 0.0, density = 0.0;
      accuracy(d, &median, &density);
      medians.push_back(median);
      EXPECT_GT(density, 0.9) << n << " threads, " << paths << " paths";
    }
    EXPECT_NEAR(medians[1], medians[0], 0.02) << paths << " paths";
    EXPECT_NEAR(medians[2], medians[0], 0.02) << paths << " paths";
  }
  cv::setNumThreads(threads);
}

// The ground, slanted in the image, is where a path's smoothness penalty lags: a path running down the
// image holds the smaller disparities of the rows above it, one running up the larger ones below. With 3
// paths every band must run the same way, or each thread band's half of the image gets the opposite
// bias, a step in the ground at the band's edge. Signed mean error over the ground at 1-2 m, the 16 rows
// above and the 16 below the middle (where two threads split the image), must agree with 1, 2 and 4
// threads.
TEST_F(SemiGlobalSynthetic, NoStepInTheGroundWhereThreadBandsMeet) {
  const int threads = cv::getNumThreads();
  auto signedMean = [&](const cv::Mat& d, int v0, int v1) {
    int n = 0;
    const double mean = signedGroundError(d, v0, v1, &n);
    EXPECT_GT(n, 2000);
    return mean;
  };
  for (const int n : {1, 2, 4}) {
    cv::setNumThreads(n);
    StereoConfig c = semiGlobal(10, 64);
    c.sgm_paths = 3;
    const cv::Mat d = run(c, frame_->left, frame_->right);
    const int mid = d.rows / 2;
    const double above = signedMean(d, mid - 16, mid), below = signedMean(d, mid, mid + 16);
    std::printf("%d threads: signed mean error above the middle %+.3f px, below %+.3f px\n", n, above, below);
    EXPECT_NEAR(above, below, 0.05) << n << " threads";
  }
  cv::setNumThreads(threads);
}

// A lower P1 on the paths between rows (sgm_p1_vertical) lets the path from above follow the ground's
// slant: 3 paths' signed mean error over the ground at 1-2 m, where it lags most, shrinks.
TEST_F(SemiGlobalSynthetic, LowerPenaltyBetweenRowsLagsLessOnTheGround) {
  auto groundLag = [&](const cv::Mat& d) {
    int n = 0;
    const double mean = signedGroundError(d, d.rows / 2, d.rows, &n);
    EXPECT_GT(n, 20000);
    return mean;
  };
  StereoConfig c = semiGlobal(10, 64);
  c.sgm_paths = 3;
  const double same = groundLag(run(c, frame_->left, frame_->right));
  c.sgm_p1_vertical = c.sgm_p1 / 2;
  const double lower = groundLag(run(c, frame_->left, frame_->right));
  std::printf("3 paths, signed mean error over the ground: P1 %d between rows %+.3f px, %d %+.3f px\n", c.sgm_p1, same,
              c.sgm_p1_vertical, lower);
  EXPECT_LT(same, -0.05);  // the lag this option is for
  EXPECT_LT(std::abs(lower), 0.6 * std::abs(same));
}

// The left border, x < min + num - 1, where only the candidates d <= x have a right pixel. On the Middlebury
// pairs, whose truth covers it, most of its visible pixels (true d <= x) get a disparity and few of those
// are wrong; the hidden ones (true d > x, no match in the right image) have nothing to find, and the
// left-right check removes what they take. Measured with 3, 4 and 8 paths: 78-100 % of the visible pixels
// given, 0-5.7 % of those off by more than 1 px; 0-3.1 % of the hidden ones given (4318-12315 of them on
// venus, teddy and cones). On KITTI, whose border is mostly road and dark vegetation that fail right of it
// too, 70-87 % given and 33-49 % of them off by more than 1 px (8-26 % by more than 2).
TEST(SemiGlobalLeftBorder, MatchedWhereTheRightImageSeesIt) {
  std::vector<StereoSample> scenes;
  ASSERT_NO_THROW(scenes = loadMiddlebury(g_data_dir)) << "data dir " << g_data_dir;
  ASSERT_EQ(scenes.size(), 4u);
  long hidden_total = 0;
  for (const StereoSample& s : scenes)
    for (const int paths : {3, 4, 8}) {
      StereoConfig c = semiGlobal(s.min_disparity, s.num_disparities);
      c.sgm_paths = paths;
      const int base = c.min_disparity + c.num_disparities - 1;
      const cv::Mat d = run(c, s.left, s.right);
      long visible = 0, visible_given = 0, visible_good = 0, hidden = 0, hidden_given = 0;
      for (int y = 0; y < d.rows; ++y)
        for (int x = 0; x < base; ++x) {
          const float t = s.truth.at<float>(y, x), v = d.at<float>(y, x);
          if (!(t > 0.0f) || !std::isfinite(t)) continue;
          const bool given = std::isfinite(v);
          if (t > x) {
            ++hidden;
            hidden_given += given;
          } else {
            ++visible;
            visible_given += given;
            visible_good += given && std::abs(v - t) <= 1.0f;
          }
        }
      const std::string what = s.name + ", " + std::to_string(paths) + " paths";
      ASSERT_GT(visible, 3000) << what;
      EXPECT_GT(visible_given, 0.7 * visible) << what;
      EXPECT_GT(visible_good, 0.92 * visible_given) << what;
      EXPECT_LE(hidden_given, 0.05 * hidden) << what;
      hidden_total += hidden;
      // Off: nothing there, as StereoBM and SGBM.
      c.sgm_left_border = false;
      const cv::Mat off = run(c, s.left, s.right);
      EXPECT_EQ(cv::countNonZero(off.colRange(0, base) == off.colRange(0, base)), 0) << what;  // NaN != NaN
    }
  EXPECT_GT(hidden_total, 3 * 25000);
}

// The border's own uniqueness test (sgm_border_uniqueness): a border pixel that passes the left-right check
// with a match far off is ambiguous among the candidates it has, which the test removes, while the border's
// right matches are mostly unique. Right of the border the matcher's output does not change (the hole
// filler and the speckle filter after it reach across). Over the Middlebury and KITTI pairs, at 40 against
// 0 (2026-12-25), the border's pixels off by more than 1 px: 3 paths 8696 -> 5988, 4 paths 7858 -> 4836,
// 8 paths 7881 -> 3772; those within 1 px: 44644 -> 43046, 46576 -> 44314, 45627 -> 41853.
TEST(SemiGlobalLeftBorder, ItsUniquenessTestRemovesWrongMatches) {
  std::vector<StereoSample> scenes;
  ASSERT_NO_THROW(scenes = realPairs()) << "data dir " << g_data_dir;
  ASSERT_EQ(scenes.size(), 7u);
  for (const int paths : {3, 4, 8}) {
    long good[2] = {0, 0}, wrong[2] = {0, 0};
    for (const StereoSample& s : scenes) {
      StereoConfig c = semiGlobal(s.min_disparity, s.num_disparities);
      c.sgm_paths = paths;
      ASSERT_EQ(c.sgm_border_uniqueness, 40);  // the default
      const int base = c.min_disparity + c.num_disparities - 1;
      cv::Mat d[2], raw[2];
      for (int k = 0; k < 2; ++k) {
        c.sgm_border_uniqueness = k == 0 ? 40 : 0;
        d[k] = run(c, s.left, s.right);
        // The matcher's own output: the hole filler and the speckle filter reach across the border.
        StereoConfig bare = c;
        bare.median_fill = false;
        bare.speckle_window_size = 0;
        raw[k] = run(bare, s.left, s.right);
      }
      long changed = 0;  // right of the border: not equal, and not both NaN
      for (int y = 0; y < raw[0].rows; ++y)
        for (int x = base; x < raw[0].cols; ++x) {
          const float a = raw[0].at<float>(y, x), b = raw[1].at<float>(y, x);
          changed += a != b && !(std::isnan(a) && std::isnan(b));
        }
      EXPECT_EQ(changed, 0) << s.name << ", " << paths << " paths";
      for (int k = 0; k < 2; ++k)
        for (int y = 0; y < s.truth.rows; ++y)
          for (int x = 0; x < base; ++x) {
            const float t = s.truth.at<float>(y, x), v = d[k].at<float>(y, x);
            if (!(t > 0.0f) || !std::isfinite(t) || !std::isfinite(v)) continue;
            (std::abs(v - t) <= 1.0f ? good[k] : wrong[k])++;
          }
    }
    std::printf("%d paths, the left border over the 7 pairs: %ld right and %ld wrong at 40 %%, %ld and %ld without\n",
                paths, good[0], wrong[0], good[1], wrong[1]);
    EXPECT_LT(wrong[0], 0.8 * wrong[1]) << paths << " paths";
    EXPECT_GT(good[0], 0.9 * good[1]) << paths << " paths";
  }
}

// The optional checks reject pixels, mostly wrong ones, as in the SAD mode.
TEST(SemiGlobalOptions, ChecksOnlyRemovePixels) {
  const StereoSample s = loadMiddlebury(g_data_dir)[2];  // teddy
  StereoConfig c = semiGlobal(0, 64);
  c.median_fill = false;
  c.speckle_window_size = 0;
  const DisparityScore plain = scoreDisparity(run(c, s.left, s.right), s.truth);
  c.left_right_check = true;
  c.uniqueness_ratio = 5;
  const DisparityScore checked = scoreDisparity(run(c, s.left, s.right), s.truth);
  EXPECT_LT(checked.density, plain.density - 0.03);
  EXPECT_LT(checked.mae, plain.mae);
}

// Path costs are 8-bit: repair keeps the largest cost plus P2 within 255, whatever the window and cost.
TEST(SemiGlobalOptions, RepairKeepsPathCostsInEightBits) {
  StereoConfig c;
  c.sgm_window_size = 7;
  c.sgm_p2 = 250;
  c.sgm_p1 = 300;
  c.repair();
  EXPECT_EQ(c.sgmMaxCost(), (49 * 62) >> StereoConfig::kSgmSadShift);
  EXPECT_EQ(c.sgm_p2, 255 - c.sgmMaxCost());
  EXPECT_EQ(c.sgm_p1, c.sgm_p2 - 1);
  c.sgm_p1_vertical = 300;
  c.repair();
  EXPECT_EQ(c.sgm_p1_vertical, c.sgm_p2 - 1);
  c.sgm_p1_vertical = -3;  // below 0: 0, P1 between rows as along them
  c.repair();
  EXPECT_EQ(c.sgm_p1_vertical, 0);
  c.sgm_cost = SgmCost::kCensus;
  c.census_width = c.census_height = 9;  // 80 bits do not fit: 9 x 7
  c.repair();
  EXPECT_EQ(c.census_height, 7);
  EXPECT_EQ(c.sgmMaxCost(), 62);
  EXPECT_LE(c.sgmMaxCost() + c.sgm_p2, 255);
  c.sgm_paths = 5;
  c.repair();
  EXPECT_EQ(c.sgm_paths, 4);
}

// The kernels on every Highway target the CPU has give the widest target's disparities: the same pixels
// valid and the same values (the sub-pixel fit's float arithmetic within 1e-4 px). The ranges take each
// vector count the in-register path chains hold (1 to 4 vectors of 16, 32 or 64 lanes) and ranges beyond
// them (the chains read back from memory), with every path count, both costs and the optional checks.
TEST(SemiGlobalKernels, SameDisparitiesOnEveryTarget) {
  const StereoSample s = loadMiddlebury(g_data_dir)[2];  // teddy, 450 x 375
  const cv::Rect rows(0, 120, s.left.cols, 96);
  const cv::Mat left = s.left(rows).clone(), right = s.right(rows).clone();
  const int threads = cv::getNumThreads();
  cv::setNumThreads(2);
  struct Case {
    int num_disparities, paths;
    SgmCost cost;
    bool checks;
  };
  std::vector<Case> cases;
  for (const int nd : {16, 48, 64, 96, 128, 192, 256})
    for (const int paths : {3, 4, 8}) cases.push_back({nd, paths, SgmCost::kEdgeSad, false});
  cases.push_back({64, 3, SgmCost::kCensus, false});
  cases.push_back({128, 4, SgmCost::kCensus, true});
  cases.push_back({64, 3, SgmCost::kEdgeSad, true});
  const std::vector<std::string> targets = simdTargets();
  ASSERT_GE(targets.size(), 2u);
  for (const Case& k : cases) {
    StereoConfig c = semiGlobal(0, k.num_disparities);
    c.sgm_paths = k.paths;
    c.sgm_cost = k.cost;
    if (k.checks) {
      c.left_right_check = true;
      c.uniqueness_ratio = 5;
    }
    c.repair();
    const std::string what = std::to_string(c.num_disparities) + " disparities, " + std::to_string(k.paths) +
                             " paths" + (k.cost == SgmCost::kCensus ? ", census" : "") + (k.checks ? ", checks" : "");
    cv::Mat reference;
    int valid = 0;
    for (const std::string& target : targets) {
      ASSERT_TRUE(limitSimd(target));
      const cv::Mat d = run(c, left, right);
      if (reference.empty()) {
        reference = d;
        valid = cv::countNonZero(d == d);  // NaN != NaN
        continue;
      }
      int differ = 0;
      for (int y = 0; y < d.rows; ++y)
        for (int x = 0; x < d.cols; ++x) {
          const float a = reference.at<float>(y, x), b = d.at<float>(y, x);
          differ += std::isnan(a) != std::isnan(b) || (!std::isnan(a) && std::abs(a - b) > 1e-4f);
        }
      EXPECT_EQ(differ, 0) << target << " against " << targets[0] << ", " << what;
    }
    EXPECT_GT(valid, left.total() / 4) << what;
  }
  resetSimd();
  cv::setNumThreads(threads);
}

// Sizes no vector divides, and images smaller than the range: no fault, only NaN or finite values in range.
TEST(SemiGlobalOptions, AnyImageSize) {
  cv::RNG rng(7);
  for (const cv::Size size : {cv::Size(37, 23), cv::Size(90, 61), cv::Size(17, 5)}) {
    cv::Mat left(size, CV_8UC1), right;
    rng.fill(left, cv::RNG::UNIFORM, 0, 256);
    cv::Mat shifted = cv::Mat::zeros(size, CV_8UC1);
    left.colRange(std::min(3, size.width - 1), size.width).copyTo(shifted.colRange(0, size.width - std::min(3, size.width - 1)));
    right = shifted;
    for (const int paths : {3, 4, 8}) {
      StereoConfig c = semiGlobal(0, 16);
      c.sgm_paths = paths;
      const cv::Mat d = run(c, left, right);
      ASSERT_EQ(d.size(), size);
      for (int y = 0; y < d.rows; ++y)
        for (int x = 0; x < d.cols; ++x) {
          const float v = d.at<float>(y, x);
          EXPECT_TRUE(std::isnan(v) || (v >= 0.0f && v <= 15.0f)) << v;
        }
    }
  }
}

}  // namespace
}  // namespace stm
