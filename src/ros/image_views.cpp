#include "stereo_terrain_mapping/ros/image_views.h"

namespace stm {

cv::Mat allocateImageMessage(sensor_msgs::Image& msg, int rows, int cols, int cv_type, const std::string& encoding) {
  msg.height = static_cast<uint32_t>(rows);
  msg.width = static_cast<uint32_t>(cols);
  msg.encoding = encoding;
  msg.is_bigendian = 0;
  msg.step = static_cast<uint32_t>(cols * CV_ELEM_SIZE(cv_type));
  msg.data.resize(static_cast<size_t>(msg.step) * rows);
  return cv::Mat(rows, cols, cv_type, msg.data.data(), msg.step);
}

CameraCalibration calibrationFromInfo(const sensor_msgs::CameraInfo& info) {
  CameraCalibration c;
  c.size = cv::Size(static_cast<int>(info.width), static_cast<int>(info.height));
  for (int i = 0; i < 9; ++i) {
    c.K.val[i] = info.K[i];
    c.R.val[i] = info.R[i];
  }
  for (int i = 0; i < 12; ++i) c.P.val[i] = info.P[i];
  // An all-zero R in a camera_info means "unset": treat it as identity, as image_geometry does.
  bool r_zero = true;
  for (double v : info.R) r_zero = r_zero && v == 0.0;
  if (r_zero) c.R = cv::Matx33d::eye();
  if (!info.D.empty()) c.D = cv::Mat(info.D, true).reshape(1, 1);
  c.model = lensModelFromName(info.distortion_model);
  c.model_name = info.distortion_model;
  return c;
}

bool hasIntrinsics(const sensor_msgs::CameraInfo& info) {
  return info.K[0] > 0.0 && info.K[4] > 0.0 && info.P[0] > 0.0 && info.width > 0 && info.height > 0;
}

}  // namespace stm
