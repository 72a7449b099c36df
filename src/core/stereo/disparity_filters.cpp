#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>

namespace stm {

namespace {

// The median of nine by a fixed exchange network (19 min/max pairs, after Paeth's and Devillard's
// opt_med9): branch-free, where std::nth_element on each hole cost more than the SAD search on KITTI's
// sparse maps.
inline float median9(float* p) {
  auto sort2 = [p](int a, int b) {
    const float lo = std::min(p[a], p[b]);
    p[b] = std::max(p[a], p[b]);
    p[a] = lo;
  };
  sort2(1, 2); sort2(4, 5); sort2(7, 8); sort2(0, 1); sort2(3, 4); sort2(6, 7); sort2(1, 2); sort2(4, 5);
  sort2(7, 8); sort2(0, 3); sort2(5, 8); sort2(4, 7); sort2(3, 6); sort2(1, 4); sort2(2, 5); sort2(4, 7);
  sort2(4, 2); sort2(6, 4); sort2(4, 2);
  return p[4];
}

}  // namespace

void fillDisparityHoles(cv::Mat& disparity, const cv::Mat& previous, bool use_previous, bool use_median) {
  CV_Assert(disparity.type() == CV_32FC1);
  const bool have_prev = use_previous && !previous.empty() && previous.size() == disparity.size() &&
                         previous.type() == CV_32FC1;
  if (!have_prev && !use_median) return;
  const int w = disparity.cols, h = disparity.rows;
  // Fill values are computed from the unfilled map (a copy), then written, so that fills do not cascade.
  thread_local cv::Mat input_buffer;
  cv::Mat& input = input_buffer;
  disparity.copyTo(input);
  const float inf = std::numeric_limits<float>::infinity();
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& range) {
    for (int y = range.start; y < range.end; ++y) {
      const float* row = input.ptr<float>(y);
      const float* prev = have_prev ? previous.ptr<float>(y) : nullptr;
      float* out = disparity.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        if (!std::isnan(row[x])) continue;
        if (prev && !std::isnan(prev[x])) {
          out[x] = prev[x];
          continue;
        }
        if (!use_median) continue;
        // Invalid neighbours and those outside the image count as +inf, as in the paper's pseudo-code:
        // the median is then finite only when at least five of the nine are valid.
        float v[9];
        int n = 0, valid = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          const int yy = y + dy;
          const float* r = (yy >= 0 && yy < h) ? input.ptr<float>(yy) : nullptr;
          for (int dx = -1; dx <= 1; ++dx, ++n) {
            const int xx = x + dx;
            const float value = (r && xx >= 0 && xx < w) ? r[xx] : inf;
            v[n] = std::isnan(value) ? inf : value;
            valid += v[n] < inf;
          }
        }
        if (valid >= 5) out[x] = median9(v);  // most holes (the band left of the search range) stop here
      }
    }
  });
}

void disparityToDepth(const cv::Mat& disparity, double focal_px, double baseline_m, cv::Mat& depth,
                      double doffs_px) {
  CV_Assert(disparity.type() == CV_32FC1);
  depth.create(disparity.size(), CV_32FC1);
  const float fb = static_cast<float>(focal_px * baseline_m);
  const float doffs = static_cast<float>(doffs_px);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    float* z = depth.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const float dd = d[x] - doffs;
      z[x] = dd > 0.0f ? fb / dd : nan;  // NaN > 0 is false
    }
  }
}

}  // namespace stm
