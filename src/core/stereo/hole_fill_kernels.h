// The disparity hole filler's row loop (disparity_filters.cpp), vectorised with Highway and picked at run
// time like the matcher's kernels. A vector of pixels without a hole costs one load and one compare; a
// vector with one takes its nine neighbours and their median for all its lanes at once, branch-free. The
// per-pixel loop spent most of its time on the band left of the search range (all holes, each with
// bounds tests on its nine neighbours): 0.36 ms at 640x480 on 2 cores, a tenth of the stereo step.
// Private to disparity_filters.cpp.
#pragma once

namespace stm {
namespace hole_fill {

// One row: the unfilled map's rows y - 1, y and y + 1 (above/below null at the image's top and bottom),
// the previous frame's row y (null: no temporal fill) and the output row y.
struct Rows {
  const float *above, *row, *below, *previous;
  float* out;
  int width;
  bool median;  // else only the temporal fill
};

// Pixels xa..xb-1 (1 <= xa, xb <= width - 1, above and below not null), whole vectors only; returns the
// first x not done, for fillPixel.
int fillRow(const Rows& r, int xa, int xb);

// One pixel, any x: the definition (fillDisparityHoles's header).
void fillPixel(const Rows& r, int x);

// The median of nine by a fixed exchange network (19 min/max pairs, after Paeth's and Devillard's
// opt_med9): each pair puts the smaller value first; the median ends in element 4. Branch-free, where
// std::nth_element on each hole cost more than the SAD search on KITTI's sparse maps.
inline constexpr int kMedian9Pairs[19][2] = {{1, 2}, {4, 5}, {7, 8}, {0, 1}, {3, 4}, {6, 7}, {1, 2},
                                             {4, 5}, {7, 8}, {0, 3}, {5, 8}, {4, 7}, {3, 6}, {1, 4},
                                             {2, 5}, {4, 7}, {4, 2}, {6, 4}, {4, 2}};

}  // namespace hole_fill
}  // namespace stm
