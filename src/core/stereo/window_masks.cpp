#include "stereo_terrain_mapping/core/stereo/window_masks.h"

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace stm {

int maskUnreliableWindows(const cv::Mat& left, const cv::Mat& left_edges, const WindowMaskConfig& c,
                          cv::Mat* disparity, cv::Mat* a, cv::Mat* b) {
  CV_Assert(left.type() == CV_8UC1 && disparity->type() == CV_32FC1 && disparity->size() == left.size());
  const cv::Size window(c.window_size, c.window_size);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int cleared = 0;
  // Clears the disparities in roi where reject (roi's size) is set.
  auto clearWhere = [&](const cv::Mat& reject, const cv::Rect& roi) {
    for (int y = 0; y < roi.height; ++y) {
      const uint8_t* r = reject.ptr<uint8_t>(y);
      float* d = disparity->ptr<float>(roi.y + y) + roi.x;
      for (int x = 0; x < roi.width; ++x)
        if (r[x] && std::isfinite(d[x])) d[x] = nan, ++cleared;
    }
  };
  const cv::Rect whole(0, 0, left.cols, left.rows);
  // A rectangle grown by half a window on every side, within the image.
  const int r = c.window_size / 2;
  auto grown = [&](const cv::Rect& box) {
    return cv::Rect(box.x - r, box.y - r, box.width + 2 * r, box.height + 2 * r) & whole;
  };
  // Only windows within half a window of a saturated pixel can be mostly saturated: the saturation mask
  // looks at the saturated pixels' bounding box grown by that, nothing at all without any (most frames).
  // Its box filters over the whole image were two thirds of the stereo's filtering time (1.4 of 2.1 ms at
  // 640x480, 2-core EPYC VM). Filters on a view read the pixels around it, so the figures are the same.
  cv::Rect saturated;
  if (c.saturation_level > 0) {
    cv::threshold(left, *a, c.saturation_level - 1, 255, cv::THRESH_BINARY);
    const cv::Rect box = cv::boundingRect(*a);
    if (!box.empty()) saturated = grown(box);
  }
  const bool texture_mask = c.texture_threshold > 0.0 && !left_edges.empty();
  if (saturated.empty() && !texture_mask) return 0;
  // The window's mean |edge response| (|value - cap| of the edge image) over roi, for both masks. The
  // absolute differences are taken in b (full size) on roi grown by half a window, all the box filter on
  // the view reads.
  auto meanTexture = [&](const cv::Rect& roi, cv::Mat* texture) {
    const cv::Rect around = grown(roi);
    b->create(left.size(), CV_8UC1);
    cv::Mat diff = (*b)(around);
    cv::absdiff(left_edges(around), cv::Scalar(c.prefilter_cap), diff);
    cv::boxFilter((*b)(roi), *texture, CV_32F, window, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  };
  cv::Mat texture;  // over the whole image with the texture mask, else where the saturation mask needs it
  if (texture_mask) meanTexture(whole, &texture);
  if (!saturated.empty()) {
    // The saturated share of each window (a box mean of the 0/255 mask, in grey levels); a mostly saturated
    // window is cleared only where it is also flat: at the rim of a blown-out region the unsaturated part's
    // edges still match (on KITTI, clearing those cost 1-2 points of bad-1.0). The flatness is looked at
    // only in the mostly saturated windows' bounding box: the saturated pixels' box can be most of the
    // image (a KITTI sky), and its float box filter was half the filtering time there (1.6 ms of 3.4).
    cv::Mat share, reject;
    cv::boxFilter((*a)(saturated), share, CV_8U, window, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
    cv::threshold(share, reject, 255.0 * c.max_saturated_fraction, 255, cv::THRESH_BINARY);
    const cv::Rect rejected = cv::boundingRect(reject);
    if (!rejected.empty()) {
      const cv::Rect roi = rejected + saturated.tl();
      cv::Mat reject_roi = reject(rejected);
      if (!left_edges.empty()) {
        cv::Mat local;
        if (!texture_mask) meanTexture(roi, &local);
        cv::Mat flat;
        cv::compare(texture_mask ? texture(roi) : local, c.saturated_texture, flat, cv::CMP_LT);
        cv::bitwise_and(reject_roi, flat, reject_roi);
      }
      clearWhere(reject_roi, roi);
    }
  }
  if (texture_mask) {
    cv::compare(texture, c.texture_threshold, *a, cv::CMP_LT);
    clearWhere(*a, whole);
  }
  return cleared;
}

}  // namespace stm
