// stm_dataset_to_bag: a public stereo dataset in the EuRoC / ASL layout as a bag on the package's topics,
// to replay through the pipeline (launch/replay.launch):
//
//   stm_dataset_to_bag --euroc MAV0_DIR --out FILE.bag [--max-frames N] [--start S]
//   stm_dataset_to_bag --kalibr CAMCHAIN.yaml --left DIR --right DIR [--imu IMU.csv] --out FILE.bag [...]
//
// --kalibr: a pair calibrated with Kalibr (camchain.yaml, or camchain-imucam.yaml with the IMU) and its image
// folders (ASL folders, or images named by their timestamp in ns; see core/stereo/kalibr_dataset.h).
//
// Written: the raw (distorted) mono8 pair on stereo/{left,right}/image_raw with camera_info from the
// calibration (plumb_bob distortion, or equidistant for fisheye lenses; the pair's rectification from
// cv::stereoRectify, or cv::fisheye::stereoRectify, of the two T_BS:
// R and P as stereo_image_proc reads them), imu/data (rates and accelerations; no orientation:
// orientation_covariance[0] = -1, REP-145) and /tf_static base_link -> imu_link and base_link -> the two
// optical frames. The optical frames are the rectified cameras (the raw ones rotated by R), which is the
// frame the stereo nodelet's depth and points are in. base_link follows REP-103 (x forward, z up): the body
// frame turned so that its axis nearest to up at the start is z and the left camera looks along x
// (stm::baseFromBody; EuRoC's body frame has x up). Where the sequence has ground truth
// (state_groundtruth_estimate0), ground_truth/camera_pose (the rectified left camera) and
// ground_truth/base_pose at each frame's stamp, interpolated from its 200 Hz, in the frame
// "ground_truth_world" (the dataset's Vicon or Leica frame; not in /tf): stm_evaluate scores mapping/pose
// against it with the first poses aligned.
#include <cstdio>
#include <iostream>
#include <string>

#include <geometry_msgs/PoseStamped.h>
#include <opencv2/imgcodecs.hpp>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Imu.h>
#include <tf2_msgs/TFMessage.h>

#include "bag_writer.h"
#include "command_line.h"
#include "stereo_terrain_mapping/core/stereo/euroc_dataset.h"
#include "stereo_terrain_mapping/core/stereo/kalibr_dataset.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace {

const char* kUsage =
    "usage: stm_dataset_to_bag --euroc MAV0_DIR --out FILE.bag [--max-frames N] [--start S]\n"
    "       stm_dataset_to_bag --kalibr CAMCHAIN.yaml --left DIR --right DIR [--imu IMU.csv] --out FILE.bag\n"
    "                          [--max-frames N] [--start S]\n";

sensor_msgs::CameraInfo cameraInfo(const stm::CameraCalibration& c, const std::string& frame, const ros::Time& t) {
  sensor_msgs::CameraInfo info;
  info.header.stamp = t;
  info.header.frame_id = frame;
  info.width = static_cast<uint32_t>(c.size.width);
  info.height = static_cast<uint32_t>(c.size.height);
  const bool fisheye = c.model == stm::LensModel::kEquidistant;
  info.distortion_model = fisheye ? "equidistant" : "plumb_bob";
  for (int i = 0; i < c.D.cols; ++i) info.D.push_back(c.D.at<double>(0, i));
  while (info.D.size() < (fisheye ? 4u : 5u)) info.D.push_back(0.0);  // k1..k4, or plumb_bob's k1 k2 t1 t2 k3
  for (int i = 0; i < 9; ++i) {
    info.K[i] = c.K.val[i];
    info.R[i] = c.R.val[i];
  }
  for (int i = 0; i < 12; ++i) info.P[i] = c.P.val[i];
  return info;
}

