// The terrain stage's filters on the height image (CV_32FC1, NaN unknown), on caller buffers that are
// reused from frame to frame.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace stm {

// The paper's hole filler: an unknown cell takes its value in `previous` (the last filtered map, same
// geometry; may be empty) where that is known, else the median of the known cells of its 3x3
// neighbourhood (at least min_neighbours of them), else stays unknown. In place, from the input as it
// was (no cascade). Returns the number of cells filled.
int fillHeightHoles(cv::Mat* heights, const cv::Mat& previous, int min_neighbours);

// Step gaps: a run of at most max_gap unknown cells along a row or a column, between two known cells that
// differ by more than min_step_m and with a riser's points in it, is filled with the two levels, split
// where the riser stands. riser (CV_32FC2): per cell, the sum of the heights of the steep points that fell
// in it and their count. Such a run is a riser with its lip and foot, whose points were left out as steep
// or next to steep. The fused model's riser climbs from one level to the other across the run, so a
// cell whose riser points lie mostly above min + split_fraction * step goes to the higher level. The two
// cells either side of the split take a quarter and three quarters of the step (the split is good to
// about a cell).
// Where both directions have a run, the narrower one decides. Judged on the input as it was (no
// cascade); in place, `scratch` reused between calls. Returns the number of cells filled.
//
// facing (optional): runs up to facing->max_gap wide are filled where the riser faces the sensor, seen
// along the line of sight: the run's line is within 45 deg of the direction from the sensor (cell
// coordinates: column, row) to the run, and its lower level is the one nearer the sensor. A stereo
// matcher's error at a riser lies along the ray, so the foot it leaves without points is radial, and
// wider the more the matcher smooths across the crease (the semi-global mode: 4-5 cm at 2 m, against 1-2
// for the local SAD). Runs across the line of sight, or below a riser facing away (the shadow behind a
// step down), keep max_gap: there a wide unknown run is ground the sensor did not see.
constexpr int kMaxStepGap = 20;
struct StepGapFacing {
  int max_gap;
  float sensor_x, sensor_y;
};
int fillStepGaps(cv::Mat* heights, const cv::Mat& riser, int max_gap, float min_step_m, float split_fraction,
                 cv::Mat* scratch, const StepGapFacing* facing = nullptr);

// Cells below a step: a known cell whose neighbour along x or y is higher by more than min_step_m is
// raised by `fraction` of the difference to its highest such neighbour. A cell's height is the highest
// point in it (what a foot placed there stands on). In a surface fused from stereo, a step's place is
// good to about a cell (the SAD window, the TSDF's voxels, the lip left out and put back): the cell
// below the step may hold its edge, and part of the way up is its expected height. With sharp input
// (points fused straight into the cells: the highest wins) fraction 0 is right. Only cells known in
// `observed` (CV_32FC1, NaN elsewhere: this update's own heights) are raised, so that a cell held from
// an earlier update is not raised again and again. Judged on the input as it was (no cascade). Returns
// the cells raised.
int raiseCellsBelowSteps(cv::Mat* heights, const cv::Mat& observed, float fraction, float min_step_m);

// The speckle part of the paper's filter is core/common/speckle_filter.h, shared with the disparities.

// Occlusion rims: a known cell with unknown ground within `cells` behind it (away from the sensor at
// sensor_cell, in cell coordinates: column, row) is made unknown, unless a higher surface comes next within
// `lookahead` cells (then the gap is the foot of a step up, hidden under its lip, and the cell is fine).
// At an occluding edge (a stone's or a landing's lip over ground it hides) block matching fattens the
// foreground and the fused model overhangs, by a centimetre or so: the rim is the least reliable part.
// `mask` is reused between calls. Returns the number of cells removed.
int erodeOcclusionRims(cv::Mat* heights, const Eigen::Vector2f& sensor_cell, int cells, int lookahead,
                       float step_up_m, cv::Mat* mask);

// Edge-preserving smoothing: a bilateral filter, sigma_space in cells and sigma_height in metres (steps
// much higher than sigma_height are kept sharp). Unknown cells stay unknown.
void smoothHeights(const cv::Mat& heights, int radius_cells, double sigma_space_cells, double sigma_height_m,
                   cv::Mat* smoothed);

}  // namespace stm
