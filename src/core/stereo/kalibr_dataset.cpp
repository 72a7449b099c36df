#include "stereo_terrain_mapping/core/stereo/kalibr_dataset.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace stm {

namespace {

std::runtime_error fail(const std::string& file, const std::string& what) {
  return std::runtime_error(file + ": " + what);
}

// The numbers of a flat YAML list, or the rows of a nested one, as doubles.
std::vector<double> numbers(const YAML::Node& node, const std::string& file, const std::string& key) {
  if (!node || !node.IsSequence()) throw fail(file, "'" + key + "' missing or not a list");
  std::vector<double> out;
  for (const YAML::Node& n : node) {
    if (n.IsSequence()) {
      for (const YAML::Node& m : n) out.push_back(m.as<double>());
    } else {
      out.push_back(n.as<double>());
    }
  }
  return out;
}

// A 4x4 transform given as four rows (Kalibr writes them so), re-orthonormalised.
Eigen::Isometry3d transform(const YAML::Node& node, const std::string& file, const std::string& key) {
  const std::vector<double> d = numbers(node, file, key);
  if (d.size() != 16) throw fail(file, "'" + key + "' needs 4 rows of 4 numbers, has " + std::to_string(d.size()));
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = d[4 * r + c];
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = Eigen::Vector3d(d[3], d[7], d[11]);
  if (!T.matrix().allFinite() || std::fabs(T.linear().determinant() - 1.0) > 1e-6)
    throw fail(file, "'" + key + "' is not a rigid transform");
  return T;
}

AslCamera readCamera(const YAML::Node& cam, const std::string& file, const std::string& name) {
  if (!cam || !cam.IsMap()) throw fail(file, "'" + name + "' missing");
  AslCamera out;
  const std::string model = cam["camera_model"] ? cam["camera_model"].as<std::string>() : "";
  if (model != "pinhole") throw fail(file, "'" + name + ".camera_model' is '" + model + "'; only pinhole is read");
  const std::vector<double> in = numbers(cam["intrinsics"], file, name + ".intrinsics");
  const std::vector<double> res = numbers(cam["resolution"], file, name + ".resolution");
  if (in.size() != 4 || !(in[0] > 0) || !(in[1] > 0))
    throw fail(file, "'" + name + ".intrinsics' needs [fu, fv, pu, pv], fu, fv > 0");
  if (res.size() != 2 || res[0] < 1 || res[1] < 1) throw fail(file, "'" + name + ".resolution' needs [width, height]");
  const std::string dist = cam["distortion_model"] ? cam["distortion_model"].as<std::string>() : "none";
  if (dist == "radtan") {
    out.distortion = numbers(cam["distortion_coeffs"], file, name + ".distortion_coeffs");
    if (out.distortion.size() != 4) throw fail(file, "'" + name + ".distortion_coeffs' needs k1 k2 p1 p2");
  } else if (dist == "equidistant") {
    out.model = LensModel::kEquidistant;
    out.distortion = numbers(cam["distortion_coeffs"], file, name + ".distortion_coeffs");
    if (out.distortion.size() != 4) throw fail(file, "'" + name + ".distortion_coeffs' needs k1 k2 k3 k4");
  } else if (dist == "none") {
    out.distortion.assign(4, 0.0);
  } else {
    throw fail(file, "'" + name + ".distortion_model' is '" + dist + "'; radtan, equidistant and none are read");
  }
  out.size = cv::Size(static_cast<int>(res[0]), static_cast<int>(res[1]));
  out.K = cv::Matx33d(in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1);
  return out;
}

// Timestamp (ns) -> image path: the folder's data.csv when it has one (ASL), else every file whose name
// before the extension is an integer.
std::map<int64_t, std::string> stampedImages(const std::string& dir) {
  if (std::ifstream(dir + "/data.csv")) return readAslImageList(dir);
  std::error_code error;
  std::filesystem::directory_iterator it(dir, error);
  if (error) throw fail(dir, "cannot open the image folder: " + error.message());
  std::map<int64_t, std::string> out;
  for (const std::filesystem::directory_entry& e : it) {
    const std::string stem = e.path().stem().string();
    if (!e.path().has_extension() || stem.empty() || stem.size() > 19 ||
        !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    try {
      out[std::stoll(stem)] = e.path().string();
    } catch (const std::out_of_range&) {  // 19 digits past int64's range: not a stamp
    }
  }
  if (out.empty()) throw fail(dir, "no image named by its timestamp in nanoseconds (nor a data.csv)");
  return out;
}

}  // namespace

AslStereoSequence loadKalibrStereo(const KalibrSources& src) {
  const std::string& file = src.camchain_yaml;
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw fail(file, std::string("not readable as YAML: ") + e.what());
  }
  AslStereoSequence seq;
  try {
    seq.left = readCamera(root["cam0"], file, "cam0");
    seq.right = readCamera(root["cam1"], file, "cam1");
    const Eigen::Isometry3d T_right_left = transform(root["cam1"]["T_cn_cnm1"], file, "cam1.T_cn_cnm1");
    // The body: the IMU's frame when the calibration has it, else the left camera's.
    if (root["cam0"]["T_cam_imu"]) seq.left.T_body_sensor = transform(root["cam0"]["T_cam_imu"], file, "cam0.T_cam_imu").inverse();
    else if (!src.imu_csv.empty()) throw fail(file, "'cam0.T_cam_imu' missing: an IMU needs the camchain-imucam calibration");
    seq.right.T_body_sensor = seq.left.T_body_sensor * T_right_left.inverse();
  } catch (const YAML::Exception& e) {
    throw fail(file, std::string("malformed: ") + e.what());
  }
  seq.mav0_dir = src.left_dir;
  const std::map<int64_t, std::string> left = stampedImages(src.left_dir), right = stampedImages(src.right_dir);
  for (const auto& l : left) {
    // The right image nearest in time, within the tolerance (cameras triggered together, stamped apart).
    auto r = right.lower_bound(l.first - src.pair_tolerance_ns);
    if (r == right.end() || r->first > l.first + src.pair_tolerance_ns) continue;
    const auto next = std::next(r);
    if (next != right.end() && next->first <= l.first + src.pair_tolerance_ns &&
        std::llabs(next->first - l.first) < std::llabs(r->first - l.first))
      r = next;
    seq.stamps_ns.push_back(l.first);
    seq.left_files.push_back(l.second);
    seq.right_files.push_back(r->second);
  }
  if (seq.stamps_ns.empty()) throw fail(src.left_dir, "no left image has a right one within the pair tolerance");
  if (!src.imu_csv.empty()) {
    seq.imu = readAslImuCsv(src.imu_csv);
    if (seq.imu.empty()) throw fail(src.imu_csv, "no IMU sample");
  }
  return seq;
}

}  // namespace stm
