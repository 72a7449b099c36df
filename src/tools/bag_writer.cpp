#include "bag_writer.h"

#include <geometry_msgs/PoseStamped.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <tf2_msgs/TFMessage.h>

#include "stereo_terrain_mapping/ros/conversions.h"

namespace stm {
namespace {

geometry_msgs::TransformStamped stamped(const Eigen::Isometry3d& T, const std::string& parent,
                                        const std::string& child, const ros::Time& t) {
  geometry_msgs::TransformStamped m;
  m.header.stamp = t;
  m.header.frame_id = parent;
  m.child_frame_id = child;
  m.transform = toTransformMsg(T);
  return m;
}

}  // namespace

SequenceBagWriter::SequenceBagWriter(const std::string& path, const SyntheticSequence& sequence,
                                     const std::vector<StaticTransform>& statics)
    : sequence_(sequence), statics_(statics) {
  bag_.open(path, rosbag::bagmode::Write);
}

void SequenceBagWriter::writeMotionStreams() {
  const ros::Time t0(sequence_.frameTime(0));
  // /tf_static, latched like tf2_ros' static broadcaster, so rosbag play re-latches it for late joiners.
  tf2_msgs::TFMessage statics;
  for (const StaticTransform& s : statics_) statics.transforms.push_back(stamped(s.T_parent_child, s.parent, s.child, t0));
  auto header = boost::make_shared<ros::M_string>();
  // A custom connection header replaces rosbag's own, so it must carry the type, md5sum and definition.
  (*header)["callerid"] = "/stm_synth";
  (*header)["latching"] = "1";
  (*header)["type"] = ros::message_traits::datatype<tf2_msgs::TFMessage>();
  (*header)["md5sum"] = ros::message_traits::md5sum<tf2_msgs::TFMessage>();
  (*header)["message_definition"] = ros::message_traits::definition<tf2_msgs::TFMessage>();
  bag_.write("/tf_static", t0, statics, header);

  for (const ImuSample& s : sequence_.imuSamples()) {
    sensor_msgs::Imu m;
    m.header.stamp = ros::Time(s.t);
    m.header.frame_id = "base_link";
    m.orientation.x = s.orientation_map_base.x();
    m.orientation.y = s.orientation_map_base.y();
    m.orientation.z = s.orientation_map_base.z();
    m.orientation.w = s.orientation_map_base.w();
    m.angular_velocity.x = s.angular_velocity.x();
    m.angular_velocity.y = s.angular_velocity.y();
    m.angular_velocity.z = s.angular_velocity.z();
    m.linear_acceleration.x = s.linear_acceleration.x();
    m.linear_acceleration.y = s.linear_acceleration.y();
    m.linear_acceleration.z = s.linear_acceleration.z();
    const double gv = sequence_.config().gyro_noise_rad_s * sequence_.config().gyro_noise_rad_s;
    const double av = sequence_.config().accel_noise_m_s2 * sequence_.config().accel_noise_m_s2;
    m.orientation_covariance = {1e-6, 0, 0, 0, 1e-6, 0, 0, 0, 1e-6};
    m.angular_velocity_covariance = {gv, 0, 0, 0, gv, 0, 0, 0, gv};
    m.linear_acceleration_covariance = {av, 0, 0, 0, av, 0, 0, 0, av};
    bag_.write("/imu/data", m.header.stamp, m);
  }

  const CameraHead& head = sequence_.head();
  for (const JointSample& j : sequence_.jointSamples()) {
    const ros::Time t(j.t);
    sensor_msgs::JointState js;
    js.header.stamp = t;
    js.name = {"ptu_pan", "ptu_tilt"};
    js.position = {j.pan_rad, j.tilt_rad};
    bag_.write("/ptu/joint_states", t, js);
    // What the PTU nodelet broadcasts on the robot: the two joints as tf.
    tf2_msgs::TFMessage tf;
    tf.transforms.push_back(stamped(head.T_ptubase_pan(j.pan_rad), "ptu_base_link", "ptu_pan_link", t));
    tf.transforms.push_back(stamped(head.T_pan_tilt(j.tilt_rad), "ptu_pan_link", "ptu_tilt_link", t));
    bag_.write("/tf", t, tf);
  }
}

void SequenceBagWriter::writeFrame(int k, const StereoFrame& frame) {
  const double t_s = sequence_.frameTime(k);
  const ros::Time t(t_s);
  const StereoCamera cam = sequence_.stereoCamera();
  bag_.write("/stereo/left/image_raw", t, *toImageMsg(frame.left, "mono8", "camera_left_optical_frame", t));
  bag_.write("/stereo/right/image_raw", t, *toImageMsg(frame.right, "mono8", "camera_right_optical_frame", t));
  bag_.write("/stereo/left/camera_info", t, toCameraInfo(cam, false, "camera_left_optical_frame", t));
  bag_.write("/stereo/right/camera_info", t, toCameraInfo(cam, true, "camera_right_optical_frame", t));
  bag_.write("/ground_truth/depth", t, *toImageMsg(frame.depth, "32FC1", "camera_left_optical_frame", t));
  geometry_msgs::PoseStamped cam_pose;
  cam_pose.header.stamp = t;
  cam_pose.header.frame_id = "map";
  cam_pose.pose = toPoseMsg(sequence_.T_map_left(t_s));
  bag_.write("/ground_truth/camera_pose", t, cam_pose);
  geometry_msgs::PoseStamped base_pose = cam_pose;
  base_pose.pose = toPoseMsg(sequence_.T_map_base(t_s));
  bag_.write("/ground_truth/base_pose", t, base_pose);
}

}  // namespace stm
