#include "stereo_terrain_mapping/core/stereo/sad_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>

namespace stm {
namespace {

// Costs are stored per pixel in reversed disparity order, d' = (min + num - 1) - d, so that the right
// image pixels of one left pixel's candidates are contiguous and increasing in memory: the right row padded
// by P = min + num - 1 columns on the left holds R(x - d) at index x + d'.

constexpr uint16_t kInvalidCost = 0xFFFF;

struct BandContext {
  const cv::Mat* left;
  const cv::Mat* right_padded;
  int width, height, num_disp, radius, base;  // base = min + num - 1
  const StereoConfig* config;
};

// colsum[x][d'] += AD(row_add) - AD(row_sub); AD(row) = |L(row, x) - Rpad(row, x + d')|.
// Either row may be -1 (skip). Arithmetic wraps: the sums themselves never exceed 16 bits.
void updateColumnSums(const BandContext& c, int row_add, int row_sub, uint16_t* colsum) {
  const int w = c.width, nd = c.num_disp;
  const uint8_t* la = row_add >= 0 ? c.left->ptr<uint8_t>(row_add) : nullptr;
  const uint8_t* ra = row_add >= 0 ? c.right_padded->ptr<uint8_t>(row_add) : nullptr;
  const uint8_t* ls = row_sub >= 0 ? c.left->ptr<uint8_t>(row_sub) : nullptr;
  const uint8_t* rs = row_sub >= 0 ? c.right_padded->ptr<uint8_t>(row_sub) : nullptr;
  for (int x = 0; x < w; ++x) {
    uint16_t* cs = colsum + static_cast<size_t>(x) * nd;
#if CV_SIMD128
    const cv::v_uint8x16 lva = cv::v_setall_u8(la ? la[x] : 0), lvs = cv::v_setall_u8(ls ? ls[x] : 0);
    for (int j = 0; j < nd; j += 16) {
      cv::v_uint16x8 c0 = cv::v_load(cs + j), c1 = cv::v_load(cs + j + 8);
      if (la) {
        cv::v_uint16x8 a0, a1;
        cv::v_expand(cv::v_absdiff(lva, cv::v_load(ra + x + j)), a0, a1);
        c0 = cv::v_add_wrap(c0, a0);
        c1 = cv::v_add_wrap(c1, a1);
      }
      if (ls) {
        cv::v_uint16x8 s0, s1;
        cv::v_expand(cv::v_absdiff(lvs, cv::v_load(rs + x + j)), s0, s1);
        c0 = cv::v_sub_wrap(c0, s0);
        c1 = cv::v_sub_wrap(c1, s1);
      }
      cv::v_store(cs + j, c0);
      cv::v_store(cs + j + 8, c1);
    }
#else
    for (int j = 0; j < nd; ++j) {
      int v = cs[j];
      if (la) v += std::abs(la[x] - ra[x + j]);
      if (ls) v -= std::abs(ls[x] - rs[x + j]);
      cs[j] = static_cast<uint16_t>(v);
    }
#endif
  }
}

// Sub-pixel offset of the minimum in d' index units, from the costs either side.
inline float subpixelOffset(int cm, int c0, int cp, SubpixelMethod method) {
  if (method == SubpixelMethod::kParabola) {
    const int denom = cm - 2 * c0 + cp;
    return denom > 0 ? 0.5f * static_cast<float>(cm - cp) / static_cast<float>(denom) : 0.0f;
  }
  // Equiangular (symmetric V) fit: SAD grows about linearly away from the true minimum, so a V fits it
  // better than a parabola and shows less pull towards integer disparities.
  const int rise = std::max(cm, cp) - c0;
  return rise > 0 ? 0.5f * static_cast<float>(cm - cp) / static_cast<float>(rise) : 0.0f;
}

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
  BandContext c{&left, &right_padded, left.cols, left.rows, config_.num_disparities, config_.window_size / 2,
                config_.min_disparity + config_.num_disparities - 1, &config_};
  const int w = c.width, h = c.height, nd = c.num_disp, r = c.radius, base = c.base;
  BandBuffers& B = bands_[band];
  B.colsum.assign(static_cast<size_t>(w) * nd, 0);
  const bool lr = config_.left_right_check;
  if (lr) {
    B.right_cost.resize(static_cast<size_t>(w) + base + 16);
    B.right_index.resize(B.right_cost.size());
  }
  B.best_index.resize(w);
  auto clampRow = [h](int y) { return std::clamp(y, 0, h - 1); };
  for (int k = -r; k <= r; ++k) updateColumnSums(c, clampRow(y0 + k), -1, B.colsum.data());

