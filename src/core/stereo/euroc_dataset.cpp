#include "stereo_terrain_mapping/core/stereo/euroc_dataset.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include <opencv2/calib3d.hpp>

namespace stm {

namespace {

std::runtime_error fail(const std::string& file, const std::string& what) {
  return std::runtime_error(file + ": " + what);
}

std::vector<double> numbers(const cv::FileNode& node, const std::string& file, const std::string& key) {
  if (node.empty() || !node.isSeq()) throw fail(file, "'" + key + "' missing or not a list");
  std::vector<double> out;
  for (const cv::FileNode& n : node) {
    if (!n.isReal() && !n.isInt()) throw fail(file, "'" + key + "' holds a non-number");
    out.push_back(static_cast<double>(n));
  }
  return out;
}

Eigen::Isometry3d readTBS(const cv::FileStorage& fs, const std::string& file) {
  const std::vector<double> d = numbers(fs["T_BS"]["data"], file, "T_BS.data");
  if (d.size() != 16) throw fail(file, "'T_BS.data' needs 16 numbers, has " + std::to_string(d.size()));
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = d[4 * r + c];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Re-orthonormalise: the files give 12 digits, enough for a rotation only to about 1e-12.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M.topLeftCorner<3, 3>(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  T.linear() = svd.matrixU() * svd.matrixV().transpose();
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

cv::FileStorage openYaml(const std::string& file) {
  cv::FileStorage fs;
  try {
    fs.open(file, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw fail(file, std::string("not readable as YAML: ") + e.what());
  }
  if (!fs.isOpened()) throw fail(file, "cannot open");
  return fs;
}

AslCamera readCamera(const std::string& dir) {
  const std::string file = dir + "/sensor.yaml";
  cv::FileStorage fs = openYaml(file);
  AslCamera cam;
  const std::vector<double> res = numbers(fs["resolution"], file, "resolution");
  const std::vector<double> in = numbers(fs["intrinsics"], file, "intrinsics");
  const std::vector<double> dist = numbers(fs["distortion_coefficients"], file, "distortion_coefficients");
  if (res.size() != 2 || res[0] < 1 || res[1] < 1) throw fail(file, "'resolution' needs [width, height]");
  if (in.size() != 4 || !(in[0] > 0) || !(in[1] > 0)) throw fail(file, "'intrinsics' needs [fu, fv, cu, cv], fu, fv > 0");
  const std::string model = static_cast<std::string>(fs["distortion_model"]);
  if (model == "equidistant") {
    cam.model = LensModel::kEquidistant;
    if (dist.size() != 4) throw fail(file, "'distortion_coefficients' needs k1 k2 k3 k4 (equidistant)");
  } else if (model == "radial-tangential" || model == "radtan") {
    if (dist.size() != 4 && dist.size() != 5) throw fail(file, "'distortion_coefficients' needs k1 k2 p1 p2 [k3]");
  } else {
    throw fail(file, "'distortion_model' is '" + model + "'; radial-tangential and equidistant are read");
  }
  cam.size = cv::Size(static_cast<int>(res[0]), static_cast<int>(res[1]));
  cam.K = cv::Matx33d(in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1);
  cam.distortion = dist;
  cam.T_body_sensor = readTBS(fs, file);
  if (!fs["rate_hz"].empty()) cam.rate_hz = static_cast<double>(fs["rate_hz"]);
  return cam;
}

// A whole csv cell as a number (spaces around it allowed): std::stoll and std::stod alone take "12abc"
// as 12 and "1e5" as 1 for a stamp.
template <typename T>
bool parseCell(const std::string& cell, T* out) {
  size_t used = 0;
  try {
    if constexpr (std::is_same_v<T, int64_t>) *out = std::stoll(cell, &used);
    else *out = std::stod(cell, &used);
  } catch (const std::exception&) {
    return false;
  }
  return cell.find_first_not_of(" \t", used) == std::string::npos;
}

// Each data line of an ASL csv (not empty, not a '#' comment; a Windows line end dropped), with its number.
template <class F>
void forEachCsvLine(const std::string& file, F&& f) {
  std::ifstream in(file);
  if (!in) throw fail(file, "cannot open");
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    f(line, line_no);
  }
}

// The rows of an ASL csv: an integer timestamp in ns, then numbers; between min_values and max_values of
// them a row (columns past max_values are not read).
struct StampedRow {
  int line = 0;  // in the file, for errors
  int64_t t_ns = 0;
  std::vector<double> values;
};

std::vector<StampedRow> readStampedRows(const std::string& file, size_t min_values, size_t max_values) {
  std::vector<StampedRow> out;
  forEachCsvLine(file, [&](const std::string& line, int line_no) {
    std::stringstream ss(line);
    std::string cell;
    StampedRow row;
    row.line = line_no;
    for (size_t k = 0; k <= max_values && std::getline(ss, cell, ','); ++k) {
      double value = 0.0;
      if (k == 0 ? !parseCell(cell, &row.t_ns) : !parseCell(cell, &value))
        throw fail(file, "line " + std::to_string(line_no) + ", column " + std::to_string(k + 1) + ": not a number");
      if (k > 0) row.values.push_back(value);
    }
    if (row.values.size() < min_values)
      throw fail(file, "line " + std::to_string(line_no) + ": needs " + std::to_string(min_values + 1) + " columns");
    out.push_back(std::move(row));
  });
  return out;
}

}  // namespace

std::map<int64_t, std::string> readAslImageList(const std::string& dir) {
  const std::string file = dir + "/data.csv";
  std::map<int64_t, std::string> out;
  forEachCsvLine(file, [&](const std::string& line, int line_no) {
    const size_t comma = line.find(',');
    if (comma == std::string::npos) throw fail(file, "line " + std::to_string(line_no) + ": no comma");
    int64_t stamp = 0;
    if (!parseCell(line.substr(0, comma), &stamp))
      throw fail(file, "line " + std::to_string(line_no) + ": timestamp is not an integer");
    out[stamp] = dir + "/data/" + line.substr(comma + 1);
  });
  return out;
}

std::vector<AslImu> readAslImuCsv(const std::string& file) {
  std::vector<AslImu> out;
  for (const StampedRow& row : readStampedRows(file, 6, 6)) {
    AslImu s;
    s.t_ns = row.t_ns;
    s.angular_velocity = Eigen::Vector3d(row.values[0], row.values[1], row.values[2]);
    s.linear_acceleration = Eigen::Vector3d(row.values[3], row.values[4], row.values[5]);
    out.push_back(s);
  }
  return out;
}

std::vector<StampedPose> readAslGroundTruthCsv(const std::string& file, const Eigen::Isometry3d& T_body_sensor) {
  std::vector<StampedPose> out;
  const Eigen::Isometry3d T_sensor_body = T_body_sensor.inverse();
  for (const StampedRow& row : readStampedRows(file, 7, 7)) {
    const std::vector<double>& v = row.values;
    const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    const Eigen::Vector3d p(v[0], v[1], v[2]);
    if (!(q.norm() > 1e-6) || !std::isfinite(q.norm()) || !p.allFinite())
      throw fail(file, "line " + std::to_string(row.line) + ": not a pose (a quaternion of zero length or a NaN)");
    StampedPose pose;
    pose.t = static_cast<double>(row.t_ns) * 1e-9;
    pose.pose.linear() = q.normalized().toRotationMatrix();
    pose.pose.translation() = p;
    pose.pose = pose.pose * T_sensor_body;
    out.push_back(pose);
  }
  std::stable_sort(out.begin(), out.end(), [](const StampedPose& a, const StampedPose& b) { return a.t < b.t; });
  return out;
}

AslStereoSequence loadAslStereo(const std::string& mav0_dir) {
  AslStereoSequence seq;
  seq.mav0_dir = mav0_dir;
  seq.left = readCamera(mav0_dir + "/cam0");
  seq.right = readCamera(mav0_dir + "/cam1");
  const std::map<int64_t, std::string> left = readAslImageList(mav0_dir + "/cam0");
  const std::map<int64_t, std::string> right = readAslImageList(mav0_dir + "/cam1");
  for (const auto& l : left) {
    const auto r = right.find(l.first);
    if (r == right.end()) continue;  // EuRoC's cameras are triggered together: same stamp or no pair
    seq.stamps_ns.push_back(l.first);
    seq.left_files.push_back(l.second);
    seq.right_files.push_back(r->second);
  }
  if (seq.stamps_ns.empty()) throw fail(mav0_dir, "cam0 and cam1 share no timestamp");
  std::ifstream imu_yaml(mav0_dir + "/imu0/sensor.yaml");
  if (imu_yaml) {
    imu_yaml.close();
    cv::FileStorage fs = openYaml(mav0_dir + "/imu0/sensor.yaml");
    seq.T_body_imu = readTBS(fs, mav0_dir + "/imu0/sensor.yaml");
    if (std::ifstream(mav0_dir + "/imu0/data.csv")) seq.imu = readAslImuCsv(mav0_dir + "/imu0/data.csv");
  }
  const std::string gt_dir = mav0_dir + "/state_groundtruth_estimate0";
  if (std::ifstream(gt_dir + "/data.csv")) {
    Eigen::Isometry3d T_body_gt = Eigen::Isometry3d::Identity();  // EuRoC's: the body itself
    if (std::ifstream(gt_dir + "/sensor.yaml")) T_body_gt = readTBS(openYaml(gt_dir + "/sensor.yaml"), gt_dir + "/sensor.yaml");
    seq.ground_truth = readAslGroundTruthCsv(gt_dir + "/data.csv", T_body_gt);
  }
  return seq;
}

RectifiedPair rectifyAslPair(const AslCamera& left, const AslCamera& right) {
  // x_right = R x_left + T: the left camera's frame seen from the right one's.
  const Eigen::Isometry3d T_right_left = right.T_body_sensor.inverse() * left.T_body_sensor;
  cv::Matx33d R;
  cv::Vec3d T;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = T_right_left.linear()(r, c);
    T[r] = T_right_left.translation()[r];
  }
  if (left.model != right.model) throw std::invalid_argument("rectifyAslPair: the two lenses have different models");
  cv::Mat R1, R2, P1, P2, Q;
  if (left.model == LensModel::kEquidistant) {
    // balance 0 and the same size, as alpha 0 below: the rectified images hold valid pixels only.
    cv::fisheye::stereoRectify(left.K, left.distortion, right.K, right.distortion, left.size, R, T, R1, R2, P1, P2, Q,
                               cv::CALIB_ZERO_DISPARITY, left.size, 0.0, 1.0);
  } else {
    cv::stereoRectify(left.K, left.distortion, right.K, right.distortion, left.size, R, T, R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, 0.0, left.size);
  }
  RectifiedPair out;
  out.left.model = out.right.model = left.model;
  out.left.model_name = out.right.model_name = left.model == LensModel::kEquidistant ? "equidistant" : "plumb_bob";
  out.left.size = left.size;
  out.right.size = right.size;
  out.left.K = left.K;
  out.right.K = right.K;
  out.left.D = cv::Mat(left.distortion, true).reshape(1, 1);
  out.right.D = cv::Mat(right.distortion, true).reshape(1, 1);
  out.left.R = cv::Matx33d(R1);
  out.right.R = cv::Matx33d(R2);
  out.left.P = cv::Matx34d(P1);
  out.right.P = cv::Matx34d(P2);
  out.baseline_m = -P2.at<double>(0, 3) / P2.at<double>(0, 0);
  // The rectified left camera: the raw left camera rotated by R1 (x_rect = R1 x_raw).
  Eigen::Matrix3d R1e;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R1e(r, c) = R1.at<double>(r, c);
  out.T_body_rectleft = left.T_body_sensor;
  out.T_body_rectleft.linear() = left.T_body_sensor.linear() * R1e.transpose();
  return out;
}

Eigen::Isometry3d baseFromBody(const AslStereoSequence& seq) {
  const Eigen::Matrix3d R_body_left = seq.left.T_body_sensor.linear();
  Eigen::Vector3d up = -R_body_left.col(1);  // image up, without an IMU
  if (!seq.imu.empty()) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int n = 0;
    for (const AslImu& s : seq.imu) {
      if (s.t_ns > seq.imu.front().t_ns + 500000000) break;
      sum += s.linear_acceleration;
      ++n;
    }
    // At rest the accelerometer measures the reaction to gravity: up, in the IMU's frame.
    if (sum.norm() > 0.0) up = (seq.T_body_imu.linear() * (sum / n)).normalized();
  }
  up.normalize();
  Eigen::Vector3d forward = R_body_left.col(2) - R_body_left.col(2).dot(up) * up;
  if (forward.norm() < 1e-6) forward = R_body_left.col(0) - R_body_left.col(0).dot(up) * up;  // looking straight down
  forward.normalize();
  Eigen::Matrix3d R_body_base;
  R_body_base.col(0) = forward;
  R_body_base.col(1) = up.cross(forward);
  R_body_base.col(2) = up;
  Eigen::Isometry3d T_base_body = Eigen::Isometry3d::Identity();
  T_base_body.linear() = R_body_base.transpose();
  return T_base_body;
}

}  // namespace stm
