// The synthetic sequence is the ground truth of every other test, so its own geometry is tested first.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"

namespace stm {
namespace {

SequenceConfig smallConfig(SceneType type, uint32_t seed = 3) {
  SequenceConfig c;
  c.scene.type = type;
  c.scene.seed = c.renderer.seed = seed;
  c.scene.x_max_m = 6.0;
  c.scene.y_min_m = -2.5;
  c.scene.y_max_m = 2.5;
  c.num_frames = 40;
  return c;
}

double median(std::vector<double> v) {
  EXPECT_FALSE(v.empty());
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

float bilinear(const cv::Mat& m, double u, double v) {
  const int x = static_cast<int>(std::floor(u)), y = static_cast<int>(std::floor(v));
  if (x < 0 || y < 0 || x + 1 >= m.cols || y + 1 >= m.rows) return NAN;
  const double a = u - x, b = v - y;
  auto at = [&](int yy, int xx) { return static_cast<double>(m.type() == CV_8UC1 ? m.at<uint8_t>(yy, xx) : m.at<float>(yy, xx)); };
  return static_cast<float>((1 - a) * (1 - b) * at(y, x) + a * (1 - b) * at(y, x + 1) + (1 - a) * b * at(y + 1, x) +
                            a * b * at(y + 1, x + 1));
}

class SyntheticSceneTest : public ::testing::TestWithParam<SceneType> {};

// GT depth of frame k, moved into frame k+1 with the GT poses, agrees with frame k+1's GT depth.
TEST_P(SyntheticSceneTest, DepthReprojectsBetweenFramesWithinOneMillimetre) {
  const SyntheticSequence seq(smallConfig(GetParam()));
  const PinholeCamera& cam = seq.config().renderer.camera;
  for (int k : {0, 20}) {
    const StereoFrame f0 = seq.renderFrame(k), f1 = seq.renderFrame(k + 1);
    const Eigen::Isometry3d T_1_0 = seq.T_map_left(seq.frameTime(k + 1)).inverse() * seq.T_map_left(seq.frameTime(k));
    std::vector<double> err;
    for (int v = 0; v < cam.height; v += 3)
      for (int u = 0; u < cam.width; u += 3) {
        const float z = f0.depth.at<float>(v, u);
        ASSERT_TRUE(std::isfinite(z)) << "every ray of the default view hits the ground";
        const Eigen::Vector3d p1 = T_1_0 * (cam.ray(u, v) * z);
        double u1, v1;
        if (!cam.project(p1, &u1, &v1)) continue;
        const float z1 = bilinear(f1.depth, u1, v1);
        if (std::isfinite(z1)) err.push_back(std::abs(z1 - p1.z()));
      }
    ASSERT_GT(err.size(), 20000u);
    EXPECT_LT(median(err), 1e-3) << "frame " << k;
  }
}

// For a left pixel at depth Z, the same surface point appears in the right image at (u - f b / Z, v):
// the pair is rectified and the disparity is f b / Z.
TEST_P(SyntheticSceneTest, DisparityIsFocalTimesBaselineOverDepth) {
  const SyntheticSequence seq(smallConfig(GetParam()));
  const PinholeCamera& cam = seq.config().renderer.camera;
  const StereoCamera stereo = seq.stereoCamera();
  EXPECT_NEAR(stereo.baseline_m, 0.12, 1e-9);
  const double t = seq.frameTime(5);
  const StereoFrame f = seq.renderFrame(5);
  const Eigen::Isometry3d T_right_left = seq.T_map_right(t).inverse() * seq.T_map_left(t);
  double worst_u = 0.0, worst_v = 0.0;
  for (int v = 0; v < cam.height; v += 7)
    for (int u = 0; u < cam.width; u += 7) {
      const float z = f.depth.at<float>(v, u);
      const Eigen::Vector3d p_R = T_right_left * (cam.ray(u, v) * z);
      double ur, vr;
      ASSERT_TRUE(cam.project(p_R, &ur, &vr));
      worst_u = std::max(worst_u, std::abs(ur - (u - stereo.disparityFromDepth(z))));
      worst_v = std::max(worst_v, std::abs(vr - v));
    }
  EXPECT_LT(worst_u, 1e-3);
  EXPECT_LT(worst_v, 1e-3);
}

// The images agree at the GT disparity (up to noise and the known brightness model) and clearly disagree
// one pixel off.
TEST_P(SyntheticSceneTest, LeftAndRightAgreePhotometricallyAtGroundTruthDisparity) {
  const SyntheticSequence seq(smallConfig(GetParam()));
  const RendererConfig& rc = seq.config().renderer;
  const StereoCamera stereo = seq.stereoCamera();
  const StereoFrame f = seq.renderFrame(3);
  double sum_at = 0.0, sum_off = 0.0;
  int n = 0;
  for (int v = 2; v < rc.camera.height - 2; v += 2)
    for (int u = 100; u < rc.camera.width - 2; u += 2) {
      const double d = stereo.disparityFromDepth(f.depth.at<float>(v, u));
      const float r_at = bilinear(f.right, u - d, v), r_off = bilinear(f.right, u - d - 1.0, v);
      if (!std::isfinite(r_at) || !std::isfinite(r_off)) continue;
      // Undo the right camera's gain and offset, then apply the left's.
      auto to_left = [&](double r) { return (r - rc.right_offset) / rc.right_gain * rc.left_gain + rc.left_offset; };
      const double l = f.left.at<uint8_t>(v, u);
      sum_at += std::abs(l - to_left(r_at));
      sum_off += std::abs(l - to_left(r_off));
      ++n;
    }
  ASSERT_GT(n, 30000);
  const double mad_at = sum_at / n, mad_off = sum_off / n;
  // Noise is 1.5 grey levels per image (2.1 for a difference), plus interpolation and occlusion edges.
  EXPECT_LT(mad_at, 3.0);
  EXPECT_GT(mad_off, 1.6 * mad_at) << "at GT " << mad_at << ", one pixel off " << mad_off;
}

INSTANTIATE_TEST_SUITE_P(AllScenes, SyntheticSceneTest,
                         ::testing::Values(SceneType::kFlat, SceneType::kStairs, SceneType::kSteppingStones,
                                           SceneType::kRocks),
                         [](const ::testing::TestParamInfo<SceneType>& i) { return toString(i.param); });

// Integrating the gyro from the first orientation reproduces the GT orientation over the whole sequence.
TEST(SyntheticImu, GyroIntegrationReproducesOrientationWithinHalfADegree) {
  SequenceConfig c = smallConfig(SceneType::kStairs);
  c.num_frames = 300;  // 20 s, the default sequence length
  const SyntheticSequence seq(c);
  const std::vector<ImuSample> imu = seq.imuSamples();
  ASSERT_GT(imu.size(), 200u * 19u);
  EXPECT_NEAR(1.0 / (imu[1].t - imu[0].t), 200.0, 1e-6);
  Eigen::Quaterniond q = imu.front().orientation_map_base;
  double worst = 0.0;
  for (size_t i = 1; i < imu.size(); ++i) {
    const double dt = imu[i].t - imu[i - 1].t;
    const Eigen::Vector3d w = 0.5 * (imu[i].angular_velocity + imu[i - 1].angular_velocity);
    q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * dt, w.normalized()))).normalized();
    worst = std::max(worst, q.angularDistance(imu[i].orientation_map_base));
  }
  EXPECT_LT(worst * 180.0 / M_PI, 0.5);
  // The body really moves: the orientation changes by more than the bound over the sequence.
  double swing = 0.0;
  for (const ImuSample& s : imu) swing = std::max(swing, s.orientation_map_base.angularDistance(imu[0].orientation_map_base));
  EXPECT_GT(swing * 180.0 / M_PI, 2.0);
}

