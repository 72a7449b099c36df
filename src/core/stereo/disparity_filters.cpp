#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"

#include <algorithm>
#include <limits>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "src/core/stereo/hole_fill_kernels.h"

namespace stm {

void fillDisparityHoles(cv::Mat& disparity, const cv::Mat& previous, bool use_previous, bool use_median) {
  CV_Assert(disparity.type() == CV_32FC1);
  const bool have_prev = use_previous && !previous.empty() && previous.size() == disparity.size() &&
                         previous.type() == CV_32FC1;
  if (!have_prev && !use_median) return;
  const int w = disparity.cols, h = disparity.rows;
  // Fill values are computed from the unfilled map, then written, so that fills do not cascade. The map is
  // filled in place, a band of rows per thread, top down: each band keeps the unfilled copies of the row
  // above the one it fills and of that row itself, and, taken before any band starts, of the rows on
  // either side of it (its neighbours' to fill). A copy of the whole map cost a third of the filter.
  const int num_bands = std::max(1, std::min(cv::getNumThreads(), h / 16));
  std::vector<float> saved(static_cast<size_t>(num_bands) * 3 * w);
  auto buffer = [&](int band, int k) { return saved.data() + (static_cast<size_t>(band) * 3 + k) * w; };
  auto band_start = [&](int band) { return h * band / num_bands; };
  for (int b = 0; b < num_bands; ++b) {  // 0: the row above the band, 1: the row below it
    if (band_start(b) > 0) std::copy_n(disparity.ptr<float>(band_start(b) - 1), w, buffer(b, 0));
    if (band_start(b + 1) < h) std::copy_n(disparity.ptr<float>(band_start(b + 1)), w, buffer(b, 1));
  }
  cv::parallel_for_(
      cv::Range(0, num_bands),
      [&](const cv::Range& range) {
        for (int b = range.start; b < range.end; ++b) {
          const int y0 = band_start(b), y1 = band_start(b + 1);
          float* above = buffer(b, 0);  // the unfilled rows y - 1 and y, 0 and 2 in turn
          float* row = buffer(b, 2);
          for (int y = y0; y < y1; ++y) {
            float* out = disparity.ptr<float>(y);
            std::copy_n(out, w, row);
            const float* below = y + 1 >= h   ? nullptr
                                 : y + 1 == y1 ? buffer(b, 1)
                                               : disparity.ptr<float>(y + 1);
            const float* prev = have_prev ? previous.ptr<float>(y) : nullptr;
            const hole_fill::Rows r{y > 0 ? above : nullptr, row, below, prev, out, w, use_median};
            int x = 0;
            if (r.above && r.below && w > 2) {  // the kernel's vectors need both neighbour rows and columns
              hole_fill::fillPixel(r, 0);
              x = hole_fill::fillRow(r, 1, w - 1);
            }
            for (; x < w; ++x) hole_fill::fillPixel(r, x);
            std::swap(above, row);
          }
        }
      },
      num_bands);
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
