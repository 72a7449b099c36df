#include "stereo_terrain_mapping/core/terrain/height_filters.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/common/bilateral_filter.h"
#include "stereo_terrain_mapping/core/common/target_clones.h"
#include "src/core/common/in_place_rows.h"
#include "src/core/terrain/rim_kernels.h"

namespace stm {

int fillHeightHoles(cv::Mat* heights, const cv::Mat& previous, int min_neighbours) {
  CV_Assert(heights->type() == CV_32FC1);
  const bool use_previous = !previous.empty() && previous.size() == heights->size() && previous.type() == CV_32FC1;
  const int rows = heights->rows, cols = heights->cols;
  // The span of known input cells per row: outside the union of a row's and its neighbours' spans no
  // median is possible, only the previous value (most of a height map is unknown).
  std::vector<int> first(rows, cols), last(rows, -1);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const float* row = heights->ptr<float>(y);
      int a = 0, b = cols - 1;
      while (a < cols && std::isnan(row[a])) ++a;
      while (b >= a && std::isnan(row[b])) --b;
      first[y] = a;
      last[y] = a < cols ? b : -1;
    }
  });
  // Neighbours are read from the unfilled input, so filling does not spread.
  return static_cast<int>(
      filterRowsInPlace(heights, [&](int y, const float* above, const float* in, const float* below, float* out) {
        const float* prev = use_previous ? previous.ptr<float>(y) : nullptr;
        const float* neighbours[3] = {above, in, below};
        int lo = cols, hi = -1;
        for (int dy = -1; dy <= 1; ++dy)
          if (y + dy >= 0 && y + dy < rows) lo = std::min(lo, first[y + dy] - 1), hi = std::max(hi, last[y + dy] + 1);
        int filled = 0;
        for (int x = 0; x < cols; ++x) {
          if (!std::isnan(in[x])) continue;
          if (prev && !std::isnan(prev[x])) {
            out[x] = prev[x];
            ++filled;
            continue;
          }
          if (x < lo || x > hi) continue;
          float values[9];
          int n = 0;
          for (const float* row : neighbours) {
            if (!row) continue;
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
        return filled;
      }));
}

int fillStepGaps(cv::Mat* heights, const cv::Mat& riser, int max_gap, float min_step_m, float split_fraction,
                 cv::Mat* scratch, const StepGapFacing* facing) {
  CV_Assert(riser.type() == CV_32FC2 && riser.size() == heights->size());
  CV_Assert(heights->type() == CV_32FC1);
  if (max_gap <= 0) return 0;
  max_gap = std::min(max_gap, kMaxStepGap);
  // The widest run filled in any case (span's "none" is one more).
  const int facing_gap = facing ? std::min(std::max(facing->max_gap, max_gap), kMaxStepGap) : max_gap;
  // A run from first to last on its line faces the sensor (StepGapFacing) when its line is within 45 deg
  // of the ray to its middle and the lower level (a before, b after) is on the sensor's side.
  auto faces_sensor = [&](int line, bool along_x, int first, int last, float a, float b) {
    const float mid = 0.5f * (first + last) + 0.5f;  // cell centres
    const float dx = along_x ? mid - facing->sensor_x : line + 0.5f - facing->sensor_x;
    const float dy = along_x ? line + 0.5f - facing->sensor_y : mid - facing->sensor_y;
    const float along = along_x ? dx : dy, across = along_x ? dy : dx;
    if (!(std::fabs(along) >= std::fabs(across))) return false;
    // along > 0: the sensor is before `first`, so a is the near level.
    return along > 0.0f ? a < b : b < a;
  };
  const int rows = heights->rows, cols = heights->cols;
  // Per cell, the narrowest gap found so far (in scratch as the span, a float, beside a value plane):
  // runs of unknown cells between two known ones, first along the rows, then along the columns. One
  // pass over the cells each way, whatever the gaps.
  scratch->create(2 * rows, cols, CV_32FC1);
  cv::Mat span = scratch->rowRange(0, rows), value = scratch->rowRange(rows, 2 * rows);
  span.setTo(static_cast<float>(facing_gap + 1));
  // A run of unknown cells from index first to last (inclusive) on a line, with known a before and b after.
  auto run = [&](int line, bool along_x, int first, int last, float a, float b) {
    const int n = last - first + 1;
    if (n > facing_gap || !(std::fabs(a - b) > min_step_m)) return;
    if (n > max_gap && !faces_sensor(line, along_x, first, last, a, b)) return;
    auto cell = [&](int i) { return along_x ? cv::Point(i, line) : cv::Point(line, i); };
    // Where the riser stands: its points climb from a to b across the run (the fused model's foot of the
    // riser lies towards the lower level, its rounded lip towards the higher one), so a cell whose riser
    // points' mean height is on b's side of the threshold votes for b, with its point count. The split k
    // (cells before it take a, from it on b) is the one that disagrees with the fewest riser points;
    // among equals, the middle of the first and the last.
    const float t = std::min(a, b) + split_fraction * std::fabs(b - a);
    float seen = 0.0f, towards_b_before = 0.0f;  // riser points in the run; of them, on b's side before k
    float towards_a_total = 0.0f;
    float side[kMaxStepGap], weight[kMaxStepGap];
    for (int i = 0; i < n; ++i) {
      const cv::Vec2f r = riser.at<cv::Vec2f>(cell(first + i));
      weight[i] = r[1];
      side[i] = 0.0f;
      if (r[1] <= 0.0f) continue;
      const float mean_z = r[0] / r[1];
      const bool high = mean_z > t;
      side[i] = (high == (b > a)) ? 1.0f : -1.0f;  // +1: b's side
      seen += r[1];
      if (side[i] < 0) towards_a_total += r[1];
    }
    if (seen <= 0.0f) return;  // no riser seen in it: an ordinary hole
    // err(k) = b-side points before k + a-side points from k on.
    float best = std::numeric_limits<float>::max();
    int best_lo = 0, best_hi = 0;
    float a_from_k = towards_a_total;
    for (int k = 0; k <= n; ++k) {
      const float err = towards_b_before + a_from_k;
      if (err < best - 1e-6f) {
        best = err;
        best_lo = best_hi = k;
      } else if (err <= best + 1e-6f) {
        best_hi = k;
      }
      if (k < n) {
        if (side[k] > 0) towards_b_before += weight[k];
        if (side[k] < 0) a_from_k -= weight[k];
      }
    }
    int split = (best_lo + best_hi + 1) / 2;
    if (n >= 2) split = std::min(n - 1, std::max(1, split));  // the ramp below stays inside the gap
    for (int i = 0; i < n; ++i) {
      float& s = span.at<float>(cell(first + i));
      if (n < s) {
        s = static_cast<float>(n);
        // The split is good to about a cell: the cells either side of it take a quarter and three quarters
        // of the step, what a split as likely one cell either way gives on average.
        float v = i < split ? a : b;
        if (i == split - 1) v = a + 0.25f * (b - a);
        if (i == split) v = a + 0.75f * (b - a);
        value.at<float>(cell(first + i)) = v;
      }
    }
  };
  auto scan = [&](int line, bool along_x) {
    const int n = along_x ? cols : rows;
    auto at = [&](int i) { return along_x ? heights->at<float>(line, i) : heights->at<float>(i, line); };
    int last_known = -1;
    for (int i = 0; i < n; ++i) {
      const float h = at(i);
      if (std::isnan(h)) continue;
      if (last_known >= 0 && i - last_known > 1) run(line, along_x, last_known + 1, i - 1, at(last_known), h);
      last_known = i;
    }
  };
  // Rows in parallel, then columns in parallel (a cell's entries are written by one line of each).
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& r) {
    for (int y = r.start; y < r.end; ++y) scan(y, true);
  });
  cv::parallel_for_(cv::Range(0, cols), [&](const cv::Range& r) {
    for (int x = r.start; x < r.end; ++x) scan(x, false);
  });
  std::vector<int> filled_in(rows, 0);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& r) {
    for (int y = r.start; y < r.end; ++y) {
      const float* s = span.ptr<float>(y);
      const float* v = value.ptr<float>(y);
      float* out = heights->ptr<float>(y);
      for (int x = 0; x < cols; ++x)
        if (s[x] <= facing_gap) {
          out[x] = v[x];
          ++filled_in[y];
        }
    }
  });
  int filled = 0;
  for (int f : filled_in) filled += f;
  return filled;
}

