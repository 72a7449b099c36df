// stm_synth: renders the synthetic terrain sequence and writes it as a rosbag plus ground-truth files.
//
//   stm_synth --out DIR [--scene flat|stairs|stepping_stones|rocks] [--seed N] [--frames N] [--rate HZ]
//             [--width W --height H --focal F] [--baseline M] [--calibration config/calibration.yaml]
//             [--bag FILE | --no-bag] [--no-frame-files] [--joint-states-only] [--ptu-compensation 0..1]
//             [--real-camera] [--fisheye]
// --joint-states-only: the bag carries the PTU's joint states but none of the head's tf (neither the pan and
// tilt /tf nor the head's /tf_static): replay it with robot_description:=true.
// --fisheye: the bag's images through a fisheye lens, with its equidistant camera_info (FisheyeView,
// core/synthetic/fisheye_view.h); the frame files and the ground truth stay the rendered pinhole pair's.
//
// DIR receives the "stm" layout (see core/synthetic/sequence_files.h); the bag defaults to DIR/sequence.bag.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "bag_writer.h"
#include "command_line.h"
#include "stereo_terrain_mapping/core/common/pfm_io.h"
#include "stereo_terrain_mapping/core/common/trajectory_io.h"
#include "stereo_terrain_mapping/core/synthetic/sequence_files.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"
#include "stereo_terrain_mapping/ros/calibration_yaml.h"

