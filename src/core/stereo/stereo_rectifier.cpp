#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace stm {

LensModel lensModelFromName(const std::string& name) {
  if (name.empty() || name == "plumb_bob" || name == "rational_polynomial") return LensModel::kRadialTangential;
  if (name == "equidistant") return LensModel::kEquidistant;
  return LensModel::kUnsupported;
}

bool CameraCalibration::operator==(const CameraCalibration& o) const {
  const bool same_d = (D.empty() && o.D.empty()) || (!D.empty() && !o.D.empty() && D.total() == o.D.total() &&
                                                      cv::norm(D, o.D, cv::NORM_INF) == 0.0);
  return size == o.size && K == o.K && R == o.R && P == o.P && model == o.model && same_d;
}

namespace {

// Why a camera's lens model or coefficients cannot be used, or empty.
std::string lensProblem(const CameraCalibration& c, const char* which) {
  if (c.model == LensModel::kUnsupported)
    return std::string(which) + " distortion_model " + (c.model_name.empty() ? "its" : "'" + c.model_name + "'") +
           " is not one of plumb_bob, rational_polynomial and equidistant";
  const size_t n = c.D.empty() ? 0 : c.D.total();
  if (n > 0 && (c.D.depth() != CV_64F || !cv::checkRange(c.D)))
    return std::string(which) + " distortion coefficients are not finite numbers";
  const bool count_ok = c.model == LensModel::kEquidistant ? (n == 0 || n == 4)
                                                            : (n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14);
  if (!count_ok)
    return std::string(which) + " has " + std::to_string(n) + " distortion coefficients, which " +
           (c.model == LensModel::kEquidistant ? "the equidistant model (k1..k4) does not have"
                                               : "no radial-tangential model (4, 5, 8, 12 or 14) has");
  return {};
}

// The undistort-rectify maps of one camera, by its lens model.
void rectifyMaps(const CameraCalibration& c, cv::Mat maps[2]) {
  if (c.model == LensModel::kEquidistant) {
    const cv::Mat D = c.D.empty() ? cv::Mat::zeros(1, 4, CV_64F) : c.D;
    cv::fisheye::initUndistortRectifyMap(c.K, D, c.R, c.P, c.size, CV_16SC2, maps[0], maps[1]);
  } else {
    cv::initUndistortRectifyMap(c.K, c.D.empty() ? cv::Mat() : c.D, c.R, c.P, c.size, CV_16SC2, maps[0], maps[1]);
  }
}

}  // namespace

bool CameraCalibration::isRectified() const {
  // An equidistant lens is not a pinhole one even without coefficients: its image radius grows with the
  // angle off the axis, a pinhole's with the angle's tangent.
  if (model != LensModel::kRadialTangential) return false;
  const bool no_distortion = D.empty() || cv::countNonZero(D) == 0;
  const bool identity_r = cv::norm(cv::Mat(R), cv::Mat(cv::Matx33d::eye()), cv::NORM_INF) < 1e-9;
  const bool p_is_k = std::abs(P(0, 0) - K(0, 0)) < 1e-9 && std::abs(P(1, 1) - K(1, 1)) < 1e-9 &&
                      std::abs(P(0, 2) - K(0, 2)) < 1e-9 && std::abs(P(1, 2) - K(1, 2)) < 1e-9;
  return no_distortion && identity_r && p_is_k;
}

bool StereoRectifier::setCalibration(const CameraCalibration& left, const CameraCalibration& right, std::string* why) {
  auto refuse = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (left.size.area() == 0 || !(left.K(0, 0) > 0.0) || !(right.K(0, 0) > 0.0) || !(left.P(0, 0) > 0.0))
    return refuse("zero focal length or empty size");
  // The calibration accepted last was checked then (a NaN coefficient never compares equal): each frame
  // with an unchanged camera_info costs the comparison only.
  if (has_calibration_ && left == left_ && right == right_) return true;
  for (const auto& [c, which] : {std::pair<const CameraCalibration&, const char*>(left, "left"), {right, "right"}}) {
    const std::string problem = lensProblem(c, which);
    if (!problem.empty()) return refuse(problem);
  }
  left_ = left;
  right_ = right;
  has_calibration_ = true;
  passthrough_ = left.isRectified() && right.isRectified();
  if (!passthrough_) {
    rectifyMaps(left, map_left_);
    rectifyMaps(right, map_right_);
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