namespace {

// One row of raiseCellsBelowSteps. Branch-free, so that GCC vectorises it (NaN compares false: an
// unknown neighbour is passed over, an unknown cell is left alone); the border's missing neighbours are
// the cell itself. 0.20 ms at 400x400 cells with a branch a cell.
STM_CLONES_X86_64_V3
int raiseRow(const float* in, const float* up, const float* down, const float* seen, int cols, float fraction,
             float min_step_m, float* out) {
  if (!up) up = in;
  if (!down) down = in;
  auto cell = [&](int x, float left, float right) {
    const float h = in[x];
    float highest = h;
    highest = left > highest ? left : highest;
    highest = right > highest ? right : highest;
    highest = up[x] > highest ? up[x] : highest;
    highest = down[x] > highest ? down[x] : highest;
    const float lifted = h + fraction * (highest - h), current = out[x];
    const bool raise = (seen[x] == seen[x]) & (highest - h > min_step_m);  // false for an unknown h
    out[x] = raise ? lifted : current;
    return static_cast<int>(raise);
  };
  if (cols < 2) return cols == 1 ? cell(0, in[0], in[0]) : 0;
  int raised = cell(0, in[0], in[1]) + cell(cols - 1, in[cols - 2], in[cols - 1]);
  for (int x = 1; x + 1 < cols; ++x) raised += cell(x, in[x - 1], in[x + 1]);
  return raised;
}

}  // namespace