namespace {

void usage() {
  std::cerr << "usage: stm_synth --out DIR [--scene flat|stairs|stepping_stones|rocks] [--seed N] [--frames N]\n"
               "                 [--rate HZ] [--width W] [--height H] [--focal F] [--baseline M]\n"
               "                 [--calibration FILE] [--bag FILE | --no-bag] [--no-frame-files] [--joint-states-only]\n"
               "                 [--ptu-compensation K] [--real-camera] [--fisheye]\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_dir, bag_path, calibration_path;
  bool write_bag = true, frame_files = true, joint_tf = true, fisheye = false;
  double baseline = -1.0;
  stm::SequenceConfig config;
  try {
    for (stm::CommandLine args(argc, argv); args.next();) {
      const std::string& a = args.flag();
      auto next = [&args]() { return args.value(); };
      if (a == "--out") out_dir = next();
      else if (a == "--scene") config.scene.type = stm::sceneTypeFromString(next());
      else if (a == "--seed") config.scene.seed = config.renderer.seed = static_cast<uint32_t>(args.integer(0, 4294967295L));
      else if (a == "--frames") config.num_frames = args.integer();
      else if (a == "--rate") config.camera_rate_hz = args.real();
      else if (a == "--width") config.renderer.camera.width = args.integer();
      else if (a == "--height") config.renderer.camera.height = args.integer();
      else if (a == "--focal") config.renderer.camera.fx = config.renderer.camera.fy = args.real();
      else if (a == "--baseline") baseline = args.real();
      else if (a == "--calibration") calibration_path = next();
      else if (a == "--bag") bag_path = next();
      else if (a == "--no-bag") write_bag = false;
      else if (a == "--no-frame-files") frame_files = false;
      else if (a == "--joint-states-only") joint_tf = false;
      else if (a == "--ptu-compensation") config.trot.ptu_compensation = args.real();
      else if (a == "--real-camera") config.renderer = stm::withRealCameraEffects(config.renderer);
      else if (a == "--fisheye") fisheye = true;
      else if (a == "-h" || a == "--help") {
        usage();
        return 0;
      } else {
        args.unknown();
      }
    }
    if (out_dir.empty()) throw std::invalid_argument("--out is required");
    if (config.num_frames < 2) throw std::invalid_argument("--frames must be at least 2");
    if (!(config.camera_rate_hz > 0.0)) throw std::invalid_argument("--rate must be positive");
  } catch (const std::exception& e) {
    std::cerr << "stm_synth: " << e.what() << "\n";
    usage();
    return 2;
  }
  config.renderer.camera.cx = (config.renderer.camera.width - 1) * 0.5;
  config.renderer.camera.cy = (config.renderer.camera.height - 1) * 0.5;

  std::vector<stm::StaticTransform> statics;
  try {
    stm::HeadCalibration calibration;
    if (!calibration_path.empty()) {
      calibration = stm::loadCalibrationYaml(calibration_path);
      config.head = stm::cameraHeadFromCalibration(calibration);
    }
    if (baseline > 0.0) {
      config.head.T_camera_left_optical.translation().y() = 0.5 * baseline;
      config.head.T_camera_right_optical.translation().y() = -0.5 * baseline;
    }
    // The bag's /tf_static holds exactly the head used for rendering.
    statics = {{"base_link", "ptu_base_link", config.head.T_base_ptu_base},
               {"ptu_tilt_link", "camera_link", config.head.T_ptu_tilt_camera},
               {"camera_link", "camera_left_optical_frame", config.head.T_camera_left_optical},
               {"camera_link", "camera_right_optical_frame", config.head.T_camera_right_optical}};
    stm::prepareSequenceDir(out_dir);
  } catch (const std::exception& e) {
    std::cerr << "stm_synth: " << e.what() << "\n";
    return 1;
  }

  const auto t_start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count(); };
  std::printf("stm_synth: scene %s, seed %u, %d frames at %.1f Hz, %dx%d, f %.1f px, baseline %.3f m\n",
              stm::toString(config.scene.type).c_str(), config.scene.seed, config.num_frames, config.camera_rate_hz,
              config.renderer.camera.width, config.renderer.camera.height, config.renderer.camera.fx,
              stm::CameraHead(config.head).baselineM());
  std::fflush(stdout);
  try {
    const stm::SyntheticSequence seq(config);
    const stm::StereoCamera cam = seq.stereoCamera();
    stm::writeCameraYaml(out_dir + "/camera.yaml", cam, config.camera_rate_hz, config.num_frames);

    std::unique_ptr<stm::SequenceBagWriter> bag;
    if (write_bag) {
      if (bag_path.empty()) bag_path = out_dir + "/sequence.bag";
      bag = std::make_unique<stm::SequenceBagWriter>(bag_path, seq,
                                                     joint_tf ? statics : std::vector<stm::StaticTransform>());
      bag->writeMotionStreams(joint_tf);
      if (fisheye) bag->setFisheye(stm::fisheyeLensFor(cam.left));
    }
    std::vector<stm::StampedPose> poses;
    const int progress_every = std::max(1, config.num_frames / 10);
    for (int k = 0; k < config.num_frames; ++k) {
      const stm::StereoFrame f = seq.renderFrame(k);
      poses.push_back({seq.frameTime(k), seq.T_map_left(seq.frameTime(k))});
      if (frame_files) {
        cv::imwrite(stm::frameFileName(out_dir, "left", k, "png"), f.left);
        cv::imwrite(stm::frameFileName(out_dir, "right", k, "png"), f.right);
        stm::writePfm(stm::frameFileName(out_dir, "depth", k, "pfm"), f.depth);
        cv::Mat disparity(f.depth.size(), CV_32FC1);
        const float fb = static_cast<float>(cam.left.fx * cam.baseline_m);
        f.depth.forEach<float>([&](const float& z, const int* p) { disparity.at<float>(p[0], p[1]) = fb / z; });
        stm::writePfm(stm::frameFileName(out_dir, "disparity", k, "pfm"), disparity);
      }
      if (bag) bag->writeFrame(k, f);
      if ((k + 1) % progress_every == 0 || k + 1 == config.num_frames) {
        std::printf("  frame %d/%d  %.1f s\n", k + 1, config.num_frames, elapsed());
        std::fflush(stdout);
      }
    }
    stm::writeTumTrajectory(out_dir + "/camera_poses.txt", poses);
    std::vector<stm::StampedPose> base;
    for (int k = 0; k < config.num_frames; ++k) base.push_back({seq.frameTime(k), seq.T_map_base(seq.frameTime(k))});
    stm::writeTumTrajectory(out_dir + "/base_poses.txt", base);

    // Ground-truth terrain in map at 5 mm over the strip the robot walks and sees.
    stm::GridGeometry grid;
    grid.resolution_m = 0.005;
    grid.origin_x_m = -0.5;
    grid.origin_y_m = -1.5;
    const double x_end = base.back().pose.translation().x() + 3.5;
    grid.cols = static_cast<int>(std::lround((x_end - grid.origin_x_m) / grid.resolution_m));
    grid.rows = static_cast<int>(std::lround(3.0 / grid.resolution_m));
    const cv::Mat hm = seq.scene().heightMap(grid.origin_x_m, grid.origin_y_m, grid.cols * grid.resolution_m,
                                             grid.rows * grid.resolution_m, grid.resolution_m);
    stm::writePfm(out_dir + "/height_map.pfm", hm);
    stm::writeGridYaml(out_dir + "/height_map.yaml", grid, "map");
    if (bag) bag->close();
  } catch (const std::exception& e) {
    std::cerr << "stm_synth: " << e.what() << "\n";
    return 1;
  }
  std::printf("stm_synth: wrote %s%s in %.1f s\n", out_dir.c_str(),
              write_bag ? (" and " + bag_path).c_str() : "", elapsed());
  return 0;
}
