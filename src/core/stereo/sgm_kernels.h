// The semi-global matcher's hot loops (sgm_matcher.cpp), compiled for several instruction sets with Highway
// and picked at run time, as the SAD matcher's (sad_kernels.h). Costs and path costs are 8-bit, sums of
// paths 16-bit, vectorised over 16 or 32 disparities at a time; per pixel they are stored in the SAD
// matcher's reversed order
// d' = (min + num - 1) - d, so that a left pixel's candidates are contiguous in the right row padded by
// base = min + num - 1 columns on its left. Private to sgm_matcher.cpp.
#pragma once

#include <cstdint>

#include "src/core/stereo/sad_kernels.h"

namespace stm {
namespace sgm {

// Census transform of one row: bit b of pixel x is set where the b-th neighbour of the win_w x win_h window
// (row-major, centre left out) is darker than the centre. rows: the win_h image rows around this one, each
// padded by win_w / 2 replicated pixels on both sides. Bits are sliced into planes of 16: planes[k][x]
// holds bits 16k..16k+15.
void censusRow(const uint8_t* const* rows, int width, int win_w, int win_h, int num_planes, uint16_t* const* planes);

// cost[x * nd + d'] = Hamming distance between the left census at x and the right census at x + d' of the
// padded right planes (base columns on the left, 16 on the right). Candidates whose right pixel lies left of
// the image (d > x) cost invalid_cost.
void censusCostRow(const uint16_t* const* left, const uint16_t* const* right_padded, int num_planes, int width,
                   int num_disp, int base, uint8_t invalid_cost, uint8_t* cost);

// The column sums colsum[x][d'] (the SAD matcher's) updated by `update` as sad::updateColumnSums does,
// then cost[x * nd + d'] = the (2 radius + 1)-wide sum of them around x, shifted right by `shift`;
// invalid_cost where d > x.
void sadCostRow(uint16_t* colsum, const sad::RowUpdate& update, int width, int num_disp, int radius, int base,
                int shift, uint8_t invalid_cost, uint8_t* cost);

// Smoothness penalties: p1 for a 1 px step, p2_lut[|I(p) - I(q)|] for a larger one between a pixel p and
// its predecessor q on the path (P2 lowered across intensity edges, where depth edges are).
struct Penalties {
  uint8_t p1;             // on the paths along the rows
  const uint8_t* p2_lut;  // 256 entries
  uint8_t p1_vertical;    // on the paths that step between rows (StereoConfig::sgm_p1_vertical)
};

struct SelectParams {
  int width, num_disp, base;
  int uniqueness_ratio;  // percent, 0 = off
  int border_uniqueness_ratio;  // percent, for the pixels x < base (the left border)
  int emit_from;         // pixels left of it get no winner (base, or 0 to match the left border too)
  int right_until;       // with Winners::right_cost: left pixels below it update the right-reference winners
  // The uniqueness ratio at column x.
  int uniquenessAt(int x) const { return x < base ? border_uniqueness_ratio : uniqueness_ratio; }
};

// Each pixel's winner over its summed costs: the reversed index d' (-1 where none: a minimum on the edge of
// the range or of the valid candidates, or not unique), the costs around it for the sub-pixel fit (width +
// 16 entries each) and, where right_cost is not null, the right-reference winners for the left-right check
// (those of right pixels x + d' - base that left pixels below SelectParams::right_until can match). The
// right winners are kRightBuffers arrays of right_stride entries (width + base + 16 at least), left pixel x
// updating array x % kRightBuffers: one array for all would have each pixel load the values its neighbour
// just stored, shifted by one lane, which the CPU cannot forward from the store (the left-right check took
// 1.5-2x the time of the mode without it). mergeRightWinners makes them one.
constexpr int kRightBuffers = 4;
struct Winners {
  int32_t *best_index, *minus, *centre, *plus;
  uint16_t *right_cost, *right_index;
  size_t right_stride;
};

// The right winners of the kRightBuffers arrays merged into the first, entries [0, count): the lowest cost,
// on a tie the one the row's pixel order met first (from the right: the lowest d', x + d' fixed; else the highest), as one
// array updated by every pixel in that order would hold.
void mergeRightWinners(uint16_t* right_cost, uint16_t* right_index, size_t stride, size_t count, bool from_right);

// One row of a pass. Path arrays hold width * num_disp values, per pixel a block in d' order, with 32
// readable values before and after.
struct RowIO {
  const uint8_t* cost;             // this row's costs
  const uint8_t* image;            // this row's grey levels (the P2 of each step)
  const uint8_t* prev_image;       // the previous row's in pass order; null on a pass's first row
  int vertical_mask;               // paths from the previous row: bit 0 straight, 1 from x - 1, 2 from x + 1
  const uint8_t* const* prev;      // 3 arrays: the previous row's paths, by the mask's bits
  const uint8_t* const* prev_min;  // and their minimum per pixel (unread on a pass's first row)
  uint8_t* const* cur;             // this row's
  uint8_t* const* cur_min;
  bool horizontal;                 // also the paths from the left and from the right
  uint8_t* from_left;              // scratch for the path from the left
  const uint8_t* carried8;         // a stored path to add (4 paths' second pass), or null
  const uint16_t* carried16;       // stored sums to add (8 paths' second pass), or null
  uint16_t* store16;               // 8 paths' first pass: receives the sums, no winners
  bool state_only;                 // only the vertical paths (warm-up rows; 4 paths' first pass)
};

// The row's path costs along the vertical paths in the mask and (if horizontal) the ones from the left and
// from the right; unless state_only their sum with the carried ones, and the winners (unless store16).
void aggregateRow(const RowIO& io, int width, int num_disp, const Penalties& pen, const SelectParams& select,
                  const Winners& out);

}  // namespace sgm
}  // namespace stm