int raiseCellsBelowSteps(cv::Mat* heights, const cv::Mat& observed, float fraction, float min_step_m) {
  CV_Assert(heights->type() == CV_32FC1);
  CV_Assert(observed.type() == CV_32FC1 && observed.size() == heights->size());
  if (!(fraction > 0.0f)) return 0;
  // From the input as it was: a raised cell does not raise the next.
  const int cols = heights->cols;
  return static_cast<int>(
      filterRowsInPlace(heights, [&](int y, const float* up, const float* in, const float* down, float* out) {
        return raiseRow(in, up, down, observed.ptr<float>(y), cols, fraction, min_step_m, out);
      }));
}

int erodeOcclusionRims(cv::Mat* heights, const Eigen::Vector2f& sensor_cell, int cells, int lookahead,
                       float step_up_m, cv::Mat* mask) {
  CV_Assert(heights->type() == CV_32FC1);
  if (cells <= 0) return 0;
  const int rows = heights->rows, cols = heights->cols;
  const cv::Mat& h = *heights;
  // Only cells with an unknown one within `cells` (a square) can be rims: find them with one erosion of
  // the known mask (the grid's border counts as known), and walk the rays from those alone.
  cv::Mat& interior = *mask;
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
  // Decide on the input for every cell first, then remove: a removed cell must not make its neighbour a
  // rim. The decisions are lists of cells, one per band of rows: a few thousand cells, where a mask of the
  // grid took a pass to write and another to apply.
  const int bands = std::max(1, std::min(cv::getNumThreads(), rows / 16));
  std::vector<std::vector<int32_t>> rims(bands);
  const rim_kernels::RimGrid grid{h.ptr<float>(0), h.step1(), rows, cols, sensor_cell.x(), sensor_cell.y(),
                                  cells, lookahead, step_up_m};
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      std::vector<int32_t>& rim = rims[b];
      size_t count = 0;
      for (int y = rows * b / bands; y < rows * (b + 1) / bands; ++y) {
        rim.resize(count + cols + 16);  // findRims's room; the capacity stays after the first rows
        count += rim_kernels::findRims(grid, y, interior.ptr<uint8_t>(y), rim.data() + count);
      }
      rim.resize(count);
    }
  }, bands);
  int removed = 0;
  for (const std::vector<int32_t>& rim : rims) {
    for (const int32_t i : rim) heights->ptr<float>(i / cols)[i % cols] = std::numeric_limits<float>::quiet_NaN();
    removed += static_cast<int>(rim.size());
  }
  return removed;
}

void smoothHeights(const cv::Mat& heights, int radius_cells, double sigma_space_cells, double sigma_height_m,
                   cv::Mat* smoothed) {
  bilateralFilterMissing(heights, std::numeric_limits<float>::quiet_NaN(), radius_cells, sigma_space_cells,
                         sigma_height_m, smoothed);
}

}  // namespace stm
