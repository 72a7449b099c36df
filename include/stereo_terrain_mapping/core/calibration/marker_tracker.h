// The coloured foot marker in one image (paper section V-A: a modified CAMShift on the marker's colour).
// cv::CamShift on the back-projection of a hue histogram follows the marker from frame to frame; the
// modification is the position it reports: the barycentre of the marker's pixels weighted by their
// saturation inside CAMShift's window, which is sub-pixel on anti-aliased edges where CAMShift's box is
// whole pixels. When the marker is lost (too little colour mass, a collapsed window) the tracker says so
// and searches the whole image for the largest blob of the colour.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace stm {

struct MarkerTrackerConfig {
  // The marker's colour in OpenCV's HSV (hue 0..180): green by default.
  int hue_min = 45, hue_max = 75;
  int saturation_min = 90, value_min = 40;
  int hue_bins = 30;
  double min_area_px = 12.0;       // a window holding less colour mass than this many full pixels: lost
  double min_fill = 0.35;          // colour mass over CAMShift's ellipse area; below: lost (spread-out noise)
  double max_area_fraction = 0.2;  // of the image: larger is not a marker
};

struct MarkerObservation {
  bool found = false;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // barycentre, px (pixel centres at integers)
  double confidence = 0.0;  // 0..1: the fill of the tracked ellipse
  double area_px = 0.0;     // colour mass in full pixels
  bool reacquired = false;  // found by the whole-image search this frame
};

class MarkerTracker {
 public:
  explicit MarkerTracker(const MarkerTrackerConfig& config = MarkerTrackerConfig());

  // bgr8 images; throws std::invalid_argument for another type.
  MarkerObservation track(const cv::Mat& bgr);
  void reset() { tracking_ = false; }
  bool tracking() const { return tracking_; }
  const MarkerTrackerConfig& config() const { return config_; }

 private:
  bool acquire(cv::Rect* window) const;
  MarkerObservation measure(const cv::Rect& window) const;

  MarkerTrackerConfig config_;
  cv::Mat hist_;
  // Per-frame buffers, reused.
  cv::Mat hsv_, backproj_, weight_;
  cv::Rect window_;
  bool tracking_ = false;
};

}  // namespace stm
