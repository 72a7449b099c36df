#include "stereo_terrain_mapping/core/common/pfm_io.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

namespace stm {

void writePfm(const std::string& path, const cv::Mat& image) {
  if (image.type() != CV_32FC1) throw std::runtime_error("writePfm: expected CV_32FC1, got type " +
                                                         std::to_string(image.type()) + " for " + path);
  // OpenCV's PFM codec writes little-endian, bottom-up rows (the Middlebury convention); we only map NaN.
  cv::Mat out = image.clone();
  const float inf = std::numeric_limits<float>::infinity();
  out.forEach<float>([inf](float& v, const int*) {
    if (std::isnan(v)) v = inf;
  });
  if (!cv::imwrite(path, out)) throw std::runtime_error("writePfm: cannot write " + path);
}

cv::Mat readPfm(const std::string& path) {
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw std::runtime_error("readPfm: cannot read " + path);
  if (m.type() == CV_32FC3) {
    cv::Mat grey;
    cv::extractChannel(m, grey, 0);
    return grey;
  }
  if (m.type() != CV_32FC1) throw std::runtime_error("readPfm: " + path + " is not a float image");
  return m;
}

}  // namespace stm
