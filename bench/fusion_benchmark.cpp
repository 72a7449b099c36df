// stm_fusion_benchmark: our CPU KinFu LS against OpenCV's cv::rgbd::ICPOdometry (frame-to-frame
// point-to-plane ICP, the contrib module Debian ships; its KinFu is compiled out as patented), in the same
// run on the same depth frames of 7-Scenes redkitchen 0-99: time per frame, and ATE against the dataset's
// poses (first pose aligned). Prints both and their ratio.
//
//   stm_fusion_benchmark [--data DIR] [--frames N] [--repeat R] [--raycast-level L] [--simd avx2|sse4|...]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Core>  // before OpenCV's Eigen bridge, which needs it
#include <opencv2/core/eigen.hpp>
#include <opencv2/rgbd.hpp>

#include "stereo_terrain_mapping/core/common/simd_targets.h"
#include "stereo_terrain_mapping/core/fusion/depth_sequence.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  // --data, else $STM_DATA_DIR, else the build tree's sibling shared/data (absent from an installed package:
  // the error below then says what to pass).
  const char* env_data = std::getenv("STM_DATA_DIR");
  std::string data = env_data && *env_data ? env_data : STM_DEFAULT_DATA_DIR;
  int frames = 100, repeat = 1, raycast_level = stm::FusionConfig().raycast_level;
  std::string simd;  // --simd: our kernels on this target at most (simd_targets.h)
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--data") data = argv[i + 1];
    else if (a == "--frames") frames = std::stoi(argv[i + 1]);
    else if (a == "--repeat") repeat = std::stoi(argv[i + 1]);
    else if (a == "--raycast-level") raycast_level = std::stoi(argv[i + 1]);
    else if (a == "--simd") simd = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: stm_fusion_benchmark [--data DIR] [--frames N] [--repeat R] [--raycast-level L] "
                   "[--simd TARGET]\n");
      return 2;
    }
  }
  if (!stm::applySimdOption("stm_fusion_benchmark", simd)) return 2;
  const std::string sequence = data + "/7scenes_redkitchen_0-99";
  if (!std::ifstream(sequence + "/frame-000000.depth.png")) {
    std::fprintf(stderr, "stm_fusion_benchmark: no 7-Scenes sequence at %s: pass --data DIR (or set STM_DATA_DIR) "
                 "to the folder holding 7scenes_redkitchen_0-99\n", sequence.c_str());
    return 1;
  }
  const stm::DepthSequence seq(sequence, stm::DepthSequenceFormat::k7Scenes);
  frames = std::min(frames, seq.size());
  std::vector<cv::Mat> depth;
  for (int i = 0; i < frames; ++i) depth.push_back(seq.depth(i));
  const std::vector<stm::StampedPose> truth(seq.truth().begin(), seq.truth().begin() + frames);
  const stm::PinholeCamera& cam = seq.camera();
  std::printf("stm_fusion_benchmark: 7-Scenes redkitchen, %d frames of %dx%d, %d threads, our kernels on %s\n",
              frames, cam.width, cam.height, cv::getNumThreads(), stm::widestSimd().c_str());

  for (int r = 0; r < repeat; ++r) {
    // Ours: the whole KinFu LS frame (pyramid, ICP, integration, ray cast), 512^3 over 3 m.
    stm::FusionConfig config;
    config.depth_noise_k = stm::kStructuredLightDepthNoise;  // 7-Scenes: Kinect depth
    config.raycast_level = raycast_level;
    stm::KinfuLargeScale kinfu(config, cam);
    std::vector<stm::StampedPose> ours;
    std::vector<double> ours_ms, icp_ms, integ_ms, ray_ms, pre_ms;
    for (int i = 0; i < frames; ++i) {
      const stm::FusionFrameResult res = kinfu.processFrame(depth[i]);
      ours.push_back({seq.stamp(i), res.T_world_camera});
      ours_ms.push_back(res.timings.total_ms);
      pre_ms.push_back(res.timings.preprocess_ms);
      icp_ms.push_back(res.timings.icp_ms);
      integ_ms.push_back(res.timings.integrate_ms);
      ray_ms.push_back(res.timings.raycast_ms);
    }
    // Peer: OpenCV's ICPOdometry, current frame against the previous one (its evaluation sample's use).
    const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
    const cv::Ptr<cv::rgbd::ICPOdometry> odometry = cv::rgbd::ICPOdometry::create(K, 0.3f, 3.5f);
    std::vector<stm::StampedPose> peer{{seq.stamp(0), Eigen::Isometry3d::Identity()}};
    std::vector<double> peer_ms;
    cv::Ptr<cv::rgbd::OdometryFrame> prev = cv::rgbd::OdometryFrame::create(cv::Mat(), depth[0]);
    odometry->prepareFrameCache(prev, cv::rgbd::OdometryFrame::CACHE_ALL);
    int peer_failures = 0;
    for (int i = 1; i < frames; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      cv::Ptr<cv::rgbd::OdometryFrame> cur = cv::rgbd::OdometryFrame::create(cv::Mat(), depth[i]);
      odometry->prepareFrameCache(cur, cv::rgbd::OdometryFrame::CACHE_ALL);
      cv::Mat Rt;
      const bool ok = odometry->compute(cur, prev, Rt);
      peer_ms.push_back(msSince(t0));
      Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
      if (ok) cv::cv2eigen(Rt, m);
      else ++peer_failures;
      Eigen::Isometry3d step(m);
      // compute(cur, prev) gives the current camera in the previous one (OpenCV's odometry evaluation sample).
      peer.push_back({seq.stamp(i), peer.back().pose * step});
      prev = cur;
    }
    const double ate_ours = stm::trajectoryRmseFirstAligned(ours, truth);
    const double ate_peer = stm::trajectoryRmseFirstAligned(peer, truth);
    std::printf("run %d\n", r + 1);
    std::printf("  ours (KinFu LS, frame to model): median %.1f ms/frame (pre %.1f, icp %.1f, integrate %.1f, "
                "raycast %.1f), ATE %.2f mm\n", median(ours_ms), median(pre_ms), median(icp_ms), median(integ_ms),
                median(ray_ms), 1000.0 * ate_ours);
    std::printf("  cv::rgbd::ICPOdometry (frame to frame): median %.1f ms/frame, ATE %.2f mm, %d failures\n",
                median(peer_ms), 1000.0 * ate_peer, peer_failures);
    std::printf("  ratio ours/peer: time %.2f, ATE %.2f\n", median(ours_ms) / median(peer_ms), ate_ours / ate_peer);
  }
  return 0;
}
