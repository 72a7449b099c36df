// Conversions between core types and ROS messages; nodelets and tools share them.
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Geometry>
#include <geometry_msgs/Pose.h>
#include <geometry_msgs/Transform.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Vector3.h>
#include <opencv2/core.hpp>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"

namespace stm {

geometry_msgs::Transform toTransformMsg(const Eigen::Isometry3d& T);
// T_parent_child as tf's message: child's coordinates into parent's, at stamp.
geometry_msgs::TransformStamped toTransformStamped(const Eigen::Isometry3d& T_parent_child, const std::string& parent,
                                                   const std::string& child, const ros::Time& stamp);
geometry_msgs::Pose toPoseMsg(const Eigen::Isometry3d& T);
geometry_msgs::Vector3 toVector3Msg(const Eigen::Vector3d& v);
Eigen::Isometry3d fromPoseMsg(const geometry_msgs::Pose& p);
Eigen::Isometry3d fromTransformMsg(const geometry_msgs::Transform& t);

// Copies a cv::Mat into a new message (for tools and tests; nodelets publish without copying).
sensor_msgs::ImagePtr toImageMsg(const cv::Mat& image, const std::string& encoding, const std::string& frame_id,
                                 const ros::Time& stamp);

// camera_info of one camera of a rectified pair: P(0,3) = -fx * baseline for the right camera (REP-104).
sensor_msgs::CameraInfo toCameraInfo(const StereoCamera& camera, bool right, const std::string& frame_id,
                                     const ros::Time& stamp);

// The camera_info of the image as published: binning (binning_x, binning_y > 1) and a region of interest
// folded into width, height, K and P, as image_geometry's PinholeCameraModel does (K and P divided by the
// binning, their principal point moved by the ROI's offset), binning and roi then cleared; D and R are
// unchanged (the lens model works in normalised coordinates). P is moved by the raw ROI's offset, so that
// the rectified image keeps the published image's size: the full rectified image's crop at the ROI's place
// (image_geometry crops a rectified ROI of its own size instead). A camera_info without either is copied.
// False (with why) when the ROI lies outside width x height or the binning leaves no pixel.
bool imageCameraInfo(const sensor_msgs::CameraInfo& in, sensor_msgs::CameraInfo* out, std::string* why);

// The camera_info to publish with an image of width x height from a camera calibrated as `calibrated`:
// the calibration itself where the sizes agree; its top-left crop (roi at 0, 0, the image's size) where the
// image is smaller, as a camera region set from (0, 0) gives (core/capture/aravis_camera.h), which
// imageCameraInfo folds in downstream; the image's size where the camera is not calibrated (width 0). An
// image larger than the calibration gets the calibration unchanged (the stereo nodelet refuses the pair).
sensor_msgs::CameraInfo cameraInfoForRegion(const sensor_msgs::CameraInfo& calibrated, uint32_t width, uint32_t height);

// Intrinsics and baseline from a rectified pair's camera_info; false (with why) when K or P is unusable.
bool stereoCameraFromInfo(const sensor_msgs::CameraInfo& left, const sensor_msgs::CameraInfo& right,
                          StereoCamera* out, std::string* why);

// Intrinsics of the (rectified) image a camera_info describes: P when set (the rectified projection, what a
// depth image from rectified stereo uses), else K. False (with why) when both are unusable.
bool pinholeFromInfo(const sensor_msgs::CameraInfo& info, PinholeCamera* out, std::string* why);

}  // namespace stm
