#include "stereo_terrain_mapping/core/stereo/edge_prefilter.h"

#include <algorithm>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>

namespace stm {

void xSobelPrefilter(const cv::Mat& src, cv::Mat& dst, int cap) {
  CV_Assert(src.type() == CV_8UC1);
  dst.create(src.size(), CV_8UC1);
  const int w = src.cols, h = src.rows;
  // Fused 3x3 Sobel-x, clip and shift, one pass over the image (cv::Sobel + saturate would take three).
  cv::parallel_for_(cv::Range(0, h), [&](const cv::Range& range) {
    std::vector<uint8_t> pad(3 * (w + 2));
    for (int y = range.start; y < range.end; ++y) {
      const uint8_t* rows[3] = {src.ptr<uint8_t>(std::max(y - 1, 0)), src.ptr<uint8_t>(y),
                                src.ptr<uint8_t>(std::min(y + 1, h - 1))};
      // Replicate one column on each side so that the inner loop has no border cases.
      uint8_t* p[3];
      for (int k = 0; k < 3; ++k) {
        p[k] = &pad[k * (w + 2)];
        std::copy(rows[k], rows[k] + w, p[k] + 1);
        p[k][0] = rows[k][0];
        p[k][w + 1] = rows[k][w - 1];
      }
      uint8_t* out = dst.ptr<uint8_t>(y);
      int x = 0;
#if CV_SIMD128
      const cv::v_int16x8 vcap = cv::v_setall_s16(static_cast<short>(cap));
      const cv::v_int16x8 vzero = cv::v_setzero_s16();
      for (; x + 16 <= w; x += 16) {
        cv::v_int16x8 acc[2];
        for (int half = 0; half < 2; ++half) {
          const int xx = x + 8 * half;
          auto ld = [&](int k, int dx) { return cv::v_reinterpret_as_s16(cv::v_load_expand(p[k] + xx + 1 + dx)); };
          const cv::v_int16x8 d0 = ld(0, 1) - ld(0, -1);
          const cv::v_int16x8 d1 = ld(1, 1) - ld(1, -1);
          const cv::v_int16x8 d2 = ld(2, 1) - ld(2, -1);
          const cv::v_int16x8 s = d0 + d1 + d1 + d2;
          acc[half] = cv::v_min(cv::v_max(s, vzero - vcap), vcap) + vcap;
          acc[half] = cv::v_max(acc[half], vzero);
        }
        cv::v_store(out + x, cv::v_pack_u(acc[0], acc[1]));
      }
#endif
      for (; x < w; ++x) {
        const int s = (p[0][x + 2] - p[0][x]) + 2 * (p[1][x + 2] - p[1][x]) + (p[2][x + 2] - p[2][x]);
        out[x] = static_cast<uint8_t>(std::clamp(s, -cap, cap) + cap);
      }
    }
  });
}

}  // namespace stm
