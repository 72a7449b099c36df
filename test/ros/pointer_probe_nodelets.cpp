// Test-only nodelets for the zero-copy tests, built into test_nodelet_manager (not exported through pluginlib,
// so the installed package carries no test plugins). pointer_source publishes small images at 50 Hz and notes
// each one in the zero-copy audit; pointer_sink subscribes to any sensor_msgs/Image topic and reports how
// many messages arrived, how many were the very objects a publisher in this process handed over, and how
// many carried their pixels in a capture driver's own buffers.
#include <boost/make_shared.hpp>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Int32MultiArray.h>

#include "pointer_probe_nodelets.h"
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

boost::shared_ptr<nodelet::Nodelet> makeProbeNodelet(const std::string& type) {
  if (type == "stereo_terrain_mapping_test/pointer_source") return boost::make_shared<PointerSourceNodelet>();
  if (type == "stereo_terrain_mapping_test/pointer_sink") return boost::make_shared<PointerSinkNodelet>();
  return nullptr;
}

}  // namespace stm_test
