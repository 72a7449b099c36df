#include "stereo_terrain_mapping/core/synthetic/fisheye_view.h"

#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace stm {

FisheyeLens fisheyeLensFor(const PinholeCamera& pinhole) {
  FisheyeLens lens;
  lens.size = cv::Size(pinhole.width, pinhole.height);
  lens.K = cv::Matx33d(pinhole.fx, 0, pinhole.cx, 0, pinhole.fy, pinhole.cy, 0, 0, 1);
  lens.D = cv::Vec4d(0.0035, 0.0007, -0.002, 0.0002);  // TUM-VI's cam0 rounded: a few thousandths
  return lens;
}

FisheyeView::FisheyeView(const PinholeCamera& pinhole, const FisheyeLens& lens) {
  // Each raw pixel's ray (cv::fisheye::undistortPoints: normalised coordinates), then where the pinhole
  // camera saw it.
  std::vector<cv::Point2f> raw;
  raw.reserve(static_cast<size_t>(lens.size.area()));
  for (int v = 0; v < lens.size.height; ++v)
    for (int u = 0; u < lens.size.width; ++u) raw.emplace_back(static_cast<float>(u), static_cast<float>(v));
  std::vector<cv::Point2f> rays;
  cv::fisheye::undistortPoints(raw, rays, lens.K, lens.D);
  map_x_.create(lens.size, CV_32FC1);
  map_y_.create(lens.size, CV_32FC1);
  for (int v = 0, i = 0; v < lens.size.height; ++v)
    for (int u = 0; u < lens.size.width; ++u, ++i) {
      map_x_.at<float>(v, u) = static_cast<float>(pinhole.fx * rays[i].x + pinhole.cx);
      map_y_.at<float>(v, u) = static_cast<float>(pinhole.fy * rays[i].y + pinhole.cy);
    }
}

void FisheyeView::apply(const cv::Mat& rendered, cv::Mat& raw) const {
  cv::remap(rendered, raw, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

}  // namespace stm
