#include "stereo_terrain_mapping/core/stereo/stereo_datasets.h"

#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace stm {
namespace {

cv::Mat readGrey(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (m.empty()) throw std::runtime_error("cannot read image " + path);
  return m;
}

cv::Mat readTruth(const std::string& path, double scale) {
  cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (raw.empty()) throw std::runtime_error("cannot read ground truth " + path);
  if (raw.channels() > 1) cv::cvtColor(raw, raw, cv::COLOR_BGR2GRAY);
  cv::Mat f;
  raw.convertTo(f, CV_32FC1, 1.0 / scale);
  return f;
}

}  // namespace

std::vector<StereoSample> loadMiddlebury(const std::string& data_dir) {
  struct Scene {
    const char* name;
    const char* left;
    const char* right;
    const char* truth;
    double scale;
    int num_disparities;
  };
  // GT scales from shared/data/README.md; disparity ranges cover each scene's ground truth.
  const Scene scenes[] = {{"tsukuba", "im3.png", "im4.png", "disp3.pgm", 16.0, 32},
                          {"venus", "im2.png", "im6.png", "disp2.pgm", 8.0, 48},
                          {"teddy", "im2.png", "im6.png", "disp2.png", 4.0, 64},
                          {"cones", "im2.png", "im6.png", "disp2.png", 4.0, 64}};
  std::vector<StereoSample> out;
  for (const Scene& s : scenes) {
    const std::string dir = data_dir + "/middlebury_2001_2003/" + s.name + "/";
    StereoSample m;
    m.name = s.name;
    m.left = readGrey(dir + s.left);
    m.right = readGrey(dir + s.right);
    m.truth = readTruth(dir + s.truth, s.scale);
    m.min_disparity = 0;
    m.num_disparities = s.num_disparities;
    m.middlebury = true;
    out.push_back(m);
  }
  return out;
}

std::vector<StereoSample> loadKitti(const std::string& data_dir) {
  std::vector<StereoSample> out;
  for (const char* id : {"000045", "000062", "000146"}) {
    const std::string dir = data_dir + "/kitti2015_3pairs_noc/";
    StereoSample k;
    k.name = std::string("kitti_") + id;
    k.left = readGrey(dir + "image_2/" + id + "_10.png");
    k.right = readGrey(dir + "image_3/" + id + "_10.png");
    k.truth = readTruth(dir + "disp_noc_0/" + id + "_10.png", 256.0);
    k.min_disparity = 0;
    k.num_disparities = 192;
    out.push_back(k);
  }
  return out;
}

}  // namespace stm
