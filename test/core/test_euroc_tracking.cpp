// Real stereo through the mapping with its default parameters: EuRoC V1_01's first 95 frames (the raw,
// distorted VI-Sensor pair, rectified from its calibration; the vehicle stands on the floor, its rotors
// spinning up), through the SAD matcher and KinFu LS. Every frame must be tracked, the track must follow the
// left image's own motion and stay near its first pose, and the model's floor, levelled by the accelerometer
// (the IMU gives no orientation), must be flat.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/common/gravity_levelling.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/euroc_dataset.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"

extern std::string g_data_dir;

namespace stm {
namespace {

// V1_01's pair rectified as the stereo nodelet does, and the mapping's defaults with the depth noise the
// nodelet derives (1/4 px over this pair's f b).
struct EurocRig {
  EurocRig() : seq(loadAslStereo(g_data_dir + "/euroc_V1_01_micro/mav0")), pair(rectifyAslPair(seq.left, seq.right)) {
    ok = rectifier.setCalibration(pair.left, pair.right);
    cam.width = pair.left.size.width;
    cam.height = pair.left.size.height;
    cam.fx = pair.left.P(0, 0);
    cam.fy = pair.left.P(1, 1);
    cam.cx = pair.left.P(0, 2);
    cam.cy = pair.left.P(1, 2);
    config.depth_noise_k = 0.25 / (cam.fx * pair.baseline_m);
  }
  // One frame through stereo and mapping; left_rect and depth keep what it made.
  FusionFrameResult step(const cv::Mat& left, const cv::Mat& right, int64_t stamp_ns, StereoPipeline* stereo,
                         KinfuLargeScale* kinfu) {
    rectifier.rectify(left, right, left_rect, right_rect);
    stereo->process(left_rect, right_rect, disparity);
    disparityToDepth(disparity, cam.fx, pair.baseline_m, depth);
    MotionPrior prior;
    prior.stamp_s = stamp_ns * 1e-9;
    return kinfu->processFrame(depth, prior);
  }
  AslStereoSequence seq;
  RectifiedPair pair;
  StereoRectifier rectifier;
  bool ok = false;
  PinholeCamera cam;
  FusionConfig config;
  cv::Mat left_rect, right_rect, disparity, depth;
};

// A camera that does not move: V1_01's first pair fed again and again, 40 frames. With the same images each
// time the track should stay put. With the default sample grid it drifts 1.7 mm and 0.08 deg: ICP samples
// even pixels only, against the model ray cast at half resolution, and all of them round to model pixels
// on the same side (SampleGrid, depth_pyramid.h). With FusionConfig::icp_balanced_samples 0.4 mm and 0.01
// deg. With fresh sensor noise on each frame (1.3 grey levels, what V1_01's consecutive frames differ by in
// flat regions) the track jitters about the first pose by about a millimetre from frame to frame, most
// along the pair's weak direction (a yaw with a sideways shift, which changes the image little): at most
// 2.5-3.5 mm and 0.10-0.15 deg over 95 frames (frames 0, 30, 60 and 90 as the pair, two seeds each),
// 2.6-3.5 mm balanced; 2.8 mm and 0.10 deg in this test's 40 frames. So the 3 mm for a still camera is met
// in some runs and missed by half a millimetre in others. (Until 2026-12-25 this test added each frame's
// noise onto the pair itself, so the noise grew as a random walk, to 8 grey levels by frame 40: the depth
// lost 40 % of its pixels and the track moved 5.2 mm.)
TEST(EurocTracking, StillCameraOnOneRepeatedPair) {
  EurocRig rig;
  ASSERT_TRUE(rig.ok);
  const cv::Mat left = cv::imread(rig.seq.left_files[0], cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(rig.seq.right_files[0], cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty() || right.empty());
  struct Case {
    double sigma;
    bool balanced;
    double max_mm, max_deg;
  };
  for (const Case& c : {Case{0.0, false, 2.5, 0.12}, Case{0.0, true, 0.6, 0.03}, Case{1.3, false, 4.0, 0.16}}) {
    FusionConfig config = rig.config;
    config.icp_balanced_samples = c.balanced;
    StereoPipeline stereo;
    KinfuLargeScale kinfu(config, rig.cam);
    cv::RNG rng(7);
    int tracked = 0;
    double max_t = 0.0, max_r = 0.0;
    const int frames = 40;
    // This frame's noise on the pair as read (new images each frame, the pair itself untouched).
    auto noisy = [&rng, &c](const cv::Mat& image) {
      if (c.sigma <= 0.0) return image;
      cv::Mat noise(image.size(), CV_32F), sum, out;
      rng.fill(noise, cv::RNG::NORMAL, 0.0, c.sigma);
      image.convertTo(sum, CV_32F);
      cv::Mat(sum + noise).convertTo(out, CV_8U);
      return out;
    };
    int min_depth_px = std::numeric_limits<int>::max();
    for (int k = 0; k < frames; ++k) {
      const cv::Mat l = noisy(left), r = noisy(right);
      tracked += rig.step(l, r, rig.seq.stamps_ns[k], &stereo, &kinfu).tracked;
      min_depth_px = std::min(min_depth_px, cv::countNonZero(rig.depth > 0.0f));
      max_t = std::max(max_t, kinfu.pose().translation().norm());
      max_r = std::max(max_r, Eigen::AngleAxisd(kinfu.pose().linear()).angle() * 180.0 / M_PI);
    }
    const std::string what = std::string(c.balanced ? "balanced" : "plain") + " grid, noise " + std::to_string(c.sigma);
    std::printf("one pair %d times, %s: %d tracked, moved at most %.2f mm and %.3f deg\n", frames, what.c_str(), tracked,
                1000.0 * max_t, max_r);
    EXPECT_EQ(tracked, frames) << what;
    // The noise is each frame's own: the depth keeps its density (252-257k pixels of 361k with it).
    EXPECT_GT(min_depth_px, 240000) << what;
    EXPECT_LT(max_t, 0.001 * c.max_mm) << what;
    EXPECT_LT(max_r, c.max_deg) << what;
    if (c.sigma == 0.0 && !c.balanced) {
      EXPECT_GT(max_t, 0.001) << "the plain grid's drift is known: has it gone?";
    }
  }
}

TEST(EurocTracking, StillCameraTrackedOnEveryFrameWithDefaults) {
  EurocRig rig;
  ASSERT_TRUE(rig.ok);
  const AslStereoSequence& seq = rig.seq;
  const RectifiedPair& pair = rig.pair;
  const PinholeCamera& cam = rig.cam;
  const FusionConfig& config = rig.config;
  StereoPipeline stereo;
  KinfuLargeScale kinfu(config, cam);
  const cv::Mat& left_rect = rig.left_rect;
  const cv::Mat& depth = rig.depth;
  // The track against the left image's own motion: the shift of each rectified left image against the
  // first (phase correlation, to hundredths of a pixel on these images), and the shift the track predicts
  // for the first frame's measured points in the central 60 % of the image (their median). The images need
  // no depth and no ground truth, and the camera does move: 1.0 px at frame 15, 1.8 px by frame 94.
  cv::Mat first_left, first_depth, window;
  cv::createHanningWindow(window, cv::Size(cam.width, cam.height), CV_32F);
  Eigen::Isometry3d first_pose = Eigen::Isometry3d::Identity();
  double image_error_sq = 0.0, worst_image_error = 0.0, last_image_shift = 0.0;
  int tracked = 0, capped = 0;
  std::string first_failure;
  double max_t = 0.0, max_r = 0.0;
  for (size_t k = 0; k < seq.stamps_ns.size(); ++k) {
    const cv::Mat left = cv::imread(seq.left_files[k], cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread(seq.right_files[k], cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(left.empty() || right.empty()) << seq.left_files[k];
    const FusionFrameResult r = rig.step(left, right, seq.stamps_ns[k], &stereo, &kinfu);
    tracked += r.tracked;
    for (int level = 0; level < kPyramidLevels; ++level)
      capped += r.icp.level_iterations[level] >= config.icp_iterations[level];
    if (!r.tracked && first_failure.empty()) first_failure = "frame " + std::to_string(k) + ": " + r.failure;
    max_t = std::max(max_t, kinfu.pose().translation().norm());
    cv::Mat left_f;
    left_rect.convertTo(left_f, CV_32F);
    if (k == 0) {
      first_left = left_f;
      first_depth = depth.clone();
      first_pose = kinfu.pose();
    } else {
      const cv::Point2d seen = cv::phaseCorrelate(first_left, left_f, window);
      const Eigen::Isometry3d T_k_first = kinfu.pose().inverse() * first_pose;
      std::vector<double> du, dv;
      for (int v = cam.height / 5; v < cam.height * 4 / 5; v += 8)
        for (int u = cam.width / 5; u < cam.width * 4 / 5; u += 8) {
          const float z = first_depth.at<float>(v, u);
          if (!(z > 0.0f)) continue;  // NaN and missing
          double uk, vk;
          if (!cam.project(T_k_first * (cam.ray(u, v) * z), &uk, &vk)) continue;
          du.push_back(uk - u);
          dv.push_back(vk - v);
        }
      ASSERT_GT(du.size(), 1000u) << "frame 0 has too little depth in the image's centre";
      std::nth_element(du.begin(), du.begin() + du.size() / 2, du.end());
      std::nth_element(dv.begin(), dv.begin() + dv.size() / 2, dv.end());
      const double e = std::hypot(du[du.size() / 2] - seen.x, dv[dv.size() / 2] - seen.y);
      image_error_sq += e * e;
      worst_image_error = std::max(worst_image_error, e);
      last_image_shift = std::hypot(seen.x, seen.y);
    }
    max_r = std::max(max_r, Eigen::AngleAxisd(kinfu.pose().linear()).angle() * 180.0 / M_PI);
  }
  // Levelled by the accelerometer's first 2 s, as the mapping nodelet re-levels a map standing still
  // (relevel_window; the IMU gives no orientation): the floor of the fused model must come out flat, its
  // heights' spread within 1 cm. (From the first 0.5 s instead: tilt 0.97 deg, height std 11.3 mm.)
  std::vector<Eigen::Vector3d> still;
  for (const AslImu& s : seq.imu)
    if (s.t_ns < seq.stamps_ns.front() + 2000000000LL) still.push_back(s.linear_acceleration);
  const GravityEstimate g = estimateGravity(still);
  ASSERT_TRUE(g.ok) << g.samples << " samples, norm " << g.norm_m_s2 << ", spread " << g.spread_m_s2;
  const Eigen::Matrix3d R_level_cam =
      levelRotation(g) * seq.T_body_imu.linear().transpose() * pair.T_body_rectleft.linear();
  const SurfaceLevel& model = kinfu.model().levels[0];
  std::vector<double> floor_z;
  std::vector<Eigen::Vector3d> floor_p;
  for (int v = 0; v < model.vertices.rows; ++v)
    for (int u = 0; u < model.vertices.cols; ++u) {
      const cv::Vec3f p = model.vertices.at<cv::Vec3f>(v, u), n = model.normals.at<cv::Vec3f>(v, u);
      if (!std::isfinite(n[0])) continue;
      const Eigen::Vector3d nl = R_level_cam * Eigen::Vector3d(n[0], n[1], n[2]);
      if (std::fabs(nl.z()) > std::cos(10.0 * M_PI / 180.0)) {
        floor_p.push_back(R_level_cam * Eigen::Vector3d(p[0], p[1], p[2]));
        floor_z.push_back(floor_p.back().z());
      }
    }
  ASSERT_GT(floor_z.size(), 5000u) << "too little horizontal surface in the model";
  std::sort(floor_z.begin(), floor_z.end());
  const double floor_level = floor_z[floor_z.size() / 10];  // the floor is the lowest horizontal surface
  double sum = 0.0, sq = 0.0;
  int n_floor = 0;
  for (double z : floor_z)
    if (std::fabs(z - floor_level) < 0.05) sum += z, sq += z * z, ++n_floor;
  const double floor_std = std::sqrt(std::max(0.0, sq / n_floor - (sum / n_floor) * (sum / n_floor)));
  // The floor's own tilt in the levelled frame (a plane fit): what the levelling is off by.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> on_floor;
  for (const Eigen::Vector3d& p : floor_p)
    if (std::fabs(p.z() - floor_level) < 0.05) on_floor.push_back(p), c += p;
  c /= static_cast<double>(on_floor.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : on_floor) C += (p - c) * (p - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  const double tilt_deg = std::acos(std::min(1.0, std::fabs(eig.eigenvectors().col(0).z()))) * 180.0 / M_PI;
  const double plane_std = std::sqrt(eig.eigenvalues()[0] / on_floor.size());
  std::printf("floor plane: tilt %.2f deg against the accelerometer's up, residual std %.1f mm\n", tilt_deg, 1000 * plane_std);
  std::printf("EuRoC V1_01, %zu frames: %d tracked, the still camera moved at most %.2f mm and %.3f deg; gravity from "
              "%zu samples (spread %.3f m/s^2); floor: %d model points, height std %.1f mm\n",
              seq.stamps_ns.size(), tracked, 1000 * max_t, max_r, g.samples, g.spread_m_s2, n_floor, 1000 * floor_std);
  // The accelerometer's bias limits the levelling (0.1 m/s^2 is 0.6 deg): measured 0.74 deg here, which
  // over the floor's extent is most of its 9.5 mm spread; the plane's own residual is the stereo noise
  // (5.9 mm).
  EXPECT_LT(tilt_deg, 1.0);
  EXPECT_LT(plane_std, 0.008);
  EXPECT_LT(floor_std, 0.0105);
  EXPECT_EQ(tracked, static_cast<int>(seq.stamps_ns.size())) << first_failure;
  // No ICP level runs out its iterations: on this stereo depth the middle level once hopped 0.4 mm to and
  // fro until its 10 ran out, a limit cycle LimitCycleWatch (icp_limit_cycle.h) now ends (2 frames of 95
  // before).
  EXPECT_EQ(capped, 0);
  // The goal is 3 mm and 0.2 deg for a still camera. Measured from the first pose: 5.8 mm and
  // 0.21 deg over the 95 frames (5.5 mm with FusionConfig::icp_balanced_samples; 5.4 mm and 0.15 deg with
  // ICP's points from the filtered depth; 8.9 mm and
  // 0.23 deg with one 3 cm truncation behind each measurement instead of integration_noise_sigmas;
  // unweighted ICP 10.3 mm; before the model-overlap test 4 of 95 frames tracked).
  // But the camera is not still. Frame 15's peak (4 mm along the optical axis, back by frame 20) came with a
  // disparity shift of the pair of up to 0.06 px (its depth change grew as z^2), correlated -0.89 with the
  // acceleration along the baseline, and with the left image itself shifting by 1.0 px: the rig vibrates and
  // the camera moves with it. (A per-frame disparity offset solved in ICP as a 7th unknown removed the peak
  // but cost the moving synthetic replays, stairs ATE 0.8 -> 2.4 mm and 0.6 -> 12 mm without a gyro: not
  // done.) The last 40 frames' 3-3.6 mm upwards are the vehicle rising: the floor's depths grew by 6-11 mm,
  // the walls' by 1-3 mm. The dataset's ground truth agrees (not in shared/data; ORB-SLAM3's copy of V1_01's
  // truth in cam0's frame, from frame 21 on): over frames 21-94 the camera moves 3.3 mm (upwards 2.2 mm at
  // the end) and 0.25 deg, so no tracker that follows it stays within 3 mm here. Against it this run's track
  // is 2.0 mm RMSE with the first poses aligned at frame 21 (1.7 mm with icp_balanced_samples), 1.1 mm with
  // the mean offset removed; through the nodelets 2.0 mm (README, "Try it on EuRoC").
  // The images say the camera moved: the track must follow them, and a track that stayed put would be off
  // by the 1.8 px of the last frame. Measured: 0.18 px rms, 0.41 px at most with ICP's points from the raw
  // depth (FusionConfig::icp_vertices_from_raw_depth, the default); 0.41 and 0.67 px from the filtered depth,
  // an offset of about 0.3 px in x and y that its first 7 frames put in and that stayed. With
  // icp_balanced_samples both give 0.20 px rms (0.41 and 0.40 px at most): the filtered points' offset came
  // from the plain sample grid's rounding (SampleGrid, depth_pyramid.h).
  const double image_rms = std::sqrt(image_error_sq / (seq.stamps_ns.size() - 1));
  std::printf("the left image's own motion: %.2f px at the last frame; the track's prediction off by %.2f px rms, "
              "%.2f px at most\n", last_image_shift, image_rms, worst_image_error);
  EXPECT_GT(last_image_shift, 1.5) << "the sequence's camera moves: it is not still";
  EXPECT_LT(image_rms, 0.3);
  EXPECT_LT(worst_image_error, 0.6);
  // Bounds, not the goal: 5.8 mm and 0.21 deg measured (with the filtered points 5.4 mm and 0.15 deg),
  // while V1_01's truth turns the camera by 0.25 deg over frames 21-94.
  EXPECT_LT(max_t, 0.007);
  EXPECT_LT(max_r, 0.25);
}

}  // namespace
}  // namespace stm
