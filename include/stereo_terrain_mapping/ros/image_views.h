// Views of image message data as cv::Mat without copying, and messages whose buffers we compute into.
#pragma once

#include <string>

#include <opencv2/core.hpp>
#include <sensor_msgs/Image.h>

#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"
#include <sensor_msgs/CameraInfo.h>

namespace stm {

// Allocates an image message of the given size and encoding and returns a cv::Mat that views its buffer:
// whatever is written into the Mat is the message's data, with no copy on publish.
cv::Mat allocateImageMessage(sensor_msgs::Image& msg, int rows, int cols, int cv_type, const std::string& encoding);

// The calibration of one camera from its camera_info (K, D, R, P, size, and the lens model its
// distortion_model names: lensModelFromName).
CameraCalibration calibrationFromInfo(const sensor_msgs::CameraInfo& info);

// True when the message's K has a positive focal length and P a positive fx.
bool hasIntrinsics(const sensor_msgs::CameraInfo& info);

}  // namespace stm
