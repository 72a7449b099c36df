#include "stereo_terrain_mapping/ros/conversions.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include <boost/make_shared.hpp>

namespace stm {

geometry_msgs::TransformStamped toTransformStamped(const Eigen::Isometry3d& T_parent_child, const std::string& parent,
                                                   const std::string& child, const ros::Time& stamp) {
  geometry_msgs::TransformStamped m;
  m.header.stamp = stamp;
  m.header.frame_id = parent;
  m.child_frame_id = child;
  m.transform = toTransformMsg(T_parent_child);
  return m;
}

geometry_msgs::Vector3 toVector3Msg(const Eigen::Vector3d& v) {
  geometry_msgs::Vector3 m;
  m.x = v.x();
  m.y = v.y();
  m.z = v.z();
  return m;
}

geometry_msgs::Transform toTransformMsg(const Eigen::Isometry3d& T) {
  geometry_msgs::Transform m;
  const Eigen::Quaterniond q(T.linear());
  m.translation.x = T.translation().x();
  m.translation.y = T.translation().y();
  m.translation.z = T.translation().z();
  m.rotation.x = q.x();
  m.rotation.y = q.y();
  m.rotation.z = q.z();
  m.rotation.w = q.w();
  return m;
}

geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& T) {
  geometry_msgs::Pose m;
  const Eigen::Quaterniond q(T.linear());
  m.position.x = T.translation().x();
  m.position.y = T.translation().y();
  m.position.z = T.translation().z();
  m.orientation.x = q.x();
  m.orientation.y = q.y();
  m.orientation.z = q.z();
  m.orientation.w = q.w();
  return m;
}

Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z)
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

Eigen::Isometry3d fromTransformMsg(const geometry_msgs::Transform& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(t.translation.x, t.translation.y, t.translation.z);
  return T;
}

sensor_msgs::ImagePtr toImageMsg(const cv::Mat& image, const std::string& encoding, const std::string& frame_id,
                                 const ros::Time& stamp) {
  sensor_msgs::ImagePtr m = boost::make_shared<sensor_msgs::Image>();
  m->header.stamp = stamp;
  m->header.frame_id = frame_id;
  m->height = image.rows;
  m->width = image.cols;
  m->encoding = encoding;
  m->is_bigendian = 0;
  m->step = static_cast<uint32_t>(image.cols * image.elemSize());
  m->data.resize(static_cast<size_t>(m->step) * image.rows);
  for (int r = 0; r < image.rows; ++r) std::memcpy(&m->data[r * m->step], image.ptr(r), m->step);
  return m;
}

sensor_msgs::CameraInfo toCameraInfo(const StereoCamera& c, bool right, const std::string& frame_id,
                                     const ros::Time& stamp) {
  sensor_msgs::CameraInfo m;
  m.header.stamp = stamp;
  m.header.frame_id = frame_id;
  m.width = c.left.width;
  m.height = c.left.height;
  m.distortion_model = "plumb_bob";
  m.D.assign(5, 0.0);
  m.K = {c.left.fx, 0.0, c.left.cx, 0.0, c.left.fy, c.left.cy, 0.0, 0.0, 1.0};
  m.R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  m.P = {c.left.fx, 0.0, c.left.cx, right ? -c.left.fx * c.baseline_m : 0.0, 0.0, c.left.fy, c.left.cy, 0.0,
         0.0, 0.0, 1.0, 0.0};
  return m;
}

