// Test-only nodelets for the zero-copy tests. pointer_source publishes small images at 50 Hz and notes
// each one in the zero-copy audit; pointer_sink subscribes to any sensor_msgs/Image topic and reports how
// many messages arrived, how many were the very objects a publisher in this process handed over, and how
// many carried their pixels in a capture driver's own buffers.
#include <boost/make_shared.hpp>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Int32MultiArray.h>

#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

namespace stm_test {

class PointerSourceNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    pub_ = getNodeHandle().advertise<sensor_msgs::Image>("zero_copy/image", 5);
    timer_ = getNodeHandle().createWallTimer(ros::WallDuration(0.02), [this](const ros::WallTimerEvent&) {
      auto msg = boost::make_shared<sensor_msgs::Image>();
      msg->header.stamp = ros::Time::now();
      msg->header.frame_id = "camera_left_optical_frame";
      msg->height = 48;
      msg->width = 64;
      msg->encoding = "mono8";
      msg->step = 64;
      msg->data.assign(64 * 48, static_cast<uint8_t>(seq_++));
      stm::noteZeroCopyPublished(msg.get(), msg->header.stamp);
      pub_.publish(msg);
    });
  }
  ros::Publisher pub_;
  ros::WallTimer timer_;
  unsigned seq_ = 0;
};

class PointerSinkNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    std::string topic;
    getPrivateNodeHandle().param<std::string>("topic", topic, "zero_copy/image");
    report_ = getNodeHandle().advertise<std_msgs::Int32MultiArray>("zero_copy/report", 5, true);
    sub_ = getNodeHandle().subscribe<sensor_msgs::Image>(topic, 5, [this](const sensor_msgs::ImageConstPtr& msg) {
      ++received_;
      if (stm::wasPublishedInThisProcess(msg.get(), msg->header.stamp)) ++shared_;
      if (!msg->data.empty() && stm::isDriverMemory(msg->data.data())) ++driver_memory_;
      std_msgs::Int32MultiArray r;
      r.data = {received_, shared_, driver_memory_};
      report_.publish(r);
    });
  }
  ros::Subscriber sub_;
  ros::Publisher report_;
  int received_ = 0, shared_ = 0, driver_memory_ = 0;
};

}  // namespace stm_test

PLUGINLIB_EXPORT_CLASS(stm_test::PointerSourceNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(stm_test::PointerSinkNodelet, nodelet::Nodelet)
