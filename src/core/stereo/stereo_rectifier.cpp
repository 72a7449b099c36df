#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace stm {

bool CameraCalibration::operator==(const CameraCalibration& o) const {
  const bool same_d = (D.empty() && o.D.empty()) || (!D.empty() && !o.D.empty() && D.total() == o.D.total() &&
                                                      cv::norm(D, o.D, cv::NORM_INF) == 0.0);
  return size == o.size && K == o.K && R == o.R && P == o.P && same_d;
}

bool CameraCalibration::isRectified() const {
  const bool no_distortion = D.empty() || cv::countNonZero(D) == 0;
  const bool identity_r = cv::norm(cv::Mat(R), cv::Mat(cv::Matx33d::eye()), cv::NORM_INF) < 1e-9;
  const bool p_is_k = std::abs(P(0, 0) - K(0, 0)) < 1e-9 && std::abs(P(1, 1) - K(1, 1)) < 1e-9 &&
                      std::abs(P(0, 2) - K(0, 2)) < 1e-9 && std::abs(P(1, 2) - K(1, 2)) < 1e-9;
  return no_distortion && identity_r && p_is_k;
}

bool StereoRectifier::setCalibration(const CameraCalibration& left, const CameraCalibration& right) {
  if (left.size.area() == 0 || left.K(0, 0) <= 0.0 || right.K(0, 0) <= 0.0 || left.P(0, 0) <= 0.0) return false;
  if (has_calibration_ && left == left_ && right == right_) return true;
  left_ = left;
  right_ = right;
  has_calibration_ = true;
  passthrough_ = left.isRectified() && right.isRectified();
  if (!passthrough_) {
    const cv::Mat D1 = left.D.empty() ? cv::Mat() : left.D, D2 = right.D.empty() ? cv::Mat() : right.D;
    cv::initUndistortRectifyMap(left.K, D1, left.R, left.P, left.size, CV_16SC2, map_left_[0], map_left_[1]);
    cv::initUndistortRectifyMap(right.K, D2, right.R, right.P, right.size, CV_16SC2, map_right_[0], map_right_[1]);
    ++map_computations_;
  }
  return true;
}

void StereoRectifier::rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_rect, cv::Mat& right_rect) {
  if (passthrough_ || !has_calibration_) {
    left_rect = left;
    right_rect = right;
    return;
  }
  // An output that still views an input (from an earlier passthrough) must not be remapped in place.
  if (left_rect.data == left.data) left_rect.release();
  if (right_rect.data == right.data) right_rect.release();
  cv::remap(left, left_rect, map_left_[0], map_left_[1], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, right_rect, map_right_[0], map_right_[1], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

}  // namespace stm
