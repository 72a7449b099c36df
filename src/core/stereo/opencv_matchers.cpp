#include "stereo_terrain_mapping/core/stereo/opencv_matchers.h"

#include <limits>

namespace stm {

OpenCvMatcher::OpenCvMatcher(Kind kind, const StereoConfig& config_in) : kind_(kind) {
  StereoConfig c = config_in;
  c.repair();
  const int speckle_range_16 = static_cast<int>(c.speckle_range * 16.0 + 0.5);
  if (kind == Kind::kBm) {
    auto bm = cv::StereoBM::create(c.num_disparities, c.window_size);
    bm->setMinDisparity(c.min_disparity);
    bm->setPreFilterType(cv::StereoBM::PREFILTER_XSOBEL);
    bm->setPreFilterCap(c.prefilter_cap);
    bm->setUniquenessRatio(c.uniqueness_ratio);
    bm->setTextureThreshold(0);  // we run no texture check either
    bm->setSpeckleWindowSize(c.speckle_window_size);
    bm->setSpeckleRange(speckle_range_16);
    bm->setDisp12MaxDiff(c.left_right_check ? c.left_right_max_diff : -1);
    matcher_ = bm;
  } else {
    const int area = c.window_size * c.window_size;
    auto sgbm = cv::StereoSGBM::create(c.min_disparity, c.num_disparities, c.window_size, 8 * area, 32 * area,
                                       c.left_right_check ? c.left_right_max_diff : -1, c.prefilter_cap,
                                       c.uniqueness_ratio, c.speckle_window_size, speckle_range_16,
                                       cv::StereoSGBM::MODE_SGBM_3WAY);
    matcher_ = sgbm;
  }
}

void OpenCvMatcher::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity) {
  matcher_->compute(left, right, fixed_point_);
  disparity.create(left.size(), CV_32FC1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int invalid_below = matcher_->getMinDisparity() * 16;  // OpenCV marks "none" as (min - 1) * 16
  for (int y = 0; y < left.rows; ++y) {
    const short* s = fixed_point_.ptr<short>(y);
    float* d = disparity.ptr<float>(y);
    for (int x = 0; x < left.cols; ++x) d[x] = s[x] < invalid_below ? nan : s[x] * (1.0f / 16.0f);
  }
}

}  // namespace stm
