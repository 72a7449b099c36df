#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

namespace stm {

void fillDisparityHoles(cv::Mat& disparity, const cv::Mat& previous, bool use_previous, bool use_median) {
  CV_Assert(disparity.type() == CV_32FC1);
  const bool have_prev = use_previous && !previous.empty() && previous.size() == disparity.size() &&
                         previous.type() == CV_32FC1;
  const int w = disparity.cols, h = disparity.rows;
  // Fill values are computed from the unfilled map, then written, so that fills do not cascade.
  std::vector<std::pair<int, float>> fills;
  fills.reserve(static_cast<size_t>(w) * h / 16);
  for (int y = 0; y < h; ++y) {
    const float* row = disparity.ptr<float>(y);
    const float* prev = have_prev ? previous.ptr<float>(y) : nullptr;
    for (int x = 0; x < w; ++x) {
      if (!std::isnan(row[x])) continue;
      if (prev && !std::isnan(prev[x])) {
        fills.emplace_back(y * w + x, prev[x]);
        continue;
      }
      if (!use_median) continue;
      float v[9];
      int n = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        const int yy = y + dy;
        if (yy < 0 || yy >= h) continue;
        const float* r = disparity.ptr<float>(yy);
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = x + dx;
          if (xx >= 0 && xx < w && !std::isnan(r[xx])) v[n++] = r[xx];
        }
      }
      // Median of nine with invalid = +inf is the fifth smallest: valid only with five valid neighbours.
      if (n >= 5) {
        std::nth_element(v, v + 4, v + n);
        fills.emplace_back(y * w + x, v[4]);
      }
    }
  }
  float* data = disparity.ptr<float>(0);
  const bool continuous = disparity.isContinuous();
  for (const auto& f : fills) {
    if (continuous) data[f.first] = f.second;
    else disparity.at<float>(f.first / w, f.first % w) = f.second;
  }
}

void filterDisparitySpeckles(cv::Mat& disparity, int max_size, double max_diff_px, cv::Mat& scratch) {
  CV_Assert(disparity.type() == CV_32FC1);
  if (max_size <= 0) return;
  constexpr short kInvalid = -1;
  scratch.create(disparity.size(), CV_16SC1);
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    short* s = scratch.ptr<short>(y);
    for (int x = 0; x < disparity.cols; ++x)
      s[x] = std::isnan(d[x]) ? kInvalid : static_cast<short>(cvRound(std::min(d[x], 2047.0f) * 16.0f));
  }
  cv::filterSpeckles(scratch, kInvalid, max_size, std::max(0.0, max_diff_px * 16.0));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < disparity.rows; ++y) {
    float* d = disparity.ptr<float>(y);
    const short* s = scratch.ptr<short>(y);
    for (int x = 0; x < disparity.cols; ++x)
      if (s[x] == kInvalid) d[x] = nan;
  }
}

void disparityToDepth(const cv::Mat& disparity, double focal_px, double baseline_m, cv::Mat& depth) {
  CV_Assert(disparity.type() == CV_32FC1);
  depth.create(disparity.size(), CV_32FC1);
  const float fb = static_cast<float>(focal_px * baseline_m);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    float* z = depth.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) z[x] = d[x] > 0.0f ? fb / d[x] : nan;  // NaN > 0 is false
  }
}

}  // namespace stm
