// The speckle filter of the paper (section IV-A.2 on disparities; V-B applies it to the height map too):
// connected regions that are too small to be a surface are removed. One implementation for both.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace stm {

// Buffers reused from call to call, so that a frame allocates nothing once sizes settle.
struct SpeckleScratch {
  struct Run {
    int32_t row, begin, end;  // pixels [begin, end) of one row
  };
  // One band of rows, labelled by one thread with its own run numbers.
  struct Band {
    int y0 = 0, y1 = 0;
    std::vector<Run> runs;              // row by row, left to right
    std::vector<int32_t> parent;        // union-find over the band's runs
    std::vector<int32_t> row_start;     // runs of row y0 + i: [row_start[i], row_start[i + 1])
    std::vector<uint64_t> masks;        // one row's pixel tests, 64 pixels a word (speckle_kernels.h)
  };
  std::vector<Band> bands;
  std::vector<int32_t> parent;  // every band's runs, numbered band after band
  std::vector<int32_t> size;    // pixels per region, at its root
};

// values: CV_32FC1, NaN invalid. Two 4-neighbours are connected when their values differ by at most
// max_diff; every connected region of at most max_size pixels is set to NaN (the rule of
// cv::filterSpeckles). Returns the number of pixels removed.
//
// Our own rather than cv::filterSpeckles: that one wants int16 (two conversion passes over the image) and
// flood-fills pixel by pixel on one thread, 2.1 ms on a 640x480 disparity map here, as much as a fifth of
// the whole stereo step. This one finds runs of connected pixels along each row, then joins the runs of
// neighbouring rows that overlap by union-find, testing the overlap's pixels only until one pair connects:
// one pass over the pixels, the per-region work scales with the number of runs, and bands of rows are
// labelled in parallel, then joined along their seams.
int removeSpeckles(cv::Mat* values, int max_size, float max_diff, SpeckleScratch* scratch);

}  // namespace stm
