#include "stereo_terrain_mapping/core/stereo/disparity_metrics.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace stm {

DisparityScore scoreDisparity(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask) {
  CV_Assert(estimate.type() == CV_32FC1 && truth.type() == CV_32FC1 && estimate.size() == truth.size());
  DisparityScore s;
  int bad1 = 0, bad2 = 0, have = 0;
  double sum_abs = 0.0;
  std::vector<float> errors;
  for (int y = 0; y < truth.rows; ++y) {
    const float* e = estimate.ptr<float>(y);
    const float* t = truth.ptr<float>(y);
    const uint8_t* m = mask.empty() ? nullptr : mask.ptr<uint8_t>(y);
    for (int x = 0; x < truth.cols; ++x) {
      if (!(t[x] > 0.0f) || !std::isfinite(t[x]) || (m && !m[x])) continue;
      ++s.gt_pixels;
      if (!(e[x] > 0.0f) || !std::isfinite(e[x])) {
        ++bad1;
        ++bad2;
        continue;
      }
      const float err = std::abs(e[x] - t[x]);
      ++have;
      sum_abs += err;
      errors.push_back(err);
      if (err > 1.0f) ++bad1;
      if (err > 2.0f) ++bad2;
    }
  }
  if (s.gt_pixels > 0) {
    s.bad1 = static_cast<double>(bad1) / s.gt_pixels;
    s.bad2 = static_cast<double>(bad2) / s.gt_pixels;
    s.density = static_cast<double>(have) / s.gt_pixels;
  }
  if (have > 0) {
    s.mae = sum_abs / have;
    std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
    s.median_abs = errors[errors.size() / 2];
  }
  return s;
}

}  // namespace stm