ros::Time fromNs(int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(ns));
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::string euroc, out;
  stm::KalibrSources kalibr;
  int max_frames = -1, start = 0;
  try {
    for (stm::CommandLine args(argc, argv); args.next();) {
      const std::string& a = args.flag();
      if (a == "--euroc") euroc = args.value();
      else if (a == "--kalibr") kalibr.camchain_yaml = args.value();
      else if (a == "--left") kalibr.left_dir = args.value();
      else if (a == "--right") kalibr.right_dir = args.value();
      else if (a == "--imu") kalibr.imu_csv = args.value();
      else if (a == "--out") out = args.value();
      else if (a == "--max-frames") max_frames = args.integer();
      else if (a == "--start") start = args.integer();
      else args.unknown();
    }
    if (euroc.empty() == kalibr.camchain_yaml.empty()) throw std::invalid_argument("one of --euroc and --kalibr is required");
    if (!kalibr.camchain_yaml.empty() && (kalibr.left_dir.empty() || kalibr.right_dir.empty()))
      throw std::invalid_argument("--kalibr needs --left and --right");
    if (out.empty()) throw std::invalid_argument("--out is required");
    if (start < 0) throw std::invalid_argument("--start must be >= 0");
  } catch (const std::exception& e) {
    std::cerr << "stm_dataset_to_bag: " << e.what() << "\n" << kUsage;
    return 2;
  }
  try {
    const stm::AslStereoSequence seq = euroc.empty() ? stm::loadKalibrStereo(kalibr) : stm::loadAslStereo(euroc);
    const std::string source = euroc.empty() ? kalibr.camchain_yaml : euroc;
    const stm::RectifiedPair pair = stm::rectifyAslPair(seq.left, seq.right);
    const int n = static_cast<int>(seq.stamps_ns.size());
    const int end = max_frames < 0 ? n : std::min(n, start + max_frames);
    if (start >= end) throw std::runtime_error("no frame in --start/--max-frames range");
    rosbag::Bag bag(out, rosbag::bagmode::Write);
    const ros::Time t0 = fromNs(seq.stamps_ns[start]), t_end = fromNs(seq.stamps_ns[end - 1]);

    // The right rectified camera sits one baseline along the left one's x.
    Eigen::Isometry3d T_left_right = Eigen::Isometry3d::Identity();
    T_left_right.translation().x() = pair.baseline_m;
    const Eigen::Isometry3d T_base_body = stm::baseFromBody(seq), T_body_base = T_base_body.inverse();
    tf2_msgs::TFMessage statics;
    statics.transforms.push_back(stm::toTransformStamped(T_base_body * seq.T_body_imu, "base_link", "imu_link", t0));
    statics.transforms.push_back(
        stm::toTransformStamped(T_base_body * pair.T_body_rectleft, "base_link", "camera_left_optical_frame", t0));
    statics.transforms.push_back(stm::toTransformStamped(T_base_body * pair.T_body_rectleft * T_left_right, "base_link",
                                                         "camera_right_optical_frame", t0));
    stm::writeLatchedTfStatic(&bag, statics, t0, "/stm_dataset_to_bag");

    int imu_written = 0, truth_written = 0;
    for (const stm::AslImu& s : seq.imu) {
      const ros::Time t = fromNs(s.t_ns);
      if (t < t0 - ros::Duration(0.5) || t > t_end) continue;  // half a second before the first frame, for levelling
      // No orientation (REP-145: covariance[0] = -1): EuRoC's ADIS16448, as most bare IMUs, gives rates and
      // accelerations only.
      const sensor_msgs::Imu m = stm::imuMessage(t, "imu_link", s.angular_velocity, s.linear_acceleration);
      bag.write("/imu/data", t, m);
      ++imu_written;
    }
    for (int k = start; k < end; ++k) {
      const ros::Time t = fromNs(seq.stamps_ns[k]);
      const cv::Mat left = cv::imread(seq.left_files[k], cv::IMREAD_GRAYSCALE);
      const cv::Mat right = cv::imread(seq.right_files[k], cv::IMREAD_GRAYSCALE);
      if (left.empty() || right.empty()) throw std::runtime_error("cannot read " + seq.left_files[k] + " or its pair");
      bag.write("/stereo/left/image_raw", t, *stm::toImageMsg(left, "mono8", "camera_left_optical_frame", t));
      bag.write("/stereo/right/image_raw", t, *stm::toImageMsg(right, "mono8", "camera_right_optical_frame", t));
      bag.write("/stereo/left/camera_info", t, cameraInfo(pair.left, "camera_left_optical_frame", t));
      bag.write("/stereo/right/camera_info", t, cameraInfo(pair.right, "camera_right_optical_frame", t));
      // Two ground-truth samples (5 ms apart) around the frame; none across a dropout of the tracker.
      Eigen::Isometry3d T_world_body;
      if (stm::interpolatePose(seq.ground_truth, seq.stamps_ns[k] * 1e-9, 0.05, &T_world_body)) {
        geometry_msgs::PoseStamped pose;
        pose.header.stamp = t;
        pose.header.frame_id = "ground_truth_world";
        pose.pose = stm::toPoseMsg(T_world_body * pair.T_body_rectleft);
        bag.write("/ground_truth/camera_pose", t, pose);
        pose.pose = stm::toPoseMsg(T_world_body * T_body_base);
        bag.write("/ground_truth/base_pose", t, pose);
        ++truth_written;
      }
    }
    bag.close();
    std::printf("stm_dataset_to_bag: %s: %d stereo frames (%dx%d, baseline %.4f m, f %.1f px after rectification), "
                "%d IMU samples, %d frames with ground truth -> %s\n",
                source.c_str(), end - start, seq.left.size.width, seq.left.size.height, pair.baseline_m,
                pair.left.P(0, 0), imu_written, truth_written, out.c_str());
  } catch (const std::exception& e) {
    std::cerr << "stm_dataset_to_bag: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
