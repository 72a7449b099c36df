// stm_fusion_benchmark: our CPU KinFu LS against OpenCV's cv::rgbd::ICPOdometry (frame-to-frame
// point-to-plane ICP, the contrib module Debian ships; its KinFu is compiled out as patented), in the same
// run on the same depth frames of 7-Scenes redkitchen 0-99: time per frame, and ATE against the dataset's
// poses (first pose aligned). Prints both and their ratio.
//
//   stm_fusion_benchmark [--data DIR] [--frames N] [--repeat R] [--raycast-level L] [--interleave 0|1]
//                        [--simd avx2|sse4|...] [--threads N]
// --threads sets OpenCV's thread count for both (ICPOdometry runs mostly on one thread either way).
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

#include "../src/tools/command_line.h"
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

// Ours: the whole KinFu LS frame (pyramid, ICP, integration, ray cast), 512^3 over 3 m.
struct OursRun {
  stm::KinfuLargeScale kinfu;
  std::vector<stm::StampedPose> poses;
  std::vector<double> total_ms, pre_ms, icp_ms, integ_ms, ray_ms;

  static stm::FusionConfig config(int raycast_level) {
    stm::FusionConfig c;
    c.depth_noise_k = stm::kStructuredLightDepthNoise;  // 7-Scenes: Kinect depth
    c.raycast_level = raycast_level;
    return c;
  }
  OursRun(const stm::PinholeCamera& cam, int raycast_level) : kinfu(config(raycast_level), cam) {}
  // Returns the frame's time (ms).
  double step(const cv::Mat& depth, double stamp) {
    const stm::FusionFrameResult res = kinfu.processFrame(depth);
    poses.push_back({stamp, res.T_world_camera});
    total_ms.push_back(res.timings.total_ms);
    pre_ms.push_back(res.timings.preprocess_ms);
    icp_ms.push_back(res.timings.icp_ms);
    integ_ms.push_back(res.timings.integrate_ms);
    ray_ms.push_back(res.timings.raycast_ms);
    return res.timings.total_ms;
  }
};

// Peer: OpenCV's ICPOdometry, current frame against the previous one (its evaluation sample's use).
struct PeerRun {
  cv::Ptr<cv::rgbd::ICPOdometry> odometry;
  cv::Ptr<cv::rgbd::OdometryFrame> prev;
  std::vector<stm::StampedPose> poses;
  std::vector<double> ms;
  int failures = 0;

  PeerRun(const stm::PinholeCamera& cam, const cv::Mat& first_depth, double first_stamp) {
    const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
    odometry = cv::rgbd::ICPOdometry::create(K, 0.3f, 3.5f);
    prev = cv::rgbd::OdometryFrame::create(cv::Mat(), first_depth);
    odometry->prepareFrameCache(prev, cv::rgbd::OdometryFrame::CACHE_ALL);
    poses.push_back({first_stamp, Eigen::Isometry3d::Identity()});
  }
  // Returns the frame's time (ms), its preparation included.
  double step(const cv::Mat& depth, double stamp) {
    const auto t0 = std::chrono::steady_clock::now();
    cv::Ptr<cv::rgbd::OdometryFrame> cur = cv::rgbd::OdometryFrame::create(cv::Mat(), depth);
    odometry->prepareFrameCache(cur, cv::rgbd::OdometryFrame::CACHE_ALL);
    cv::Mat Rt;
    const bool ok = odometry->compute(cur, prev, Rt);
    ms.push_back(msSince(t0));
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (ok) cv::cv2eigen(Rt, m);
    else ++failures;
    // compute(cur, prev) gives the current camera in the previous one (OpenCV's odometry evaluation sample).
    poses.push_back({stamp, poses.back().pose * Eigen::Isometry3d(m)});
    prev = cur;
    return ms.back();
  }
};

}  // namespace

int main(int argc, char** argv) {
  // --data, else $STM_DATA_DIR, else the build tree's sibling shared/data (absent from an installed package:
  // the error below then says what to pass).
  const char* env_data = std::getenv("STM_DATA_DIR");
  std::string data = env_data && *env_data ? env_data : STM_DEFAULT_DATA_DIR;
  int frames = 100, repeat = 1, raycast_level = stm::FusionConfig().raycast_level;
  bool interleave = true;
  std::string simd;  // --simd: our kernels on this target at most (simd_targets.h)
  try {
    for (stm::CommandLine cl(argc, argv); cl.next();) {
      const std::string& a = cl.flag();
      if (a == "--data") data = cl.value();
      else if (a == "--frames") frames = static_cast<int>(cl.integer(2, 1000000));
      else if (a == "--repeat") repeat = static_cast<int>(cl.integer(1, 1000));
      else if (a == "--raycast-level") raycast_level = static_cast<int>(cl.integer(0, 1));
      else if (a == "--interleave") interleave = cl.integer(0, 1) != 0;
      else if (a == "--simd") simd = cl.value();
      else if (a == "--threads") cv::setNumThreads(static_cast<int>(cl.integer(1, 1024)));
      else cl.unknown();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_fusion_benchmark: %s\nusage: stm_fusion_benchmark [--data DIR] [--frames N] [--repeat R] "
                 "[--raycast-level L] [--interleave 0|1] [--simd TARGET] [--threads N]\n", e.what());
    return 2;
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
    OursRun ours(cam, raycast_level);
    PeerRun peer(cam, depth[0], seq.stamp(0));
    // Interleaved (the default), each frame is ours then the peer's, so that a change of the machine's
    // speed within the run (a VM's neighbours; up to 2-3x within seconds on the EPYC VM) reaches both
    // alike; the per-frame ratios' median cancels it further. --interleave 0 runs ours over every frame first.
    std::vector<double> frame_ratio;
    if (interleave) {
      for (int i = 0; i < frames; ++i) {
        const double ms = ours.step(depth[i], seq.stamp(i));
        if (i == 0) continue;
        frame_ratio.push_back(ms / peer.step(depth[i], seq.stamp(i)));
      }
    } else {
      for (int i = 0; i < frames; ++i) ours.step(depth[i], seq.stamp(i));
      for (int i = 1; i < frames; ++i) peer.step(depth[i], seq.stamp(i));
    }
    const double ate_ours = stm::trajectoryRmseFirstAligned(ours.poses, truth);
    const double ate_peer = stm::trajectoryRmseFirstAligned(peer.poses, truth);
    std::printf("run %d%s\n", r + 1, interleave ? " (interleaved)" : "");
    std::printf("  ours (KinFu LS, frame to model): median %.1f ms/frame (pre %.1f, icp %.1f, integrate %.1f, "
                "raycast %.1f), ATE %.2f mm\n", median(ours.total_ms), median(ours.pre_ms), median(ours.icp_ms),
                median(ours.integ_ms), median(ours.ray_ms), 1000.0 * ate_ours);
    std::printf("  cv::rgbd::ICPOdometry (frame to frame): median %.1f ms/frame, ATE %.2f mm, %d failures\n",
                median(peer.ms), 1000.0 * ate_peer, peer.failures);
    std::printf("  ratio ours/peer: time %.2f, ATE %.2f", median(ours.total_ms) / median(peer.ms), ate_ours / ate_peer);
    if (!frame_ratio.empty()) std::printf("; median of the per-frame time ratios %.2f", median(frame_ratio));
    std::printf("\n");
  }
  return 0;
}
