// Semi-global matcher (Hirschmueller's SGM), our own rather than cv::StereoSGBM: SGBM costs 3-4x StereoBM,
// too slow for a robot's CPU. Built for speed (sgm_kernels.h):
// - costs: the edge images' SAD over a small window (the SAD matcher's column sums), or census codes'
//   Hamming distance (StereoConfig::sgm_cost);
// - 3 paths (left, right, straight from the image edge) run in one pass, so no cost volume is stored: a
//   row's costs and path costs stay in cache; 4 paths (left, right, up, down) store the path from below
//   (8 bits a cost) in a first pass upwards; 8 paths add the diagonals, the first pass storing sums;
// - 8-bit costs and path costs (32 disparities a vector with AVX2), 16-bit sums; P2 lowered across
//   intensity edges;
// - on two threads the top half runs downwards and the bottom half upwards, each from its image edge, so
//   neither repeats rows (with 3 paths the bottom half's vertical path comes from below); more bands start
//   with warm-up rows.
// The winner, the sub-pixel fit, the uniqueness and left-right checks and the invalid left band are the
// SAD matcher's, so the hole filler and speckle filter after it see the same kind of output.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/stereo/stereo_config.h"

namespace stm {

class SgmMatcher {
 public:
  explicit SgmMatcher(const StereoConfig& config = StereoConfig());
  void setConfig(const StereoConfig& config);
  const StereoConfig& config() const { return config_; }

  // left, right: rectified grey levels (the census and P2 read them); left_edges, right_edges: their
  // prefiltered edge images (xSobelPrefilter; the edge SAD reads them); all CV_8UC1 of one size.
  // disparity: CV_32FC1, left reference, pixels; NaN where no disparity was found.
  void compute(const cv::Mat& left, const cv::Mat& right, const cv::Mat& left_edges, const cv::Mat& right_edges,
               cv::Mat& disparity);

 private:
  // One thread's rows [y0, y1) and its buffers; arrays of path costs keep 32 readable values around them.
  struct Band {
    int y0 = 0, y1 = 0;
    std::vector<uint8_t> cost, from_left, volume8;
    std::vector<uint16_t> colsum, volume16;
    std::vector<uint8_t> vertical[2][3], vertical_min[2][3];
    uint8_t* prev_rows[3] = {nullptr, nullptr, nullptr};
    std::vector<int32_t> best_index, minus, centre, plus;
    std::vector<uint16_t> right_cost, right_index;
  };
  // What a pass stores or adds: nothing, one path (uint8), or sums of paths (uint16), one row per band row.
  enum class Volume { kNone, kStore8, kAdd8, kStore16, kAdd16 };
  struct Pass {
    int vertical_mask;  // paths from the previous row (sgm_kernels.h RowIO)
    bool horizontal;    // and the paths from the left and right
    Volume volume;
  };

  void census(const cv::Mat& image, std::vector<cv::Mat>& planes) const;
  void runBand(Band& band, const cv::Mat& left, cv::Mat& disparity);
  // This row's costs; for the edge SAD the band's column sums move to it first (count: rows done so far).
  void rowCosts(Band& band, int y, int dy, int count, int start, uint8_t* cost);
  // Path costs over rows start, start + dy, ... until stop (exclusive); rows before emit_from (in pass
  // order) only build the vertical paths' state. Rows that select write their disparities.
  void pass(Band& band, const cv::Mat& left, const Pass& spec, int start, int stop, int dy, int emit_from,
            cv::Mat& disparity);

  StereoConfig config_;
  std::vector<uint8_t> p2_lut_;
  std::vector<cv::Mat> left_planes_, right_census_, right_planes_;  // census, bit-sliced (CV_16UC1); then
                                                                    // the right's padded
  cv::Mat left_edges_, right_edges_padded_;           // the edge SAD's inputs (shallow, padded copy)
  std::vector<Band> bands_;
  cv::Size size_;
};

}  // namespace stm
