// The SAD matcher's two hot loops, compiled for several instruction sets with Highway and picked at run
// time (SSE2/SSSE3/SSE4 on any x86-64, AVX2 and AVX-512 where the CPU has them): a portable binary that
// still uses the widest vectors of the machine it runs on. Vectors are capped at 16 lanes of uint16, so
// any multiple of 16 disparities works on every target (32 lanes on AVX-512 when the range is a multiple
// of 32). Private to sad_matcher.cpp.
#pragma once

#include <cstdint>

namespace stm {
namespace sad {

// colsum[x * nd + d'] += |la[x] - ra[x + d']| - |ls[x] - rs[x + d']|, wrapping in 16 bits; la/ra or
// ls/rs may be null to skip adding or removing a row.
void updateColumnSums(const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int width,
                      int num_disp, uint16_t* colsum);

struct RowParams {
  int width, num_disp, radius, base;  // base = min_disparity + num_disparities - 1
  bool parabola;                      // sub-pixel fit: parabola, else equiangular
  int uniqueness_ratio;               // percent, 0 = off
};

// Rows entering and leaving the vertical window when it moves down one row (all null: the column sums are
// up to date already).
struct RowUpdate {
  const uint8_t *add_left = nullptr, *add_right = nullptr, *sub_left = nullptr, *sub_right = nullptr;
};

// Each pixel's three costs around its winner, for the sub-pixel fit (width + 16 entries each).
struct FitCosts {
  int32_t *minus, *centre, *plus;
};

// Moves the column sums down by `update` as it goes, slides the SAD window along the row and writes each
// pixel's winning reversed index d' (-1 when invalid) and the costs around it. Without right_cost, the
// pixels left of x = base, which the matcher clears, may get -1 without a search. `buf` holds num_disp window
// sums. right_cost/right_index (width + base + 16 entries, may be null) collect right-reference winners for
// the left-right check.
void matchRow(uint16_t* colsum, const RowUpdate& update, const RowParams& p, uint16_t* buf, int32_t* best_index,
              const FitCosts& fit, uint16_t* right_cost, uint16_t* right_index);

// The row's sub-pixel disparities from matchRow's winners (best_index: width + 16 entries), NaN where
// invalid.
void fitRow(const int32_t* best_index, const FitCosts& fit, int width, int base, bool parabola, float* out);

}  // namespace sad
}  // namespace stm
