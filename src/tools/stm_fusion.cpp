// stm_fusion: runs the CPU KinFu Large Scale over a depth sequence and writes the camera trajectory.
//
//   stm_fusion --sequence DIR --format 7scenes|tum|stm --out trajectory.txt [--max-frames N]
//              [--save-world world.bt] [--intrinsics fx,fy,cx,cy] [--resolution N] [--size-m S]
//
// The trajectory is in TUM format (t tx ty tz qx qy qz qw), camera to first frame. Prints progress, then
// frames per second, the median and 95th percentile of each stage, and the ATE where the sequence has
// ground truth.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "command_line.h"
#include "stereo_terrain_mapping/core/fusion/depth_sequence.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"

namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

const char* kUsage =
    "usage: stm_fusion --sequence DIR --format 7scenes|tum|stm --out trajectory.txt [--max-frames N] "
    "[--save-world world.bt] [--intrinsics fx,fy,cx,cy] [--resolution N] [--size-m S] [--icp-stride N] "
    "[--raycast-level L] [--depth-noise K]\n";

}  // namespace

int main(int argc, char** argv) {
  std::string dir, format_name, out_path, world_path;
  int max_frames = -1;
  stm::FusionConfig config;
  bool depth_noise_given = false;
  stm::PinholeCamera tum_camera;  // TUM's default ROS intrinsics
  tum_camera.fx = tum_camera.fy = 525.0;
  tum_camera.cx = 319.5;
  tum_camera.cy = 239.5;
  try {
    for (stm::CommandLine args(argc, argv); args.next();) {
      const std::string& a = args.flag();
      auto next = [&args]() { return args.value(); };
      if (a == "--sequence") dir = next();
      else if (a == "--format") format_name = next();
      else if (a == "--out") out_path = next();
      else if (a == "--max-frames") max_frames = args.integer();
      else if (a == "--save-world") world_path = next();
      else if (a == "--resolution") config.volume_resolution = args.integer();
      else if (a == "--size-m") config.volume_size_m = args.real();
      else if (a == "--icp-stride") config.icp_fine_stride = args.integer();
      else if (a == "--raycast-level") config.raycast_level = args.integer();
      else if (a == "--depth-noise") config.depth_noise_k = args.real(), depth_noise_given = true;
      else if (a == "--intrinsics") {
        if (std::sscanf(next().c_str(), "%lf,%lf,%lf,%lf", &tum_camera.fx, &tum_camera.fy, &tum_camera.cx,
                        &tum_camera.cy) != 4)
          throw std::invalid_argument("--intrinsics takes fx,fy,cx,cy");
      } else args.unknown();
    }
    if (dir.empty() || format_name.empty() || out_path.empty())
      throw std::invalid_argument("--sequence, --format and --out are required");
  } catch (const std::exception& e) {
    std::cerr << "stm_fusion: " << e.what() << "\n" << kUsage;
    return 2;
  }
  try {
    const stm::DepthSequenceFormat format = stm::depthSequenceFormatFromString(format_name);
    // Kinect depth (7-Scenes, TUM RGB-D) has its own noise model; stm_synth's is the stereo head's default.
    if (!depth_noise_given && format != stm::DepthSequenceFormat::kStm) config.depth_noise_k = stm::kStructuredLightDepthNoise;
    const stm::DepthSequence sequence(dir, format, tum_camera);
    const std::string repairs = stm::repairFusionConfig(&config);
    if (!repairs.empty()) std::fprintf(stderr, "stm_fusion: %s\n", repairs.c_str());
    const int n = max_frames > 0 ? std::min(max_frames, sequence.size()) : sequence.size();
    const stm::PinholeCamera& cam = sequence.camera();
    std::printf("stm_fusion: %d frames of %dx%d, f %.1f px; volume %.2f m at %d^3 (%.1f mm voxels)\n", n, cam.width,
                cam.height, cam.fx, config.volume_size_m, config.volume_resolution,
                1000.0 * config.volume_size_m / config.volume_resolution);
    stm::KinfuLargeScale kinfu(config, cam);
    std::vector<stm::StampedPose> trajectory;
    std::vector<double> total, pre, icp, integ, ray;
    int lost = 0, resets = 0, shifts = 0;
    for (int i = 0; i < n; ++i) {
      const cv::Mat depth = sequence.depth(i);
      if (depth.size() != cv::Size(cam.width, cam.height)) throw std::runtime_error("frame size differs from intrinsics");
      const stm::FusionFrameResult r = kinfu.processFrame(depth);
      trajectory.push_back({sequence.stamp(i), r.T_world_camera});
      total.push_back(r.timings.total_ms);
      pre.push_back(r.timings.preprocess_ms);
      if (i > 0) icp.push_back(r.timings.icp_ms);
      integ.push_back(r.timings.integrate_ms);
      ray.push_back(r.timings.raycast_ms);
      lost += !r.tracked;
      resets += r.volume_reset;
      shifts += r.shifted;
      if (!r.tracked) std::fprintf(stderr, "stm_fusion: frame %d not tracked: %s\n", i, r.failure.c_str());
      if ((i + 1) % 25 == 0 || i + 1 == n || i < 5)
        std::printf("  frame %d/%d  %.1f ms  %s, %zu bricks (%d updated), ICP %d iterations, %d inliers, "
                    "ray cast %d hits, %d full marches, condition %.2e, %d degenerate\n", i + 1, n, r.timings.total_ms, toString(r.state),
                    kinfu.volume().allocatedBricks(), r.bricks_integrated, r.icp.iterations, r.icp.inliers,
                    r.raycast.hits, r.raycast.full_marches, r.icp.condition, r.icp.degenerate_directions);
    }
    stm::writeTumTrajectory(out_path, trajectory);
    double sum = 0.0;
    for (double t : total) sum += t;
    std::printf("stm_fusion: %.1f frames/s; %d not tracked, %d resets, %d shifts\n", 1000.0 * n / sum, lost, resets,
                shifts);
    std::printf("  stage        median ms   p95 ms\n");
    const std::pair<const char*, const std::vector<double>*> stages[] = {
        {"preprocess", &pre}, {"icp", &icp}, {"integrate", &integ}, {"raycast", &ray}, {"frame", &total}};
    for (const auto& s : stages)
      std::printf("  %-12s %9.2f %8.2f\n", s.first, percentile(*s.second, 0.5), percentile(*s.second, 0.95));
    if (!sequence.truth().empty()) {
      std::vector<stm::StampedPose> truth(sequence.truth().begin(), sequence.truth().begin() + n);
      std::printf("stm_fusion: ATE (first frame aligned) %.2f mm over %d frames\n",
                  1000.0 * stm::trajectoryRmseFirstAligned(trajectory, truth), n);
    }
    if (!world_path.empty()) {
      kinfu.exportVolumeToWorld();
      if (!kinfu.world().saveBinary(world_path)) throw std::runtime_error("cannot write " + world_path);
      std::printf("stm_fusion: world model %s, %zu occupied cells at %.3f m\n", world_path.c_str(),
                  kinfu.world().occupiedCells(), kinfu.world().resolutionM());
    }
  } catch (const std::exception& e) {
    std::cerr << "stm_fusion: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
