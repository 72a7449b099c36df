#include "stereo_terrain_mapping/ros/conversions.h"

#include <cmath>
#include <cstring>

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
