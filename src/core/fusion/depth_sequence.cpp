#include "stereo_terrain_mapping/core/fusion/depth_sequence.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "stereo_terrain_mapping/core/common/pfm_io.h"
#include "stereo_terrain_mapping/core/synthetic/sequence_files.h"

namespace stm {

namespace {

bool fileExists(const std::string& path) { return std::ifstream(path).good(); }

std::string sevenScenesName(const std::string& dir, int k, const char* suffix) {
  char name[64];
  std::snprintf(name, sizeof(name), "/frame-%06d.%s", k, suffix);
  return dir + name;
}

Eigen::Isometry3d readMatrix4(const std::string& path) {
  std::ifstream in(path);
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!(in >> m(r, c))) throw std::runtime_error("malformed 4x4 pose in " + path);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // Re-orthonormalise: the files hold 6-7 digits.
  T.linear() = Eigen::Quaterniond(m.topLeftCorner<3, 3>()).normalized().toRotationMatrix();
  T.translation() = m.topRightCorner<3, 1>();
  return T;
}

cv::Mat pngToMetres(const std::string& path, double scale, bool invalid_max) {
  const cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (raw.empty() || raw.type() != CV_16UC1) throw std::runtime_error("not a 16-bit depth PNG: " + path);
  cv::Mat depth;
  raw.convertTo(depth, CV_32FC1, scale);
  if (invalid_max) depth.setTo(0.0f, raw == 65535);
  return depth;
}

}  // namespace

DepthSequenceFormat depthSequenceFormatFromString(const std::string& name) {
  if (name == "7scenes") return DepthSequenceFormat::k7Scenes;
  if (name == "tum") return DepthSequenceFormat::kTum;
  if (name == "stm") return DepthSequenceFormat::kStm;
  throw std::invalid_argument("unknown sequence format '" + name + "' (7scenes, tum, stm)");
}

DepthSequence::DepthSequence(const std::string& dir, DepthSequenceFormat format, const PinholeCamera& tum_camera)
    : format_(format), dir_(dir) {
  switch (format) {
    case DepthSequenceFormat::k7Scenes: {
      std::ifstream in(dir + "/camera-intrinsics.txt");
      double k[9];
      for (double& v : k)
        if (!(in >> v)) throw std::runtime_error("no camera-intrinsics.txt in " + dir);
      camera_.width = 640;
      camera_.height = 480;
      camera_.fx = k[0];
      camera_.fy = k[4];
      camera_.cx = k[2];
      camera_.cy = k[5];
      for (int i = 0; fileExists(sevenScenesName(dir, i, "depth.png")); ++i) {
        stamps_.push_back(i / 30.0);
        files_.push_back(sevenScenesName(dir, i, "depth.png"));
        const std::string pose = sevenScenesName(dir, i, "pose.txt");
        if (fileExists(pose)) truth_.push_back({i / 30.0, readMatrix4(pose)});
      }
      if (truth_.size() != files_.size()) truth_.clear();
      break;
    }
    case DepthSequenceFormat::kTum: {
      camera_ = tum_camera;
      std::ifstream in(dir + "/depth.txt");
      if (!in) throw std::runtime_error("no depth.txt in " + dir);
      std::string line;
      while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream ls(line);
        double t;
        std::string file;
        if (!(ls >> t >> file)) throw std::runtime_error("malformed line in depth.txt: " + line);
        stamps_.push_back(t);
        files_.push_back(dir + "/" + file);
      }
      if (fileExists(dir + "/groundtruth.txt")) {
        // Nearest ground-truth stamp per frame (TUM's associate.py with no offset); the mocap runs at 100 Hz.
        const std::vector<StampedPose> gt = readTumTrajectory(dir + "/groundtruth.txt");
        size_t j = 0;
        for (double t : stamps_) {
          while (j + 1 < gt.size() && std::fabs(gt[j + 1].t - t) <= std::fabs(gt[j].t - t)) ++j;
          if (gt.empty() || std::fabs(gt[j].t - t) > 0.02) {
            truth_.clear();
            break;
          }
          truth_.push_back({t, gt[j].pose});
        }
      }
      break;
    }
    case DepthSequenceFormat::kStm: {
      double rate_hz = 15.0;
      int frames = 0;
      camera_ = readCameraYaml(dir + "/camera.yaml", &rate_hz, &frames).left;
      if (fileExists(dir + "/camera_poses.txt")) truth_ = readTumTrajectory(dir + "/camera_poses.txt");
      for (int i = 0; i < frames && fileExists(frameFileName(dir, "depth", i, "pfm")); ++i) {
        stamps_.push_back(i < static_cast<int>(truth_.size()) ? truth_[i].t : i / rate_hz);
        files_.push_back(frameFileName(dir, "depth", i, "pfm"));
      }
      if (truth_.size() > files_.size()) truth_.resize(files_.size());
      if (truth_.size() != files_.size()) truth_.clear();
      break;
    }
  }
  if (files_.empty()) throw std::runtime_error("no depth frames found in " + dir);
}

cv::Mat DepthSequence::depth(int i) const {
  switch (format_) {
    case DepthSequenceFormat::k7Scenes: return pngToMetres(files_[i], 0.001, true);
    case DepthSequenceFormat::kTum: return pngToMetres(files_[i], 1.0 / 5000.0, false);
    case DepthSequenceFormat::kStm: {
      cv::Mat d = readPfm(files_[i]);
      cv::Mat finite = (d == d) & (d < std::numeric_limits<float>::infinity());  // NaN != NaN
      cv::Mat out = cv::Mat::zeros(d.size(), CV_32FC1);
      d.copyTo(out, finite);
      return out;
    }
  }
  return cv::Mat();
}

}  // namespace stm