TEST(SyntheticImu, AccelerometerMeasuresGravityPlusMotion) {
  SequenceConfig c = smallConfig(SceneType::kFlat);
  c.num_frames = 61;  // 4 s: four whole gait cycles, over which the body's own acceleration averages out
  const SyntheticSequence seq(c);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const std::vector<ImuSample> imu = seq.imuSamples();
  for (const ImuSample& s : imu) mean += s.orientation_map_base * s.linear_acceleration;
  mean /= static_cast<double>(imu.size());
  // Averaged over whole gait cycles the body does not accelerate: the specific force is gravity, up.
  EXPECT_NEAR(mean.z(), 9.80665, 0.05);
  EXPECT_NEAR(mean.x(), 0.0, 0.05);
  EXPECT_NEAR(mean.y(), 0.0, 0.05);
}

TEST(SyntheticMotion, TrotsForwardAboutTenCentimetresPerStepWithBodyOscillation) {
  const SyntheticSequence seq(smallConfig(SceneType::kFlat));
  const TrotConfig& t = seq.config().trot;
  const double step_s = 1.0 / t.step_frequency_hz;
  const double dx = seq.T_map_base(seq.frameTime(0) + step_s).translation().x() - seq.T_map_base(seq.frameTime(0)).translation().x();
  EXPECT_NEAR(dx, 0.10, 1e-6);
  double min_z = 1e9, max_z = -1e9, max_roll = 0.0;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Isometry3d T = seq.T_map_base(seq.frameTime(0) + i * 0.01);
    min_z = std::min(min_z, T.translation().z());
    max_z = std::max(max_z, T.translation().z());
    max_roll = std::max(max_roll, std::abs(std::atan2(T.linear()(2, 1), T.linear()(2, 2))));
  }
  EXPECT_GT(max_z - min_z, 0.015) << "heave";
  EXPECT_GT(max_roll, 0.02) << "roll";
  // The camera sits about a metre above the ground, looking about 55 degrees down.
  const Eigen::Isometry3d T_cam = seq.T_map_left(seq.frameTime(0));
  EXPECT_NEAR(T_cam.translation().z(), 1.0, 0.1);
  const Eigen::Vector3d axis = T_cam.linear().col(2);
  EXPECT_NEAR(std::asin(-axis.z()) * 180.0 / M_PI, 55.0, 3.0);
}

