// Rectification of a calibrated stereo pair: the undistort-rectify maps are computed once per calibration
// change, then each frame costs one remap per image. A pair that is already rectified (no distortion, no
// rectifying rotation, P = K) passes through untouched, with no copy.
//
// Lens models: camera_info's plumb_bob and rational_polynomial (OpenCV's radial-tangential model, 4, 5, 8,
// 12 or 14 coefficients) and equidistant (the fisheye model of Kannala and Brandt: k1..k4, Kalibr's
// "equidistant", cv::fisheye's), the ones ROS's image_geometry rectifies. Any other model is refused, not
// taken as plumb_bob: a fisheye's coefficients read as radial-tangential ones rectify to a wrong image.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace stm {

enum class LensModel { kRadialTangential, kEquidistant, kUnsupported };

// camera_info's distortion_model name: "plumb_bob", "rational_polynomial" or "" (no distortion) ->
// kRadialTangential, "equidistant" -> kEquidistant, anything else kUnsupported.
LensModel lensModelFromName(const std::string& distortion_model);

struct CameraCalibration {
  cv::Size size;
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Mat D;  // distortion coefficients of `model`, may be empty (no distortion)
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Matx34d P = cv::Matx34d::zeros();
  LensModel model = LensModel::kRadialTangential;
  std::string model_name;  // as the calibration named it (for messages)

  bool operator==(const CameraCalibration& o) const;
  bool isRectified() const;
};

class StereoRectifier {
 public:
  // Returns false when the calibration is unusable, with the reason in *why (when given): zero focal
  // length or empty size, an unsupported lens model, a coefficient count the model does not have (4, 5,
  // 8, 12 or 14 radial-tangential, 4 equidistant), or coefficients that are not finite.
  bool setCalibration(const CameraCalibration& left, const CameraCalibration& right, std::string* why = nullptr);
  bool passthrough() const { return passthrough_; }
  // Views of the inputs in passthrough mode, remapped images otherwise.
  void rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_rect, cv::Mat& right_rect);
  int mapComputations() const { return map_computations_; }  // how often the maps were (re)computed

 private:
  CameraCalibration left_, right_;
  bool has_calibration_ = false;
  bool passthrough_ = true;
  cv::Mat map_left_[2], map_right_[2];
  int map_computations_ = 0;
};

}  // namespace stm
