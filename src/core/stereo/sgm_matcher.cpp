#include "stereo_terrain_mapping/core/stereo/sgm_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>

#include "src/core/stereo/sad_kernels.h"
#include "src/core/stereo/sgm_kernels.h"

namespace stm {
namespace {

constexpr int kPad = 32;         // readable values around every path array (sgm_kernels.h)
constexpr int kWarmupRows = 24;  // rows a band starting inside the image runs before it emits
constexpr uint16_t kInvalidCost = 0xFFFF;

// The band's array of `size` values with kPad readable values on both sides.
template <typename T>
T* padded(std::vector<T>& v, size_t size) {
  if (v.size() < size + 2 * kPad) v.assign(size + 2 * kPad, 0);
  return v.data() + kPad;
}

}  // namespace

SgmMatcher::SgmMatcher(const StereoConfig& config) { setConfig(config); }

void SgmMatcher::setConfig(const StereoConfig& config) {
  config_ = config;
  config_.repair();
  // P2 across an intensity step g between a pixel and its predecessor on the path: P2 * s / (s + g), at
  // least P1 + 1 so that a jump still costs more than a slope.
  p2_lut_.resize(256);
  for (int g = 0; g < 256; ++g) {
    const double s = config_.sgm_p2_edge;
    const double p2 = s > 0.0 ? config_.sgm_p2 * s / (s + g) : config_.sgm_p2;
    p2_lut_[g] = static_cast<uint8_t>(std::max<double>(config_.sgm_p1 + 1, std::lround(p2)));
  }
}

void SgmMatcher::census(const cv::Mat& image, std::vector<cv::Mat>& planes) const {
  const int ww = config_.census_width, wh = config_.census_height;
  const int num_planes = (ww * wh - 1 + 15) / 16;
  planes.resize(num_planes);
  for (cv::Mat& p : planes) p.create(image.size(), CV_16UC1);
  cv::Mat src;
  cv::copyMakeBorder(image, src, wh / 2, wh / 2, ww / 2, ww / 2, cv::BORDER_REPLICATE);
  cv::parallel_for_(cv::Range(0, image.rows), [&](const cv::Range& r) {
    std::vector<const uint8_t*> rows(wh);
    std::vector<uint16_t*> out(num_planes);
    for (int y = r.start; y < r.end; ++y) {
      for (int k = 0; k < wh; ++k) rows[k] = src.ptr<uint8_t>(y + k);
      for (int k = 0; k < num_planes; ++k) out[k] = planes[k].ptr<uint16_t>(y);
      sgm::censusRow(rows.data(), image.cols, ww, wh, num_planes, out.data());
    }
  });
}

void SgmMatcher::compute(const cv::Mat& left, const cv::Mat& right, const cv::Mat& left_edges,
                         const cv::Mat& right_edges, cv::Mat& disparity) {
  CV_Assert(left.type() == CV_8UC1 && right.type() == CV_8UC1 && left.size() == right.size());
  const int base = config_.min_disparity + config_.num_disparities - 1;
  size_ = left.size();
  // The SAD matcher's layout: R(x - d) at column x + d' of the right inputs padded by base on the left, 16
  // extra columns on the right for the last vector loads.
  if (config_.sgm_cost == SgmCost::kCensus) {
    census(left, left_planes_);
    census(right, right_census_);
    right_planes_.resize(right_census_.size());
    for (size_t k = 0; k < right_census_.size(); ++k)
      cv::copyMakeBorder(right_census_[k], right_planes_[k], 0, 0, base, 16, cv::BORDER_REPLICATE);
  } else {
    CV_Assert(left_edges.type() == CV_8UC1 && right_edges.type() == CV_8UC1 && left_edges.size() == left.size() &&
              right_edges.size() == left.size());
    left_edges_ = left_edges;
    cv::copyMakeBorder(right_edges, right_edges_padded_, 0, 0, base, 16, cv::BORDER_REPLICATE);
  }
  disparity.create(left.size(), CV_32FC1);
  const int num_bands = std::max(1, std::min(cv::getNumThreads(), left.rows / 32));
  if (static_cast<int>(bands_.size()) != num_bands) bands_.assign(num_bands, Band());
  // Three paths run one pass downwards, in which every band but the first starts kWarmupRows early: the
  // first band takes as many more rows, so that every thread steps as many. (The other path counts pass
  // both ways, every band warming up at its inner edges.)
  const int warmup = config_.sgm_paths == 3 ? kWarmupRows : 0;
  const int per_band = (left.rows + warmup * (num_bands - 1)) / num_bands;
  for (int b = 0; b < num_bands; ++b) {
    bands_[b].y0 = b == 0 ? 0 : bands_[b - 1].y1;
    bands_[b].y1 = b + 1 == num_bands ? left.rows
                                      : (warmup ? bands_[b].y0 + per_band - (b == 0 ? 0 : warmup)
                                                : left.rows * (b + 1) / num_bands);
  }
  cv::parallel_for_(
      cv::Range(0, num_bands),
      [&](const cv::Range& r) {
        for (int b = r.start; b < r.end; ++b) runBand(bands_[b], left, disparity);
      },
      num_bands);
}

void SgmMatcher::runBand(Band& band, const cv::Mat& left, cv::Mat& disparity) {
  const int h = left.rows;
  const int up_start = std::min(h - 1, band.y1 - 1 + (band.y1 < h ? kWarmupRows : 0));
  const int down_start = std::max(0, band.y0 - (band.y0 > 0 ? kWarmupRows : 0));
  auto down = [&](const Pass& p) { pass(band, left, p, down_start, band.y1, 1, band.y0 - down_start, disparity); };
  auto up = [&](const Pass& p) { pass(band, left, p, up_start, band.y0 - 1, -1, up_start - (band.y1 - 1), disparity); };
  switch (config_.sgm_paths) {
    case 8:  // downwards storing five paths' sums, then upwards adding the three lower paths
      down({7, true, Volume::kStore16});
      up({7, false, Volume::kAdd16});
      return;
    case 4:
      // Upwards storing the path from below, then downwards with the others. Per row this costs as much
      // on a 96-row crop of KITTI (a 15 MB volume) as on the whole pair (60 MB): the volume's traffic is
      // not what makes 4 paths 1.7x 3 paths, the first pass's cost rows and path step are.
      up({1, false, Volume::kStore8});
      down({1, true, Volume::kAdd8});
      return;
    default:
      // Three paths in one pass, downwards in every band. The path from above lags on a surface slanted
      // in the image, as the ground is (it holds the smaller disparities of the rows above: -0.14 px on
      // test_stereo_semi_global's ground), and a band running upwards lags the other way: the bottom band
      // ran upwards once, to save its warm-up rows, and with two threads the ground stepped by 0.3 px at
      // the image's middle (KITTI 000146's bad-1.0 0.392, against 0.294 now).
      down({1, true, Volume::kNone});
  }
}

void SgmMatcher::pass(Band& band, const cv::Mat& left, const Pass& spec, int start, int stop, int dy, int emit_from,
                      cv::Mat& disparity) {
  const int w = left.cols, nd = config_.num_disparities;
  const int base = config_.min_disparity + config_.num_disparities - 1;
  const size_t row_size = static_cast<size_t>(w) * nd;
  const sgm::Penalties pen{static_cast<uint8_t>(config_.sgm_p1), p2_lut_.data(),
                           static_cast<uint8_t>(config_.sgmP1Vertical())};
  uint8_t* cost = padded(band.cost, row_size);
  uint8_t* from_left = padded(band.from_left, row_size);
  // Only the paths this pass steps (3 and 4 paths: the straight one); the kernel leaves the others alone.
  uint8_t* vertical[2][3] = {};
  uint8_t* vertical_min[2][3] = {};
  for (int i = 0; i < 2; ++i)
    for (int k = 0; k < 3; ++k)
      if (spec.vertical_mask & (1 << k)) {
        vertical[i][k] = padded(band.vertical[i][k], row_size);
        vertical_min[i][k] = padded(band.vertical_min[i][k], w);
      }
  const size_t band_rows = band.y1 - band.y0;
  // The stored path of 4 paths' first pass keeps every row's path, padded as the path arrays: each row is
  // the next row's predecessor.
  const size_t row_stride8 = row_size + kPad;
  if (spec.volume == Volume::kStore8) padded(band.volume8, row_stride8 * band_rows);
  if (spec.volume == Volume::kStore16 && band.volume16.size() < row_size * band_rows)
    band.volume16.resize(row_size * band_rows);
  band.best_index.assign(w + 16, -1);
  band.minus.assign(w + 16, 0);
  band.centre.assign(w + 16, 0);
  band.plus.assign(w + 16, 0);
  const bool selects = spec.volume != Volume::kStore8 && spec.volume != Volume::kStore16;
  // The left border's winners are checked left-right (sgm_left_border, stereo_config.h): its pixels
  // match right pixels left of base, whose own winners need the left pixels up to 2 base.
  const bool border = config_.sgm_left_border && selects;
  const bool lr = (config_.left_right_check || border) && selects;
  const int checked_until = config_.left_right_check ? w : std::min(w, base);
  const int right_until = config_.left_right_check ? w : std::min(w, 2 * base);
  const size_t right_stride = static_cast<size_t>(w) + base + 16;
  // Entries the pixels below right_until update (x + d'), and those the check reads.
  const size_t right_used = std::min(right_stride, static_cast<size_t>(right_until) + nd);
  if (lr) {
    band.right_cost.resize(sgm::kRightBuffers * right_stride);
    band.right_index.resize(band.right_cost.size());
  }
  const sgm::SelectParams select{w,
                                 nd,
                                 base,
                                 config_.uniqueness_ratio,
                                 config_.sgmBorderUniqueness(),
                                 border ? 0 : base,
                                 right_until};
  const sgm::Winners winners{band.best_index.data(),
                             band.minus.data(),
                             band.centre.data(),
                             band.plus.data(),
                             lr ? band.right_cost.data() : nullptr,
                             lr ? band.right_index.data() : nullptr,
                             right_stride};
  const sad::FitCosts fit{band.minus.data(), band.centre.data(), band.plus.data()};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  uint8_t* const* prev = vertical[1];
  uint8_t* const* prev_min = vertical_min[1];
  int count = 0;
  for (int y = start; y != stop; y += dy, ++count) {
    rowCosts(band, y, dy, count, start, cost);
    const bool emit = count >= emit_from;
    const size_t r = emit ? static_cast<size_t>(y - band.y0) : 0;
    uint8_t* cur[3] = {vertical[count % 2][0], vertical[count % 2][1], vertical[count % 2][2]};
    uint8_t* const* cur_min = vertical_min[count % 2];
    uint8_t* row8 = band.volume8.empty() ? nullptr : band.volume8.data() + kPad + row_stride8 * r;
    if (emit && spec.volume == Volume::kStore8) cur[0] = row8;  // the path goes straight to its store
    const sgm::RowIO io{cost,
                        left.ptr<uint8_t>(y),
                        count == 0 ? nullptr : left.ptr<uint8_t>(y - dy),
                        spec.vertical_mask,
                        prev,
                        prev_min,
                        cur,
                        cur_min,
                        spec.horizontal,
                        from_left,
                        emit && spec.volume == Volume::kAdd8 ? row8 : nullptr,
                        emit && spec.volume == Volume::kAdd16 ? band.volume16.data() + row_size * r : nullptr,
                        emit && spec.volume == Volume::kStore16 ? band.volume16.data() + row_size * r : nullptr,
                        !emit || spec.volume == Volume::kStore8};
    if (lr && emit)
      for (int k = 0; k < sgm::kRightBuffers; ++k) {
        std::fill_n(band.right_cost.begin() + k * right_stride, right_used, kInvalidCost);
        std::fill_n(band.right_index.begin() + k * right_stride, right_used, 0);
      }
    sgm::aggregateRow(io, w, nd, pen, select, winners);
    // The pixels' order in the kernel: the backward sweep where the pass has the horizontal paths.
    if (lr && emit)
      sgm::mergeRightWinners(band.right_cost.data(), band.right_index.data(), right_stride, right_used, spec.horizontal);
    std::copy(cur, cur + 3, band.prev_rows);
    prev = band.prev_rows;
    prev_min = cur_min;
    if (!emit || !selects) continue;
    float* out = disparity.ptr<float>(y);
    sad::fitRow(band.best_index.data(), fit, w, base, config_.subpixel == SubpixelMethod::kParabola, out);
    // Left of base the true match may lie outside the right image: without the border's left-right check
    // nothing is reported there, as by the SAD matcher.
    if (!border) std::fill(out, out + std::min(w, base), nan);
    if (lr)
      for (int x = 0; x < checked_until; ++x) {
        const int b = band.best_index[x];
        if (b >= 0 && std::abs(static_cast<int>(band.right_index[x + b]) - b) > config_.left_right_max_diff) out[x] = nan;
      }
  }
}

void SgmMatcher::rowCosts(Band& band, int y, int dy, int count, int start, uint8_t* cost) {
  const int w = size_.width, h = size_.height, nd = config_.num_disparities;
  const int base = config_.min_disparity + config_.num_disparities - 1;
  if (config_.sgm_cost == SgmCost::kCensus) {
    const int num_planes = static_cast<int>(left_planes_.size());  // at most 4: 64 bits
    const uint16_t* lp[4];
    const uint16_t* rp[4];
    for (int k = 0; k < num_planes; ++k) {
      lp[k] = left_planes_[k].ptr<uint16_t>(y);
      rp[k] = right_planes_[k].ptr<uint16_t>(y);
    }
    const int bits = config_.census_width * config_.census_height - 1;
    sgm::censusCostRow(lp, rp, num_planes, w, nd, base, static_cast<uint8_t>(bits), cost);
    return;
  }
  // The window's column sums follow the pass (downwards or upwards), one row in and one out per step.
  const int r = config_.sgm_window_size / 2;
  auto row = [h](int yy) { return std::clamp(yy, 0, h - 1); };
  auto edges = [&](int yy) { return left_edges_.ptr<uint8_t>(row(yy)); };
  auto right = [&](int yy) { return right_edges_padded_.ptr<uint8_t>(row(yy)); };
  sad::RowUpdate update;
  if (count == 0) {  // the window's rows but the last, which the cost kernel adds
    band.colsum.assign(static_cast<size_t>(w) * nd, 0);
    for (int k = -r; k < r; ++k)
      sad::updateColumnSums(edges(start + k), right(start + k), nullptr, nullptr, w, nd, band.colsum.data());
    update.add_left = edges(start + r);
    update.add_right = right(start + r);
  } else {
    const int in = y + dy * r, out = y - dy * (r + 1);
    update = {edges(in), right(in), edges(out), right(out)};
  }
  sgm::sadCostRow(band.colsum.data(), update, w, nd, r, base, StereoConfig::kSgmSadShift,
                  static_cast<uint8_t>(config_.sgmMaxCost()), cost);
}

}  // namespace stm
