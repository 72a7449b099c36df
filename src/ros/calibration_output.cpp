#include "stereo_terrain_mapping/ros/calibration_output.h"

#include <fstream>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <yaml-cpp/yaml.h>

#include "stereo_terrain_mapping/core/common/rotation.h"

namespace stm {
namespace {

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out || !(out << text)) throw std::runtime_error("cannot write " + path);
}

Eigen::Vector3d rpyOf(const Eigen::Matrix3d& R) {
  CameraModel m;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  m.setPose(T);
  return m.rpy;
}

void setTransform(HeadCalibration* c, const std::string& parent, const std::string& child, const Eigen::Isometry3d& T) {
  for (StaticTransform& t : c->transforms) {
    if (t.child == child) {
      t.parent = parent;
      t.T_parent_child = T;
      return;
    }
  }
  c->transforms.push_back({parent, child, T});
}

YAML::Node matrix(int rows, int cols, const double* data) {
  YAML::Node n;
  n["rows"] = rows;
  n["cols"] = cols;
  YAML::Node d;
  d.SetStyle(YAML::EmitterStyle::Flow);
  for (int i = 0; i < rows * cols; ++i) d.push_back(data[i]);
  n["data"] = d;
  return n;
}

cv::Mat cameraMatrix(const CameraModel& m) {
  return (cv::Mat_<double>(3, 3) << m.fx, m.skew, m.x0, 0.0, m.fy, m.y0, 0.0, 0.0, 1.0);
}

cv::Mat plumbBob(const CameraModel& m) {
  const auto& d = m.distortion;
  return (cv::Mat_<double>(1, 5) << d[0], d[1], d[5], d[6], d[2]);
}

}  // namespace

Eigen::Matrix3d opticalInCameraLink() { return rotationFromRpy(-M_PI_2, 0.0, -M_PI_2); }

void applyStereoSolution(const CameraModel& left, const CameraModel& right, const std::string& parent,
                         HeadCalibration* calibration) {
  const Eigen::Isometry3d T_p_left = left.T_ref_camera(), T_p_right = right.T_ref_camera();
  Eigen::Isometry3d T_p_link = Eigen::Isometry3d::Identity();
  T_p_link.linear() = T_p_left.linear() * opticalInCameraLink().transpose();
  T_p_link.translation() = 0.5 * (T_p_left.translation() + T_p_right.translation());
  setTransform(calibration, parent, "camera_link", T_p_link);
  setTransform(calibration, "camera_link", "camera_left_optical_frame", T_p_link.inverse() * T_p_left);
  setTransform(calibration, "camera_link", "camera_right_optical_frame", T_p_link.inverse() * T_p_right);
}

void saveCalibrationYaml(const std::string& path, const HeadCalibration& calibration, const std::string& comment) {
  YAML::Emitter out;
  out.SetDoublePrecision(12);
  out << YAML::BeginMap << YAML::Key << "static_transforms" << YAML::Value << YAML::BeginSeq;
  for (const StaticTransform& t : calibration.transforms) {
    const Eigen::Vector3d xyz = t.T_parent_child.translation();
    const Eigen::Vector3d rpy = rpyOf(t.T_parent_child.linear());
    out << YAML::BeginMap << YAML::Key << "parent" << YAML::Value << t.parent << YAML::Key << "child" << YAML::Value
        << t.child << YAML::Key << "xyz" << YAML::Value << YAML::Flow << std::vector<double>{xyz.x(), xyz.y(), xyz.z()}
        << YAML::Key << "rpy" << YAML::Value << YAML::Flow << std::vector<double>{rpy.x(), rpy.y(), rpy.z()}
        << YAML::EndMap;
  }
  out << YAML::EndSeq;
  const Eigen::Vector3d o = calibration.pan_to_tilt_m;
  out << YAML::Key << "ptu_pan_to_tilt_xyz" << YAML::Value << YAML::Flow << std::vector<double>{o.x(), o.y(), o.z()};
  out << YAML::EndMap;
  writeFile(path, "# " + comment + "\n# REP-103: metres and radians; rpy = fixed-axis roll, pitch, yaw (R = Rz Ry Rx).\n" +
                      std::string(out.c_str()) + "\n");
}

