#include "stereo_terrain_mapping/core/common/bilateral_filter.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/target_clones.h"

namespace stm {

namespace {

// Missing pixels hold this far sentinel: their difference to any value is beyond three sigmas, so the
// biweight gives them exactly 0 and 0 * sentinel stays 0 (a NaN would poison the sums). The tap loop then
// has no test at all and vectorises.
constexpr float kFar = 1e18f;

// Sums and weights of row y over [xa, xb). Taps in the outer loops, pixels of the row innermost:
// contiguous loads, one vector lane a pixel. Compiled twice, for AVX2 + FMA and for the baseline, and
// picked at load time: 8 lanes instead of SSE2's 4 where the CPU has them, with a portable binary.
STM_CLONES_X86_64_V3 void filterRow(const cv::Mat& clean, int y, int xa, int xb, int r, const float* space_weights,
                                    float inv_c2, float* sum, float* weight) {
  const int rows = clean.rows, cols = clean.cols;
  const float* c = clean.ptr<float>(y);
  std::fill(sum + xa, sum + xb, 0.0f);
  std::fill(weight + xa, weight + xb, 0.0f);
  for (int dy = -r; dy <= r; ++dy) {
    if (y + dy < 0 || y + dy >= rows) continue;
    const float* row = clean.ptr<float>(y + dy);
    for (int dx = -r; dx <= r; ++dx) {
      const float ws = space_weights[(dy + r) * (2 * r + 1) + dx + r];
      const int x0 = std::max(xa, -dx), x1 = std::min(xb, cols - dx);
      const float* nb = row + dx;
      for (int x = x0; x < x1; ++x) {
        const float d = nb[x] - c[x];
        const float t = std::max(0.0f, 1.0f - d * d * inv_c2);
        const float w = ws * t * t;
        sum[x] += w * nb[x];
        weight[x] += w;
      }
    }
  }
}

}  // namespace

void bilateralFilterMissing(const cv::Mat& src, float missing, int radius_px, double sigma_space_px,
                            double sigma_range, cv::Mat* dst) {
  CV_Assert(src.type() == CV_32FC1 && dst->data != src.data);
  dst->create(src.size(), CV_32FC1);
  const int r = std::max(0, radius_px);
  const int rows = src.rows, cols = src.cols;
  const bool nan_missing = std::isnan(missing);
  auto valid = [missing, nan_missing](float v) { return nan_missing ? v == v : v != missing; };
  // Missing pixels become the far sentinel kFar.
  // Kept between calls (per thread): allocating a frame-sized buffer each call costs page faults.
  // (References taken here: inside the parallel lambda a thread_local name would be the worker's own.)
  thread_local cv::Mat clean_buffer;
  thread_local std::vector<int> first_buffer, last_buffer;
  cv::Mat& clean = clean_buffer;
  std::vector<int>& first = first_buffer;
  std::vector<int>& last = last_buffer;
  clean.create(src.size(), CV_32FC1);
  first.assign(rows, cols);
  last.assign(rows, -1);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int y = band.start; y < band.end; ++y) {
      const float* in = src.ptr<float>(y);
      float* out = clean.ptr<float>(y);
      for (int x = 0; x < cols; ++x) out[x] = valid(in[x]) ? in[x] : kFar;
      int a = 0, b = cols - 1;
      while (a < cols && out[a] == kFar) ++a;
      while (b >= a && out[b] == kFar) --b;
      first[y] = a;
      last[y] = a < cols ? b : -1;
    }
  });
  const float inv_c2 = static_cast<float>(1.0 / (9.0 * sigma_range * sigma_range));
  std::vector<float> space_weights;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      space_weights.push_back(static_cast<float>(std::exp(-(dx * dx + dy * dy) / (2.0 * sigma_space_px * sigma_space_px))));
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    std::vector<float> sum(cols), weight(cols);
    for (int y = band.start; y < band.end; ++y) {
      float* out = dst->ptr<float>(y);
      // Only the span of this row's valid pixels needs sums (a height map is mostly unknown rows and row
      // ends); outside it every output is missing.
      const int xa = first[y], xb = last[y] + 1;
      if (xa >= xb) {
        std::fill(out, out + cols, missing);
        continue;
      }
      filterRow(clean, y, xa, xb, r, space_weights.data(), inv_c2, sum.data(), weight.data());
      const float* c = clean.ptr<float>(y);
      std::fill(out, out + xa, missing);
      std::fill(out + xb, out + cols, missing);
      for (int x = xa; x < xb; ++x) out[x] = c[x] != kFar ? sum[x] / weight[x] : missing;  // weight >= 1: centre tap
    }
  });
}

}  // namespace stm
