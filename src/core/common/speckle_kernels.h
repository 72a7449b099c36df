// The speckle filter's per-pixel tests (speckle_filter.cpp) as bit masks of a row, 64 pixels a word, from
// Highway kernels picked at run time like the matchers'. The filter then walks the set bits (the runs'
// starts and ends, the vertical links) instead of branching at every pixel: on KITTI's sparse disparity
// maps (a run every 5 pixels) the branch at each run's end mispredicted and the labelling cost 2 ms of a
// 9 ms frame. Private to speckle_filter.cpp.
#pragma once

#include <cstddef>
#include <cstdint>

namespace stm {
namespace speckle {

inline size_t maskWords(int cols) { return (static_cast<size_t>(cols) + 63) / 64; }

// Bit x of the words (x / 64, bit x % 64), for x < cols; bits from cols on are 0.
//   valid: v[x] is not NaN.
//   linked: |v[x] - v[x - 1]| <= max_diff (0 at x = 0 and where either is NaN).
//   vertical (if u is not null): |v[x] - u[x]| <= max_diff (0 where either is NaN).
void rowMasks(const float* v, const float* u, int cols, float max_diff, uint64_t* valid, uint64_t* linked,
              uint64_t* vertical);

}  // namespace speckle
}  // namespace stm