bool imageCameraInfo(const sensor_msgs::CameraInfo& in, sensor_msgs::CameraInfo* out, std::string* why) {
  *out = in;
  const uint32_t bx = std::max<uint32_t>(1, in.binning_x), by = std::max<uint32_t>(1, in.binning_y);
  const sensor_msgs::RegionOfInterest& roi = in.roi;
  // An all-zero ROI (or one of zero size) is the full image, as image_geometry reads it.
  const bool has_roi = roi.width > 0 && roi.height > 0 &&
                       !(roi.x_offset == 0 && roi.y_offset == 0 && roi.width == in.width && roi.height == in.height);
  if (bx == 1 && by == 1 && !has_roi) return true;
  if (has_roi && (uint64_t{roi.x_offset} + roi.width > in.width || uint64_t{roi.y_offset} + roi.height > in.height)) {
    *why = "camera_info's roi (" + std::to_string(roi.width) + "x" + std::to_string(roi.height) + " at " +
           std::to_string(roi.x_offset) + ", " + std::to_string(roi.y_offset) + ") lies outside its " +
           std::to_string(in.width) + "x" + std::to_string(in.height);
    return false;
  }
  const double x0 = has_roi ? roi.x_offset : 0.0, y0 = has_roi ? roi.y_offset : 0.0;
  out->width = (has_roi ? roi.width : in.width) / bx;
  out->height = (has_roi ? roi.height : in.height) / by;
  if (out->width == 0 || out->height == 0) {
    *why = "camera_info's binning (" + std::to_string(bx) + "x" + std::to_string(by) + ") leaves no pixel";
    return false;
  }
  // Each matrix's first row less x0 times its last, over bx; the second less y0 times the last, over by.
  for (int c = 0; c < 3; ++c) {
    out->K[c] = (in.K[c] - x0 * in.K[6 + c]) / bx;
    out->K[3 + c] = (in.K[3 + c] - y0 * in.K[6 + c]) / by;
  }
  for (int c = 0; c < 4; ++c) {
    out->P[c] = (in.P[c] - x0 * in.P[8 + c]) / bx;
    out->P[4 + c] = (in.P[4 + c] - y0 * in.P[8 + c]) / by;
  }
  out->binning_x = out->binning_y = 0;
  out->roi = sensor_msgs::RegionOfInterest();
  return true;
}

sensor_msgs::CameraInfo cameraInfoForRegion(const sensor_msgs::CameraInfo& calibrated, uint32_t width, uint32_t height) {
  sensor_msgs::CameraInfo info = calibrated;
  if (info.width == 0) {  // not calibrated: the image's own size
    info.width = width;
    info.height = height;
  } else if ((width != info.width || height != info.height) && width <= info.width && height <= info.height &&
             info.binning_x <= 1 && info.binning_y <= 1 && info.roi.width == 0) {
    info.roi.x_offset = info.roi.y_offset = 0;
    info.roi.width = width;
    info.roi.height = height;
  }
  return info;
}

bool pinholeFromInfo(const sensor_msgs::CameraInfo& info, PinholeCamera* out, std::string* why) {
  // Rectified geometry lives in P; fall back to K only where P is unset.
  const bool p_set = info.P[0] > 0.0 && info.P[5] > 0.0;
  const double fx = p_set ? info.P[0] : info.K[0], fy = p_set ? info.P[5] : info.K[4];
  const double cx = p_set ? info.P[2] : info.K[2], cy = p_set ? info.P[6] : info.K[5];
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(cx) ||
      !std::isfinite(cy)) {
    *why = "camera_info has no focal length (K and P are zero): the camera is not calibrated";
    return false;
  }
  if (info.width == 0 || info.height == 0) {
    *why = "camera_info has no image size";
    return false;
  }
  out->width = static_cast<int>(info.width);
  out->height = static_cast<int>(info.height);
  out->fx = fx;
  out->fy = fy;
  out->cx = cx;
  out->cy = cy;
  return true;
}

bool stereoCameraFromInfo(const sensor_msgs::CameraInfo& l, const sensor_msgs::CameraInfo& r, StereoCamera* out,
                          std::string* why) {
  if (!pinholeFromInfo(l, &out->left, why)) {
    *why = "left " + *why;
    return false;
  }
  if (!(r.P[0] > 0.0)) {
    *why = "right camera_info has no projection matrix P: the pair is not stereo-calibrated";
    return false;
  }
  const double baseline = -(r.P[3] - l.P[3]) / r.P[0];
  if (!(baseline > 0.0) || !std::isfinite(baseline)) {
    *why = "right camera_info P(0,3) gives no positive baseline (expected -fx * baseline)";
    return false;
  }
  if (l.width != r.width || l.height != r.height) {
    *why = "left and right camera_info differ in size";
    return false;
  }
  out->baseline_m = baseline;
  out->doffs_px = l.P[2] - r.P[2];  // cx_left - cx_right of the rectified projections
  return true;
}

}  // namespace stm
