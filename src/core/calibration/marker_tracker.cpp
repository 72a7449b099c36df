#include "stereo_terrain_mapping/core/calibration/marker_tracker.h"

#include <stdexcept>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace stm {

MarkerTracker::MarkerTracker(const MarkerTrackerConfig& config) : config_(config) {
  // A box histogram over the marker's hue range: the colour is known, nothing to learn.
  const int bins = std::max(2, config.hue_bins);
  hist_ = cv::Mat::zeros(bins, 1, CV_32F);
  for (int b = 0; b < bins; ++b) {
    const double hue = (b + 0.5) * 180.0 / bins;
    if (hue >= config.hue_min && hue <= config.hue_max) hist_.at<float>(b) = 255.0f;
  }
}

bool MarkerTracker::acquire(cv::Rect* window) const {
  cv::Mat binary, labels, stats, centroids;
  cv::threshold(weight_, binary, 0.5, 255, cv::THRESH_BINARY);
  binary.convertTo(binary, CV_8U);
  const int n = cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
  int best = -1, best_area = 0;
  const double max_area = config_.max_area_fraction * weight_.total();
  for (int i = 1; i < n; ++i) {
    const int area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area > best_area && area >= config_.min_area_px && area <= max_area) {
      best = i;
      best_area = area;
    }
  }
  if (best < 0) return false;
  const cv::Rect box(stats.at<int>(best, cv::CC_STAT_LEFT), stats.at<int>(best, cv::CC_STAT_TOP),
                     stats.at<int>(best, cv::CC_STAT_WIDTH), stats.at<int>(best, cv::CC_STAT_HEIGHT));
  const int pad = std::max(2, std::max(box.width, box.height) / 4);
  *window = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) &
            cv::Rect(0, 0, weight_.cols, weight_.rows);
  return true;
}

MarkerObservation MarkerTracker::measure(const cv::Rect& window) const {
  MarkerObservation o;
  const cv::Mat roi = weight_(window);
  const cv::Moments m = cv::moments(roi, false);
  o.area_px = m.m00;
  if (m.m00 < config_.min_area_px) return o;
  o.centre = Eigen::Vector2d(window.x + m.m10 / m.m00, window.y + m.m01 / m.m00);
  // Fill: the mass against the ellipse with the same second moments (4 pi sqrt(det) of the covariance).
  const double mu20 = m.mu20 / m.m00, mu02 = m.mu02 / m.m00, mu11 = m.mu11 / m.m00;
  const double det = std::max(1e-9, mu20 * mu02 - mu11 * mu11);
  const double ellipse_area = 4.0 * CV_PI * std::sqrt(det);
  o.confidence = std::min(1.0, m.m00 / ellipse_area);
  o.found = o.confidence >= config_.min_fill && m.m00 <= config_.max_area_fraction * weight_.total();
  return o;
}

MarkerObservation MarkerTracker::track(const cv::Mat& bgr) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw std::invalid_argument("MarkerTracker: needs a bgr8 image");
  cv::cvtColor(bgr, hsv_, cv::COLOR_BGR2HSV);
  const int channels[] = {0};
  const float hue_range[] = {0.0f, 180.0f};
  const float* ranges[] = {hue_range};
  cv::calcBackProject(&hsv_, 1, channels, hist_, backproj_, ranges);
  // Weight: in the marker's hue band, by saturation above the threshold (anti-aliased edges count in part),
  // scaled to 0..1 so that moments count pixels.
  weight_.create(bgr.size(), CV_32F);
  const float s_min = static_cast<float>(config_.saturation_min);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* h = hsv_.ptr<cv::Vec3b>(y);
    const uchar* b = backproj_.ptr<uchar>(y);
    float* w = weight_.ptr<float>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const float s = h[x][1];
      w[x] = (b[x] && h[x][2] >= config_.value_min && s >= s_min * 0.5f) ? std::min(1.0f, s / (2.0f * s_min)) : 0.0f;
    }
  }
  MarkerObservation o;
  if (tracking_) {
    cv::Mat backproj8;
    weight_.convertTo(backproj8, CV_8U, 255.0);
    cv::Rect w = window_;
    cv::CamShift(backproj8, w, cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 10, 0.5));
    const cv::Rect image(0, 0, bgr.cols, bgr.rows);
    w &= image;
    if (w.area() > 0) {
      // Pad the window so the barycentre sees the whole marker, anti-aliased rim included.
      const int pad = std::max(2, std::max(w.width, w.height) / 4);
      const cv::Rect padded = cv::Rect(w.x - pad, w.y - pad, w.width + 2 * pad, w.height + 2 * pad) & image;
      o = measure(padded);
      if (o.found) window_ = padded;
    }
  }
  if (!o.found) {
    cv::Rect w;
    tracking_ = acquire(&w);
    if (tracking_) {
      o = measure(w);
      o.reacquired = o.found;
      tracking_ = o.found;
      window_ = w;
    }
  }
  tracking_ = o.found;
  return o;
}

}  // namespace stm
