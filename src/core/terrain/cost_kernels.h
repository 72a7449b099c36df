// The cost map's per-cell loops (edge cost from the height gradient, the weighted cost), vectorised with
// Highway and picked at run time like the terrain's point kernels (terrain_kernels.h). Branches on unknown
// (NaN) cells kept GCC from vectorising the plain loops: the edge term was 0.29 ms of the cost map's 0.73
// at 400x400 cells. Each kernel does whole vectors and returns where it stopped; cost_map.cpp does the
// rest and the borders. Private to cost_map.cpp.
#pragma once

namespace stm {
namespace cost_kernels {

struct EdgeTerms {
  float half, one;     // a central difference's scale (0.5 / (resolution k)), a one-sided one's (1 / (resolution k))
  float qa, qb, qc;    // the weighted slope's quadratic form: qa gx^2 + 2 qb gx gy + qc gy^2
  float free_slope, gain, frontier_cost;
};

// Cells x0.. of one row whose neighbours at +-1 and +-k columns and rows all exist (the caller's interior):
// row, the rows above and below, and k rows above and below. Returns the first x not done.
int edgeCostInterior(const float* row, const float* up, const float* down, const float* up_k, const float* down_k,
                     int k, int x0, int x1, const EdgeTerms& t, float* out);

struct CostTerms {
  float edge_weight, height_weight, ground, unknown;
};

// Cells 0.. of one row: unknown where the height is NaN, else min(100, edge_weight max(edge, spread[x / 2])
// + height_weight |h - ground|); without spread (null), the edge alone. Returns the first x not done.
int costRow(const float* h, const float* edge, const float* spread, int cols, const CostTerms& t, float* out);

}  // namespace cost_kernels
}  // namespace stm
