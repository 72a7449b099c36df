// Publishes the calibration's static transforms (config/calibration.yaml, loaded as ~static_transforms).
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include "stereo_terrain_mapping/ros/calibration_yaml.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace stm {

class StaticTfNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    XmlRpc::XmlRpcValue list;
    if (!pnh.getParam("static_transforms", list)) {
      NODELET_ERROR("static_tf: no parameter %s/static_transforms; load config/calibration.yaml into it",
                    pnh.getNamespace().c_str());
      return;
    }
    std::vector<StaticTransform> transforms;
    try {
      transforms = staticTransformsFromXmlRpc(list);
    } catch (const std::exception& e) {
      NODELET_ERROR("static_tf: %s", e.what());
      return;
    }
    std::vector<geometry_msgs::TransformStamped> msgs;
    const ros::Time now = ros::Time::now();
    for (const StaticTransform& t : transforms) {
      geometry_msgs::TransformStamped m;
      m.header.stamp = now;
      m.header.frame_id = t.parent;
      m.child_frame_id = t.child;
      m.transform = toTransformMsg(t.T_parent_child);
      msgs.push_back(m);
    }
    broadcaster_.sendTransform(msgs);
    NODELET_INFO("static_tf: published %zu static transforms", msgs.size());
  }

  tf2_ros::StaticTransformBroadcaster broadcaster_;
};

}  // namespace stm

PLUGINLIB_EXPORT_CLASS(stm::StaticTfNodelet, nodelet::Nodelet)
