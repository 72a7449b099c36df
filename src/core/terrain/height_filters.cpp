#include "stereo_terrain_mapping/core/terrain/height_filters.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/bilateral_filter.h"

namespace stm {

int fillHeightHoles(cv::Mat* heights, const cv::Mat& previous, int min_neighbours, cv::Mat* scratch) {
  CV_Assert(heights->type() == CV_32FC1);
  const bool use_previous = !previous.empty() && previous.size() == heights->size() && previous.type() == CV_32FC1;
  heights->copyTo(*scratch);  // neighbours are read from the unfilled input, so filling does not spread
  const int rows = heights->rows, cols = heights->cols;
  // The span of known input cells per row: outside the union of a row's and its neighbours' spans no
  // median is possible, only the previous value (most of a height map is unknown).
  std::vector<int> first(rows, cols), last(rows, -1);
  for (int y = 0; y < rows; ++y) {
    const float* row = scratch->ptr<float>(y);
    for (int x = 0; x < cols; ++x)
      if (!std::isnan(row[x])) {
        first[y] = std::min(first[y], x);
        last[y] = x;
      }
  }
  const int bands = std::max(1, cv::getNumThreads()) * 4;
  std::vector<int> filled_in(bands, 0);
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      int filled = 0;
      for (int y = rows * b / bands; y < rows * (b + 1) / bands; ++y) {
        float* out = heights->ptr<float>(y);
        const float* prev = use_previous ? previous.ptr<float>(y) : nullptr;
        int lo = cols, hi = -1;
        for (int dy = -1; dy <= 1; ++dy)
          if (y + dy >= 0 && y + dy < rows) lo = std::min(lo, first[y + dy] - 1), hi = std::max(hi, last[y + dy] + 1);
        for (int x = 0; x < cols; ++x) {
          if (!std::isnan(out[x])) continue;
          if (prev && !std::isnan(prev[x])) {
            out[x] = prev[x];
            ++filled;
            continue;
          }
          if (x < lo || x > hi) continue;
          float values[9];
          int n = 0;
          for (int dy = -1; dy <= 1; ++dy) {
            if (y + dy < 0 || y + dy >= rows) continue;
            const float* row = scratch->ptr<float>(y + dy);
            for (int dx = -1; dx <= 1; ++dx) {
              if (x + dx < 0 || x + dx >= cols) continue;
              if (!std::isnan(row[x + dx])) values[n++] = row[x + dx];
            }
          }
          if (n < std::max(1, min_neighbours)) continue;
          std::nth_element(values, values + n / 2, values + n);
          out[x] = values[n / 2];
          ++filled;
        }
      }
      filled_in[b] = filled;
    }
  });
  int filled = 0;
  for (int f : filled_in) filled += f;
  return filled;
}

int removeHeightSpeckles(cv::Mat* heights, int max_size, double max_diff_m, cv::Mat* buffer, cv::Mat* scratch) {
  CV_Assert(heights->type() == CV_32FC1);
  if (max_size <= 0) return 0;
  // Millimetres in int16 (+-32 m: far beyond a height map's span); unknown = the speckle value itself, which
  // filterSpeckles leaves alone.
  constexpr int16_t kUnknown = std::numeric_limits<int16_t>::min();
  buffer->create(heights->size(), CV_16SC1);
  for (int y = 0; y < heights->rows; ++y) {
    const float* h = heights->ptr<float>(y);
    int16_t* b = buffer->ptr<int16_t>(y);
    for (int x = 0; x < heights->cols; ++x)
      b[x] = std::isnan(h[x]) ? kUnknown
                              : static_cast<int16_t>(std::max(-32000.0f, std::min(32000.0f, std::round(h[x] * 1000.0f))));
  }
  cv::filterSpeckles(*buffer, kUnknown, max_size, std::max(1.0, max_diff_m * 1000.0), *scratch);
  int removed = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = 0; y < heights->rows; ++y) {
    float* h = heights->ptr<float>(y);
    const int16_t* b = buffer->ptr<int16_t>(y);
    for (int x = 0; x < heights->cols; ++x)
      if (b[x] == kUnknown && !std::isnan(h[x])) {
        h[x] = nan;
        ++removed;
      }
  }
  return removed;
}

void smoothHeights(const cv::Mat& heights, int radius_cells, double sigma_space_cells, double sigma_height_m,
                   cv::Mat* smoothed) {
  bilateralFilterMissing(heights, std::numeric_limits<float>::quiet_NaN(), radius_cells, sigma_space_cells,
                         sigma_height_m, smoothed);
}

}  // namespace stm