TEST(SyntheticScenes, StairsHaveAtLeastThreeStepsOfTenToFifteenCentimetres) {
  const TerrainScene scene(smallConfig(SceneType::kStairs).scene);
  std::vector<double> rises;
  double last = scene.height(0.0, 0.0);
  for (double x = 0.0; x < 5.0; x += 0.005) {
    const double h = scene.height(x, 0.3);
    if (h - last > 0.05) rises.push_back(h - last);
    last = h;
  }
  ASSERT_GE(rises.size(), 3u);
  for (double r : rises) {
    EXPECT_GE(r, 0.10 - 1e-6);
    EXPECT_LE(r, 0.15 + 1e-6);
  }
}

TEST(SyntheticScenes, SteppingStonesAndRocksRiseAboveFlatGround) {
  const TerrainScene stones(smallConfig(SceneType::kSteppingStones).scene);
  const TerrainScene rocks(smallConfig(SceneType::kRocks).scene);
  const TerrainScene flat(smallConfig(SceneType::kFlat).scene);
  EXPECT_EQ(flat.maxHeight(), 0.0);
  EXPECT_GE(stones.maxHeight(), 0.10);
  EXPECT_LE(stones.maxHeight(), 0.15 + 1e-6);
  EXPECT_GT(rocks.maxHeight(), 0.03);
  EXPECT_LT(rocks.minHeight(), 0.0);
}

