#include "stereo_terrain_mapping/core/terrain/height_filters.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "stereo_terrain_mapping/core/common/bilateral_filter.h"

namespace stm {

int fillHeightHoles(cv::Mat* heights, const cv::Mat& previous, int min_neighbours, cv::Mat* scratch) {
  CV_Assert(heights->type() == CV_32FC1);
  const bool use_previous = !previous.empty() && previous.size() == heights->size() && previous.type() == CV_32FC1;
  heights->copyTo(*scratch);  // neighbours are read from the unfilled input, so filling does not spread
  int filled = 0;
  const int rows = heights->rows, cols = heights->cols;
  for (int y = 0; y < rows; ++y) {
    float* out = heights->ptr<float>(y);
    for (int x = 0; x < cols; ++x) {
      if (!std::isnan(out[x])) continue;
      if (use_previous && !std::isnan(previous.at<float>(y, x))) {
        out[x] = previous.at<float>(y, x);
        ++filled;
        continue;
      }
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
  return filled;
}

void smoothHeights(const cv::Mat& heights, int radius_cells, double sigma_space_cells, double sigma_height_m,
                   cv::Mat* smoothed) {
  bilateralFilterMissing(heights, std::numeric_limits<float>::quiet_NaN(), radius_cells, sigma_space_cells,
                         sigma_height_m, smoothed);
}

}  // namespace stm
