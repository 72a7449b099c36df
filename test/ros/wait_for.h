// Waiting on data in the rostests: spins this node's callbacks until a condition holds or a wall-clock
// deadline passes, and says which (synchronisation on data, never on a sleep).
#pragma once

#include <functional>

#include <ros/ros.h>

namespace stm {
namespace test {

inline bool waitFor(const std::function<bool()>& done, double timeout_s) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && !done() && ros::WallTime::now() < deadline) ros::spinOnce(), ros::WallDuration(0.005).sleep();
  return done();
}

}  // namespace test
}  // namespace stm
