#include "stereo_terrain_mapping/core/stereo/sad_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>

#include "src/core/stereo/sad_kernels.h"

namespace stm {
namespace {

// Costs are stored per pixel in reversed disparity order, d' = (min + num - 1) - d, so that the right
// image pixels of one left pixel's candidates are contiguous and increasing in memory: the right row padded
// by P = min + num - 1 columns on the left holds R(x - d) at index x + d'. The vectorised loops live in
// sad_kernels.cpp.
constexpr uint16_t kInvalidCost = 0xFFFF;

}  // namespace

SadMatcher::SadMatcher(const StereoConfig& config) { setConfig(config); }

void SadMatcher::setConfig(const StereoConfig& config) {
  config_ = config;
  config_.repair();
}

void SadMatcher::compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity) {
  CV_Assert(left.type() == CV_8UC1 && right.type() == CV_8UC1 && left.size() == right.size());
  const int base = config_.min_disparity + config_.num_disparities - 1;
  // 16 extra columns on the right keep the vector loads of the last pixels inside the buffer.
  cv::copyMakeBorder(right, right_padded_, 0, 0, base, 16, cv::BORDER_REPLICATE);
  disparity.create(left.size(), CV_32FC1);
  const int num_bands = std::max(1, std::min(cv::getNumThreads(), left.rows / 32));
  if (static_cast<int>(bands_.size()) < num_bands) bands_.resize(num_bands);
  cv::parallel_for_(
      cv::Range(0, num_bands),
      [&](const cv::Range& r) {
        for (int b = r.start; b < r.end; ++b) {
          const int y0 = left.rows * b / num_bands, y1 = left.rows * (b + 1) / num_bands;
          computeBand(left, right_padded_, y0, y1, b, disparity);
        }
      },
      num_bands);
}

void SadMatcher::computeBand(const cv::Mat& left, const cv::Mat& right_padded, int y0, int y1, int band,
                             cv::Mat& disparity) {
  const int w = left.cols, h = left.rows, nd = config_.num_disparities, r = config_.window_size / 2;
  const int base = config_.min_disparity + config_.num_disparities - 1;
  BandBuffers& B = bands_[band];
  B.colsum.assign(static_cast<size_t>(w) * nd, 0);
  const bool lr = config_.left_right_check;
  if (lr) {
    B.right_cost.resize(static_cast<size_t>(w) + base + 16);
    B.right_index.resize(B.right_cost.size());
  }
  // Room for a whole last vector in the sub-pixel pass.
  B.best_index.assign(static_cast<size_t>(w) + 16, -1);
  B.fit_costs.assign(3 * (static_cast<size_t>(w) + 16), 0);
  const sad::FitCosts fit{B.fit_costs.data(), B.fit_costs.data() + w + 16, B.fit_costs.data() + 2 * (w + 16)};
  std::vector<uint16_t> buf(nd);
  auto row = [&](int y) { return std::clamp(y, 0, h - 1); };
  for (int k = -r; k <= r; ++k)
    sad::updateColumnSums(left.ptr<uint8_t>(row(y0 + k)), right_padded.ptr<uint8_t>(row(y0 + k)), nullptr, nullptr,
                          w, nd, B.colsum.data());
  const sad::RowParams params{w, nd, r, base, config_.subpixel == SubpixelMethod::kParabola, config_.uniqueness_ratio};
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int y = y0; y < y1; ++y) {
    sad::RowUpdate update;
    if (y > y0) {
      const int ya = row(y + r), ys = row(y - r - 1);
      update = {left.ptr<uint8_t>(ya), right_padded.ptr<uint8_t>(ya), left.ptr<uint8_t>(ys),
                right_padded.ptr<uint8_t>(ys)};
    }
    float* out = disparity.ptr<float>(y);
    if (lr) {
      std::fill(B.right_cost.begin(), B.right_cost.end(), kInvalidCost);
      std::fill(B.right_index.begin(), B.right_index.end(), 0);
    }
    sad::matchRow(B.colsum.data(), update, params, buf.data(), B.best_index.data(), fit,
                  lr ? B.right_cost.data() : nullptr, lr ? B.right_index.data() : nullptr);
    sad::fitRow(B.best_index.data(), fit, w, base, params.parabola, out);
    // Left of x = min_disparity + num_disparities - 1 some candidates d > x compare against the right
    // image's replicated padding, and the true match may lie outside the right image altogether: whatever
    // wins there is no measurement (up to half of these pixels were off by > 2 px near the bottom-left
    // of the synthetic frames, and fused into ghost surfaces below the ground). Invalid, as StereoBM
    // leaves that band; the hole filler and the mapping's other views cover it.
    std::fill(out, out + std::min(w, base), nan);
    if (lr) {
      for (int x = 0; x < w; ++x) {
        const int b = B.best_index[x];
        if (b < 0) continue;
        if (std::abs(static_cast<int>(B.right_index[x + b]) - b) > config_.left_right_max_diff) out[x] = nan;
      }
    }
  }
}

}  // namespace stm
