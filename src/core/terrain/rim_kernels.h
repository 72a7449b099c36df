// The occlusion-rim test of erodeOcclusionRims (height_filters.h), vectorised with Highway and picked at
// run time like the other kernels: a vector of cells walks its rays at once, each step one gather of the
// heights. The per-cell walk (a square root, a division and up to four bounds-tested reads a candidate) was
// the terrain filter's largest part on the mapping's clouds, whose sparse cells leave most of the grid
// near an unknown one: 0.68 ms of 4.8 at 400x400 cells on 2 cores. Private to height_filters.cpp.
#pragma once

#include <cstddef>
#include <cstdint>

namespace stm {
namespace rim_kernels {

struct RimGrid {
  const float* heights;  // row-major, NaN unknown
  size_t stride;         // floats from one row to the next
  int rows, cols;
  float sensor_x, sensor_y;  // the sensor, in cell coordinates (column, row)
  int cells, lookahead;      // erodeOcclusionRims's arguments
  float step_up_m;
};

// Row y's rims among the cells whose `inside` byte is 0 (not surrounded by known cells): their indices
// y * cols + x, ascending, written from out, which must have room for cols + 16. Returns how many.
size_t findRims(const RimGrid& g, int y, const uint8_t* inside, int32_t* out);

// One cell, the definition: known, with an unknown cell on its ray away from the sensor within `cells`
// steps (before the ray leaves the grid), and no known cell higher by more than step_up_m first beyond
// that gap within `lookahead` steps. Step k's cell is the floor of the cell's centre plus k unit steps.
bool isRim(const RimGrid& g, int x, int y);

}  // namespace rim_kernels
}  // namespace stm
