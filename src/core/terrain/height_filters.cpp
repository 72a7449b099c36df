#include "stereo_terrain_mapping/core/terrain/height_filters.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/common/bilateral_filter.h"
#include "stereo_terrain_mapping/core/common/fast_math.h"

namespace stm {

int fillHeightHoles(cv::Mat* heights, const cv::Mat& previous, int min_neighbours, cv::Mat* scratch) {
  CV_Assert(heights->type() == CV_32FC1);
  const bool use_previous = !previous.empty() && previous.size() == heights->size() && previous.type() == CV_32FC1;
  heights->copyTo(*scratch);  // neighbours are read from the unfilled input, so filling does not spread
  const int rows = heights->rows, cols = heights->cols;
  // The span of known input cells per row: outside the union of a row's and its neighbours' spans no
  // median is possible, only the previous value (most of a height map is unknown).
  std::vector<int> first(rows, cols), last(rows, -1);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const float* row = scratch->ptr<float>(y);
      int a = 0, b = cols - 1;
      while (a < cols && std::isnan(row[a])) ++a;
      while (b >= a && std::isnan(row[b])) --b;
      first[y] = a;
      last[y] = a < cols ? b : -1;
    }
  });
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

int erodeOcclusionRims(cv::Mat* heights, const Eigen::Vector2f& sensor_cell, int cells, int lookahead,
                       float step_up_m, cv::Mat* mask) {
  CV_Assert(heights->type() == CV_32FC1);
  if (cells <= 0) return 0;
  const int rows = heights->rows, cols = heights->cols;
  mask->create(rows, cols, CV_8UC1);
  const cv::Mat& h = *heights;
  // Only cells with an unknown one within `cells` (a square) can be rims: find them with one erosion of
  // the known mask (the grid's border counts as known), and walk the rays from those alone.
  thread_local cv::Mat interior_buffer;
  cv::Mat& interior = interior_buffer;
  interior.create(rows, cols, CV_8UC1);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const float* row = h.ptr<float>(y);
      uint8_t* k = interior.ptr<uint8_t>(y);
      for (int x = 0; x < cols; ++x) k[x] = row[x] == row[x] ? 255 : 0;  // not NaN, branch-free
    }
  });
  cv::erode(interior, interior, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * cells + 1, 2 * cells + 1)),
            cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(255));
  // Decide on the input for every cell first, then remove: a removed cell must not make its neighbour a rim.
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const float* row = h.ptr<float>(y);
      const uint8_t* inside = interior.ptr<uint8_t>(y);
      uint8_t* m = mask->ptr<uint8_t>(y);
      for (int x = 0; x < cols; ++x) {
        m[x] = 0;
        const float z = row[x];
        if (inside[x] || std::isnan(z)) continue;
        Eigen::Vector2f away(x + 0.5f - sensor_cell.x(), y + 0.5f - sensor_cell.y());
        const float norm = away.norm();
        if (norm < 1.0f) continue;
        away /= norm;
        int gap = 0;
        for (int k = 1; k <= cells && !gap; ++k) {
          const int px = fastFloor(x + 0.5f + k * away.x()), py = fastFloor(y + 0.5f + k * away.y());
          if (px < 0 || py < 0 || px >= cols || py >= rows) break;  // the grid's border is no gap
          if (std::isnan(h.at<float>(py, px))) gap = k;
        }
        if (!gap) continue;
        bool step_up = false;
        for (int j = gap + 1; j <= gap + lookahead; ++j) {
          const int qx = fastFloor(x + 0.5f + j * away.x()), qy = fastFloor(y + 0.5f + j * away.y());
          if (qx < 0 || qy < 0 || qx >= cols || qy >= rows) break;
          const float q = h.at<float>(qy, qx);
          if (std::isnan(q)) continue;
          step_up = q > z + step_up_m;
          break;
        }
        m[x] = step_up ? 0 : 1;
      }
    }
  });
  std::atomic<int> removed{0};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    int n = 0;
    for (int y = band.start; y < band.end; ++y) {
      float* row = heights->ptr<float>(y);
      const uint8_t* m = mask->ptr<uint8_t>(y);
      for (int x = 0; x < cols; ++x) {
        n += m[x];
        row[x] = m[x] ? nan : row[x];
      }
    }
    removed += n;
  });
  return removed;
}

void smoothHeights(const cv::Mat& heights, int radius_cells, double sigma_space_cells, double sigma_height_m,
                   cv::Mat* smoothed) {
  bilateralFilterMissing(heights, std::numeric_limits<float>::quiet_NaN(), radius_cells, sigma_space_cells,
                         sigma_height_m, smoothed);
}

}  // namespace stm
