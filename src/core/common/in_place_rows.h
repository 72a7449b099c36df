// A three-row filter applied in place: each output row is computed from the unfiltered rows above, at and
// below it, without a copy of the whole image. One band of rows per thread, top down: a band keeps the
// unfiltered copies of the row above the one it writes and of that row itself, and, taken before any band
// starts, of the rows on either side of it (its neighbours' to write). A copy of a 640 KB image cost this
// VM about 60 us, a third of the stereo's hole filling; two short rows stay in L1. Private to the core.
#pragma once

#include <algorithm>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

namespace stm {

// fn(y, above, row, below, out) for every row y of the CV_32FC1 `image`: above and below are the unfiltered
// rows y - 1 and y + 1 (null outside the image), row the unfiltered row y, out the image's row y (to write;
// it holds row's values on entry). Rows of one band run in order on one thread; fn must not touch other
// rows of the image. Returns the sum of fn's results.
template <typename Fn>
long filterRowsInPlace(cv::Mat* image, const Fn& fn) {
  CV_Assert(image->type() == CV_32FC1);
  const int h = image->rows, w = image->cols;
  if (h == 0 || w == 0) return 0;
  const int num_bands = std::max(1, std::min(cv::getNumThreads(), h / 16));
  // Per band: 0 the row above it, 1 the row below it, 2 the working copy.
  std::vector<float> saved(static_cast<size_t>(num_bands) * 3 * w);
  std::vector<long> results(num_bands, 0);
  auto buffer = [&](int band, int k) { return saved.data() + (static_cast<size_t>(band) * 3 + k) * w; };
  auto band_start = [&](int band) { return h * band / num_bands; };
  for (int b = 0; b < num_bands; ++b) {
    if (band_start(b) > 0) std::copy_n(image->ptr<float>(band_start(b) - 1), w, buffer(b, 0));
    if (band_start(b + 1) < h) std::copy_n(image->ptr<float>(band_start(b + 1)), w, buffer(b, 1));
  }
  cv::parallel_for_(
      cv::Range(0, num_bands),
      [&](const cv::Range& range) {
        for (int b = range.start; b < range.end; ++b) {
          const int y0 = band_start(b), y1 = band_start(b + 1);
          float* above = buffer(b, 0);  // the unfiltered rows y - 1 and y: buffers 0 and 2 in turn
          float* row = buffer(b, 2);
          long sum = 0;
          for (int y = y0; y < y1; ++y) {
            float* out = image->ptr<float>(y);
            std::copy_n(out, w, row);
            const float* below = y + 1 >= h ? nullptr : y + 1 == y1 ? buffer(b, 1) : image->ptr<float>(y + 1);
            sum += fn(y, y > 0 ? above : nullptr, row, below, out);
            std::swap(above, row);
          }
          results[b] = sum;
        }
      },
      num_bands);
  long total = 0;
  for (long r : results) total += r;
  return total;
}

}  // namespace stm