TEST(SyntheticDeterminism, SameSeedSameImagesOtherSeedOtherImages) {
  const SyntheticSequence a(smallConfig(SceneType::kRocks, 5)), b(smallConfig(SceneType::kRocks, 5)),
      c(smallConfig(SceneType::kRocks, 6));
  const StereoFrame fa = a.renderFrame(7), fb = b.renderFrame(7), fc = c.renderFrame(7);
  EXPECT_EQ(cv::norm(fa.left, fb.left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(fa.right, fb.right, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(fa.left, fc.left, cv::NORM_L1) / fa.left.total(), 5.0);
}

TEST(SyntheticRealCamera, EachEffectIsTheSizeItIsConfigured) {
  // The flat scene, one frame rendered clean and with each effect alone: the effect's own signature.
  SequenceConfig c = smallConfig(SceneType::kFlat);
  c.renderer.noise_sigma = 0.0;
  const StereoFrame clean = SyntheticSequence(c).renderFrame(2);
  auto render = [&c](void (*set)(RendererConfig*)) {
    SequenceConfig e = c;
    set(&e.renderer);
    return SyntheticSequence(e).renderFrame(2);
  };
  const int w = c.renderer.camera.width, h = c.renderer.camera.height;
  auto mean = [](const cv::Mat& m, const cv::Rect& r) { return cv::mean(m(r))[0]; };
  const cv::Rect centre(w / 2 - 20, h / 2 - 20, 40, 40), corner(0, 0, 30, 30);
  // Vignetting 0.3: the corner keeps 1 - 0.3 * (r / r_corner)^2 of its light, the centre all of it.
  const StereoFrame vig = render([](RendererConfig* r) { r->vignetting = 0.3; });
  EXPECT_NEAR(mean(vig.left, centre) / mean(clean.left, centre), 1.0, 0.005);
  EXPECT_NEAR(mean(vig.left, corner) / mean(clean.left, corner), 0.72, 0.02);
  // Blur: the image's high frequencies (its Laplacian) drop; its mean does not.
  const StereoFrame blur = render([](RendererConfig* r) { r->blur_sigma_px = 0.8; });
  auto sharpness = [](const cv::Mat& m) {
    cv::Mat lap;
    cv::Laplacian(m, lap, CV_64F);
    return cv::norm(lap, cv::NORM_L2) / std::sqrt(static_cast<double>(m.total()));
  };
  EXPECT_LT(sharpness(blur.left), 0.7 * sharpness(clean.left));
  EXPECT_NEAR(mean(blur.left, centre), mean(clean.left, centre), 1.0);
  // Shot noise 0.05: the difference to the clean image has variance 0.05 per grey level of signal.
  const StereoFrame shot = render([](RendererConfig* r) { r->shot_noise = 0.05; });
  cv::Mat diff, clean_f;
  cv::subtract(shot.left, clean.left, diff, cv::noArray(), CV_64F);
  clean.left.convertTo(clean_f, CV_64F);
  cv::Scalar m, sd;
  cv::meanStdDev(diff(centre), m, sd);
  EXPECT_NEAR(sd[0] * sd[0] / mean(clean.left, centre), 0.05, 0.012);
  // The rectification error: the right image moves 0.2 rows down; the left does not change.
  const StereoFrame row = render([](RendererConfig* r) { r->right_row_error_px = 0.2; });
  EXPECT_EQ(cv::norm(row.left, clean.left, cv::NORM_INF), 0.0);
  // Row v of the shifted image against rows v and v-1 of the clean one: 0.8 and 0.2 of the way.
  double best_err = 1e9, best_shift = -1.0;
  for (double t = 0.0; t <= 0.5 + 1e-9; t += 0.05) {
    double err = 0.0;
    for (int v = 50; v < h - 50; ++v)
      for (int u = 50; u < w - 50; u += 3)
        err += std::abs(row.right.at<uint8_t>(v, u) -
                        ((1 - t) * clean.right.at<uint8_t>(v, u) + t * clean.right.at<uint8_t>(v - 1, u)));
    if (err < best_err) best_err = err, best_shift = t;
  }
  EXPECT_NEAR(best_shift, 0.2, 0.051);
}

TEST(SyntheticTexture, IsNotPeriodic) {
  // A matcher must not find a second good match: the albedo along a line does not repeat itself.
  const TerrainScene scene(smallConfig(SceneType::kFlat).scene);
  std::vector<float> line;
  for (int i = 0; i < 2000; ++i) line.push_back(scene.albedo(1.0 + i * 0.0025, 0.2, 0.0));
  auto mad = [&](int shift) {
    double s = 0.0;
    for (int i = 0; i + shift < 2000 && i < 1000; ++i) s += std::abs(line[i] - line[i + shift]);
    return s / 1000.0;
  };
  const double at_zero = mad(0);
  EXPECT_EQ(at_zero, 0.0);
  for (int shift = 8; shift < 1000; shift += 3) EXPECT_GT(mad(shift), 0.02) << "repeats at " << shift * 2.5 << " mm";
}

}  // namespace
}  // namespace stm
