#include "stereo_terrain_mapping/ros/tf_lookup.h"

#include <tf2/exceptions.h>

#include "stereo_terrain_mapping/ros/conversions.h"

namespace stm {

bool lookupTransformWall(const tf2_ros::Buffer& buffer, const std::string& target, const std::string& source,
                         const ros::Time& stamp, double wall_timeout_s, Eigen::Isometry3d* T, std::string* why) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(std::max(0.0, wall_timeout_s));
  std::string error;
  while (!buffer.canTransform(target, source, stamp, &error)) {
    if (ros::WallTime::now() >= deadline) {
      if (why) *why = error;
      return false;
    }
    ros::WallDuration(0.002).sleep();
  }
  try {
    *T = fromTransformMsg(buffer.lookupTransform(target, source, stamp).transform);
    return true;
  } catch (const tf2::TransformException& e) {
    if (why) *why = e.what();
    return false;
  }
}

}  // namespace stm
