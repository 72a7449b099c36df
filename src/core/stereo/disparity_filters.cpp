#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"

#include <limits>

#include "src/core/common/in_place_rows.h"
#include "src/core/stereo/hole_fill_kernels.h"

namespace stm {

void fillDisparityHoles(cv::Mat& disparity, const cv::Mat& previous, bool use_previous, bool use_median) {
  CV_Assert(disparity.type() == CV_32FC1);
  const bool have_prev = use_previous && !previous.empty() && previous.size() == disparity.size() &&
                         previous.type() == CV_32FC1;
  if (!have_prev && !use_median) return;
  const int w = disparity.cols;
  // Fill values are computed from the unfilled map, then written, so that fills do not cascade.
  filterRowsInPlace(&disparity, [&](int y, const float* above, const float* row, const float* below, float* out) {
    const hole_fill::Rows r{above, row, below, have_prev ? previous.ptr<float>(y) : nullptr, out, w, use_median};
    int x = 0;
    if (above && below && w > 2) {  // the kernel's vectors need both neighbour rows and columns
      hole_fill::fillPixel(r, 0);
      x = hole_fill::fillRow(r, 1, w - 1);
    }
    for (; x < w; ++x) hole_fill::fillPixel(r, x);
    return 0;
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
