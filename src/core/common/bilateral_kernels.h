// The bilateral filter's window loop (bilateral_filter.cpp), vectorised with Highway and picked at run time
// like the matcher's and the terrain's kernels: 16 pixels a step with AVX-512, 8 with AVX2, 4 with SSE4.
// A vector of pixels keeps its sums in registers over the whole window, so each tap costs two loads and
// no store (GCC's vectorised loop, taps outside and pixels inside, loaded and stored both sums each tap).
// Private to bilateral_filter.cpp.
#pragma once

#include <cstddef>

namespace stm {
namespace bilateral_kernels {

// What one row needs. `centre` points at the row's first pixel in a padded copy of the image: `radius`
// rows above and below and `radius` columns left and right exist, and every pixel without a value (the
// padding included) holds `far`, a value beyond three sigmas of any other, so its biweight is exactly 0.
struct Window {
  const float* centre;
  ptrdiff_t stride;            // floats from one padded row to the next
  int radius;
  const float* space_weights;  // (2 radius + 1)^2, row by row
  float inv_c2;                // 1 / (3 sigma_range)^2
  float far, missing;          // the sentinel; what a pixel without a value gets in the output
};

// Pixels xa..xb-1 of the row into out (indexed like the row: out[x]). Returns the first x not done; the
// caller does the rest with filterPixel. Where xb is at least a vector's width, that is none: the last
// vector ends at xb and may write out[x] for x < xa too, `missing` where the row has no value (so the
// caller fills out[0, xa) with `missing` first).
int filterRow(const Window& w, int xa, int xb, float* out);

// One pixel, the same sums in the same order.
float filterPixel(const Window& w, int x);

}  // namespace bilateral_kernels
}  // namespace stm
