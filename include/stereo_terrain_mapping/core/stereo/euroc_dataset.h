// The EuRoC / ASL dataset layout (mav0/cam0, cam1, imu0 with sensor.yaml and data.csv), as the ETH ASL
// publishes its MAV sequences: the raw, distorted stereo pair with its calibration (pinhole intrinsics,
// radial-tangential or equidistant distortion, T_BS body-to-sensor), and the IMU's rates and accelerations (no
// orientation), and where the sequence has it the ground truth (state_groundtruth_estimate0: the Vicon or
// Leica track fused with the IMU, 200 Hz). The pair's rectification comes from cv::stereoRectify of the two
// T_BS.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/trajectory_io.h"
#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"

namespace stm {

struct AslCamera {
  cv::Size size;
  cv::Matx33d K = cv::Matx33d::eye();
  // k1 k2 p1 p2 [k3] (radial-tangential, OpenCV's plumb_bob order) or k1 k2 k3 k4 (equidistant: the
  // fisheye model of Kannala and Brandt, as cv::fisheye and Kalibr's "equidistant")
  std::vector<double> distortion;
  LensModel model = LensModel::kRadialTangential;
  Eigen::Isometry3d T_body_sensor = Eigen::Isometry3d::Identity();
  double rate_hz = 0.0;
};

struct AslImu {
  int64_t t_ns = 0;
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();     // rad/s, sensor frame
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();  // m/s^2, sensor frame, gravity included
};

struct AslStereoSequence {
  std::string mav0_dir;
  AslCamera left, right;                     // cam0, cam1
  Eigen::Isometry3d T_body_imu = Eigen::Isometry3d::Identity();
  std::vector<int64_t> stamps_ns;            // frames that both cameras have, in time order
  std::vector<std::string> left_files, right_files;  // absolute paths, one per stamp
  std::vector<AslImu> imu;
  // The body's pose in the ground truth's world frame (T_world_body; t in seconds), sorted by time; empty
  // where the sequence has none (shared/data's micro stretch keeps only the sensor.yaml).
  std::vector<StampedPose> ground_truth;
};

// Reads MAV0_DIR/cam0, cam1 (sensor.yaml, data.csv, data/), imu0 (sensor.yaml, data.csv, optional) and
// state_groundtruth_estimate0 (data.csv with its sensor.yaml's T_BS, optional).
// Throws std::runtime_error naming the file and key on anything missing or malformed.
AslStereoSequence loadAslStereo(const std::string& mav0_dir);

// The pair rectified with cv::stereoRectify (alpha 0: only valid pixels, the same size), or with
// cv::fisheye::stereoRectify for two equidistant lenses (balance 0: the same); left and right calibrations
// for StereoRectifier (K, D, R, P and the lens model, as camera_info holds them) and the baseline. Throws
// std::invalid_argument on a pair whose lenses have different models.
struct RectifiedPair {
  CameraCalibration left, right;
  double baseline_m = 0.0;
  Eigen::Isometry3d T_body_rectleft = Eigen::Isometry3d::Identity();  // the rectified left camera in the body
};
RectifiedPair rectifyAslPair(const AslCamera& left, const AslCamera& right);

// Timestamp (ns) -> image path from an ASL folder's data.csv ("timestamp [ns],filename", '#' header);
// throws naming the file and line on a malformed one.
std::map<int64_t, std::string> readAslImageList(const std::string& dir);

// An IMU csv in EuRoC's / Kalibr's columns (t [ns], w_x, w_y, w_z [rad/s], a_x, a_y, a_z [m/s^2]); throws
// naming the file and line when it cannot be read or a row is malformed.
std::vector<AslImu> readAslImuCsv(const std::string& file);

// EuRoC's ground-truth csv (t [ns], p_RS_R x, y, z [m], q_RS_R w, x, y, z, then velocities and biases,
// which are not read): the tracked sensor S in the world R, turned into the body's pose T_world_body =
// T_RS T_BS^-1 with T_body_sensor = T_BS of its sensor.yaml. Sorted by time; throws naming the file and line
// on a malformed row or a quaternion of zero length.
std::vector<StampedPose> readAslGroundTruthCsv(const std::string& file, const Eigen::Isometry3d& T_body_sensor);

// A REP-103 base_link for the sequence's body frame, which need not be one (EuRoC's has x up): T_base_body,
// a rotation. z is up at the start: the mean specific force over the IMU's first half second (datasets
// start at rest; EuRoC V1_01's body sits 22 deg off its x axis there), or the left camera's image up
// without an IMU; x is the left camera's optical axis projected onto the plane normal to z (forward);
// y = z x x.
Eigen::Isometry3d baseFromBody(const AslStereoSequence& seq);

}  // namespace stm