void saveCameraInfoYamls(const std::string& left_path, const std::string& right_path, const CameraModel& left,
                         const CameraModel& right, int width, int height, std::string* warning) {
  warning->clear();
  for (const CameraModel* m : {&left, &right})
    if (!m->isPlumbBob())
      *warning = "camera_info's plumb_bob holds k1 k2 p1 p2 k3 only: the solution's k4, k5, p3, prism and lens-centre "
                 "terms are left out of the camera_info files (they are in the model file)";
  const Eigen::Isometry3d T_right_left = right.T_ref_camera().inverse() * left.T_ref_camera();
  cv::Mat R, T;
  cv::eigen2cv(Eigen::Matrix3d(T_right_left.linear()), R);
  cv::eigen2cv(Eigen::Vector3d(T_right_left.translation()), T);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(cameraMatrix(left), plumbBob(left), cameraMatrix(right), plumbBob(right), cv::Size(width, height), R,
                    T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY, 0);
  const char* names[] = {"stereo_left", "stereo_right"};
  const std::string* paths[] = {&left_path, &right_path};
  const CameraModel* models[] = {&left, &right};
  const cv::Mat* rs[] = {&R1, &R2};
  const cv::Mat* ps[] = {&P1, &P2};
  for (int i = 0; i < 2; ++i) {
    YAML::Node n;
    n["image_width"] = width;
    n["image_height"] = height;
    n["camera_name"] = names[i];
    const cv::Mat K = cameraMatrix(*models[i]);
    const cv::Mat D = plumbBob(*models[i]);
    cv::Mat r, p;
    rs[i]->convertTo(r, CV_64F);
    ps[i]->convertTo(p, CV_64F);
    n["camera_matrix"] = matrix(3, 3, K.ptr<double>());
    n["distortion_model"] = "plumb_bob";
    n["distortion_coefficients"] = matrix(1, 5, D.ptr<double>());
    n["rectification_matrix"] = matrix(3, 3, r.ptr<double>());
    n["projection_matrix"] = matrix(3, 4, p.ptr<double>());
    YAML::Emitter out;
    out.SetDoublePrecision(12);
    out << n;
    writeFile(*paths[i], std::string(out.c_str()) + "\n");
  }
}

void saveSolutionYaml(const std::string& path, const StereoSolution& solution, const std::string& reference_frame) {
  YAML::Emitter out;
  out.SetDoublePrecision(10);
  out << YAML::BeginMap << YAML::Key << "reference_frame" << YAML::Value << reference_frame;
  const auto& names = CameraModel::parameterNames();
  for (const auto& [label, s] : {std::make_pair("left", &solution.left), std::make_pair("right", &solution.right)}) {
    out << YAML::Key << label << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "ok" << YAML::Value << s->ok;
    if (!s->ok) out << YAML::Key << "error" << YAML::Value << s->error;
    out << YAML::Key << "samples" << YAML::Value << s->samples << YAML::Key << "iterations" << YAML::Value << s->iterations
        << YAML::Key << "rms_px" << YAML::Value << s->rms_px << YAML::Key << "max_px" << YAML::Value << s->max_px;
    const auto v = s->model.toVector();
    out << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
    for (int i = 0; i < CameraModel::kNumParams; ++i)
      out << YAML::Key << names[i] << YAML::Value << YAML::Flow << std::vector<double>{v[i], s->stddev[i]};
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndMap;
  writeFile(path, "# Camera models in reference_frame: parameter: [value, 1-sigma] (sigma 0: held fixed). Units: m, rad, px;\n"
                  "# lens centre lx ly normalised; distortion k1..k5 p1 p2 p3 s1 s2 (see camera_model.h).\n" +
                      std::string(out.c_str()) + "\n");
}

}  // namespace stm
