#include "stereo_terrain_mapping/core/common/bilateral_filter.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "src/core/common/bilateral_kernels.h"

namespace stm {

namespace {

// Missing pixels hold this far sentinel: their difference to any value is beyond three sigmas, so the
// biweight gives them exactly 0 and 0 * sentinel stays 0 (a NaN would poison the sums). The padding
// around the image holds it too, so the window loop has no test at all.
constexpr float kFar = 1e18f;

}  // namespace

void bilateralFilterMissing(const cv::Mat& src, float missing, int radius_px, double sigma_space_px,
                            double sigma_range, cv::Mat* dst) {
  CV_Assert(src.type() == CV_32FC1 && dst->data != src.data);
  dst->create(src.size(), CV_32FC1);
  const int r = std::max(0, radius_px);
  const int rows = src.rows, cols = src.cols;
  const bool nan_missing = std::isnan(missing);
  auto valid = [missing, nan_missing](float v) { return nan_missing ? v == v : v != missing; };
  // The image with missing pixels as kFar, inside a border of r sentinel pixels.
  // Kept between calls (per thread): allocating a frame-sized buffer each call costs page faults.
  // (References taken here: inside the parallel lambda a thread_local name would be the worker's own.)
  thread_local cv::Mat padded_buffer;
  thread_local std::vector<int> first_buffer, last_buffer;
  cv::Mat& padded = padded_buffer;
  std::vector<int>& first = first_buffer;
  std::vector<int>& last = last_buffer;
  padded.create(rows + 2 * r, cols + 2 * r, CV_32FC1);
  const cv::Mat clean = padded(cv::Rect(r, r, cols, rows));
  for (int y = 0; y < r; ++y) {
    std::fill(padded.ptr<float>(y), padded.ptr<float>(y) + padded.cols, kFar);
    std::fill(padded.ptr<float>(rows + r + y), padded.ptr<float>(rows + r + y) + padded.cols, kFar);
  }
  first.assign(rows, cols);
  last.assign(rows, -1);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const float* in = src.ptr<float>(y);
      float* out = padded.ptr<float>(y + r);
      std::fill(out, out + r, kFar);
      std::fill(out + r + cols, out + 2 * r + cols, kFar);
      out += r;
      for (int x = 0; x < cols; ++x) out[x] = valid(in[x]) ? in[x] : kFar;
      int a = 0, b = cols - 1;
      while (a < cols && out[a] == kFar) ++a;
      while (b >= a && out[b] == kFar) --b;
      first[y] = a;
      last[y] = a < cols ? b : -1;
    }
  });
  std::vector<float> space_weights;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      space_weights.push_back(static_cast<float>(std::exp(-(dx * dx + dy * dy) / (2.0 * sigma_space_px * sigma_space_px))));
  bilateral_kernels::Window window;
  window.stride = static_cast<ptrdiff_t>(padded.step / sizeof(float));
  window.radius = r;
  window.space_weights = space_weights.data();
  window.inv_c2 = static_cast<float>(1.0 / (9.0 * sigma_range * sigma_range));
  window.far = kFar;
  window.missing = missing;
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    bilateral_kernels::Window w = window;
    for (int y = band.start; y < band.end; ++y) {
      float* out = dst->ptr<float>(y);
      // Only the span of this row's valid pixels needs sums (a height map is mostly unknown rows and row
      // ends); outside it every output is missing.
      const int xa = first[y], xb = last[y] + 1;
      if (xa >= xb) {
        std::fill(out, out + cols, missing);
        continue;
      }
      w.centre = clean.ptr<float>(y);
      std::fill(out, out + xa, missing);
      std::fill(out + xb, out + cols, missing);
      for (int x = bilateral_kernels::filterRow(w, xa, xb, out); x < xb; ++x) out[x] = bilateral_kernels::filterPixel(w, x);
    }
  });
}

}  // namespace stm