  std::vector<uint16_t> buf(nd);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const uint16_t* cs = B.colsum.data();
  for (int y = y0; y < y1; ++y) {
    if (y > y0) updateColumnSums(c, clampRow(y + r), clampRow(y - r - 1), B.colsum.data());
    float* out = disparity.ptr<float>(y);
    if (lr) {
      std::fill(B.right_cost.begin(), B.right_cost.end(), kInvalidCost);
      std::fill(B.right_index.begin(), B.right_index.end(), 0);
    }
    // Window sums at x = 0 with replicated borders, then slide along the row.
    std::fill(buf.begin(), buf.end(), 0);
    for (int k = -r; k <= r; ++k) {
      const uint16_t* col = cs + static_cast<size_t>(std::clamp(k, 0, w - 1)) * nd;
      for (int j = 0; j < nd; ++j) buf[j] = static_cast<uint16_t>(buf[j] + col[j]);
    }
    for (int x = 0; x < w; ++x) {
      // Candidates whose right pixel would fall left of the image (d > x) are not valid.
      const int first_valid = std::max(0, base - x);
      int best = -1;
      uint16_t best_cost = kInvalidCost;
#if CV_SIMD128
      // Slide the window sums one column and take their minimum in the same pass.
      cv::v_uint16x8 vmin = cv::v_setall_u16(kInvalidCost);
      if (x > 0) {
        const uint16_t* add = cs + static_cast<size_t>(std::min(x + r, w - 1)) * nd;
        const uint16_t* sub = cs + static_cast<size_t>(std::max(x - r - 1, 0)) * nd;
        for (int j = 0; j < nd; j += 8) {
          const cv::v_uint16x8 v =
              cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(&buf[j]), cv::v_load(add + j)), cv::v_load(sub + j));
          cv::v_store(&buf[j], v);
          vmin = cv::v_min(vmin, v);
        }
      } else {
        for (int j = 0; j < nd; j += 8) vmin = cv::v_min(vmin, cv::v_load(&buf[j]));
      }
      if (first_valid == 0) {
        best_cost = cv::v_reduce_min(vmin);
        const cv::v_uint16x8 vbest = cv::v_setall_u16(best_cost);
        for (int j = 0; j < nd; j += 8) {
          const int mask = cv::v_signmask(cv::v_load(&buf[j]) == vbest);
          if (mask) {
            best = j + __builtin_ctz(static_cast<unsigned>(mask));
            break;
          }
        }
      } else {
        for (int j = first_valid; j < nd; ++j)
          if (buf[j] < best_cost) best_cost = buf[best = j];
      }
#else
      if (x > 0) {
        const uint16_t* add = cs + static_cast<size_t>(std::min(x + r, w - 1)) * nd;
        const uint16_t* sub = cs + static_cast<size_t>(std::max(x - r - 1, 0)) * nd;
        for (int j = 0; j < nd; ++j) buf[j] = static_cast<uint16_t>(buf[j] + add[j] - sub[j]);
      }
      for (int j = first_valid; j < nd; ++j)
        if (buf[j] < best_cost) best_cost = buf[best = j];
#endif
      B.best_index[x] = best;
      // A minimum on the edge of the search range (or of the valid candidates) is out of range: no
      // disparity rather than a clipped one.
      if (best <= first_valid || best >= nd - 1) {
        out[x] = nan;
        B.best_index[x] = -1;
      } else {
        bool ok = true;
        if (config_.uniqueness_ratio > 0) {
          uint16_t second = kInvalidCost;
          for (int j = first_valid; j < nd; ++j)
            if ((j < best - 1 || j > best + 1) && buf[j] < second) second = buf[j];
          ok = static_cast<int>(second) * 100 > static_cast<int>(best_cost) * (100 + config_.uniqueness_ratio);
        }
        if (ok) {
          const float off = subpixelOffset(buf[best - 1], best_cost, buf[best + 1], config_.subpixel);
          out[x] = static_cast<float>(base - best) - off;
        } else {
          out[x] = nan;
          B.best_index[x] = -1;
        }
      }
      if (lr) {
        // Right-reference winner for every right pixel x + d' - base this left pixel can match.
        uint16_t* rc = &B.right_cost[x];
        uint16_t* ri = &B.right_index[x];
        for (int j = first_valid; j < nd; ++j)
          if (buf[j] < rc[j]) {
            rc[j] = buf[j];
            ri[j] = static_cast<uint16_t>(j);
          }
      }
    }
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
