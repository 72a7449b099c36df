// A tf lookup that waits a bounded wall-clock time. tf2's own timeout counts ROS time: replaying a bag on
// sim time, the clock stops with the bag, and a lookup waiting for a transform that never comes would block
// its callback (and whatever it holds) forever.
#pragma once

#include <string>

#include <Eigen/Geometry>
#include <ros/time.h>
#include <tf2_ros/buffer.h>

namespace stm {

// target <- source at stamp; waits up to wall_timeout_s (wall clock) for it to become available. False,
// with tf's reason in *why, when it does not.
bool lookupTransformWall(const tf2_ros::Buffer& buffer, const std::string& target, const std::string& source,
                         const ros::Time& stamp, double wall_timeout_s, Eigen::Isometry3d* T, std::string* why);

}  // namespace stm
