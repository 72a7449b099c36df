// A guarded callback counts what its body throws, whatever it is, and returns to the caller.
#include <atomic>
#include <stdexcept>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <ros/time.h>

#include "stereo_terrain_mapping/ros/guarded_callback.h"

namespace stm {
namespace {

TEST(GuardedCallback, CountsEveryKindOfExceptionAndGoesOn) {
  ros::Time::init();  // the throttled log reads ROS time, as it does in a nodelet
  std::atomic<uint64_t> errors{0};
  int ran = 0;
  EXPECT_TRUE(runGuarded("test: fine", &errors, [&] { ++ran; }));
  EXPECT_FALSE(runGuarded("test: std", &errors, [&] { throw std::runtime_error("bad"); }));
  // A core assertion (cv::Exception derives from std::exception) and something that is no std::exception.
  EXPECT_FALSE(runGuarded("test: cv", &errors, [&] { CV_Assert(ran == 42); }));
  EXPECT_FALSE(runGuarded("test: int", &errors, [&] { throw 7; }));
  EXPECT_EQ(ran, 1);
  EXPECT_EQ(errors.load(), 3u);
}

}  // namespace
}  // namespace stm
