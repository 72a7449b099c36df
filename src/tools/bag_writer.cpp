#include "bag_writer.h"

#include <geometry_msgs/PoseStamped.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <tf2_msgs/TFMessage.h>

#include "stereo_terrain_mapping/ros/conversions.h"

namespace stm {
void writeLatchedTfStatic(rosbag::Bag* bag, const tf2_msgs::TFMessage& statics, const ros::Time& t,
                          const std::string& callerid) {
  auto header = boost::make_shared<ros::M_string>();
  // A custom connection header replaces rosbag's own, so it must carry the type, md5sum and definition.
  (*header)["callerid"] = callerid;
  (*header)["latching"] = "1";
  (*header)["type"] = ros::message_traits::datatype<tf2_msgs::TFMessage>();
  (*header)["md5sum"] = ros::message_traits::md5sum<tf2_msgs::TFMessage>();
  (*header)["message_definition"] = ros::message_traits::definition<tf2_msgs::TFMessage>();
  bag->write("/tf_static", t, statics, header);
}

sensor_msgs::Imu imuMessage(const ros::Time& t, const std::string& frame, const Eigen::Vector3d& w,
                            const Eigen::Vector3d& a) {
  sensor_msgs::Imu m;
  m.header.stamp = t;
  m.header.frame_id = frame;
  m.orientation.w = 1.0;
  m.orientation_covariance[0] = -1.0;
  m.angular_velocity.x = w.x();
  m.angular_velocity.y = w.y();
  m.angular_velocity.z = w.z();
  m.linear_acceleration.x = a.x();
  m.linear_acceleration.y = a.y();
  m.linear_acceleration.z = a.z();
  return m;
}

SequenceBagWriter::SequenceBagWriter(const std::string& path, const SyntheticSequence& sequence,
                                     const std::vector<StaticTransform>& statics)
    : sequence_(sequence), statics_(statics) {
  bag_.open(path, rosbag::bagmode::Write);
}

void SequenceBagWriter::writeMotionStreams(bool joint_tf) {
  const ros::Time t0(sequence_.frameTime(0));
  tf2_msgs::TFMessage statics;
  for (const StaticTransform& s : statics_)
    statics.transforms.push_back(toTransformStamped(s.T_parent_child, s.parent, s.child, t0));
  if (!statics.transforms.empty()) writeLatchedTfStatic(&bag_, statics, t0, "/stm_synth");

  for (const ImuSample& s : sequence_.imuSamples()) {
    sensor_msgs::Imu m = imuMessage(ros::Time(s.t), "base_link", s.angular_velocity, s.linear_acceleration);
    m.orientation.x = s.orientation_map_base.x();
    m.orientation.y = s.orientation_map_base.y();
    m.orientation.z = s.orientation_map_base.z();
    m.orientation.w = s.orientation_map_base.w();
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
    if (!joint_tf) continue;
    // What robot_state_publisher (or the PTU nodelet's ~publish_tf) broadcasts on the robot: the joints as tf.
    tf2_msgs::TFMessage tf;
    tf.transforms.push_back(toTransformStamped(head.T_ptu_base_ptu_pan(j.pan_rad), "ptu_base_link", "ptu_pan_link", t));
    tf.transforms.push_back(
        toTransformStamped(head.T_ptu_pan_ptu_tilt(j.tilt_rad), "ptu_pan_link", "ptu_tilt_link", t));
    bag_.write("/tf", t, tf);
  }
}

void SequenceBagWriter::setFisheye(const FisheyeLens& lens) {
  lens_ = lens;
  fisheye_ = std::make_unique<FisheyeView>(sequence_.stereoCamera().left, lens);
}

void SequenceBagWriter::writeFrame(int k, const StereoFrame& frame) {
  const double t_s = sequence_.frameTime(k);
  const ros::Time t(t_s);
  const StereoCamera cam = sequence_.stereoCamera();
  cv::Mat left = frame.left, right = frame.right;
  sensor_msgs::CameraInfo left_info = toCameraInfo(cam, false, "camera_left_optical_frame", t);
  sensor_msgs::CameraInfo right_info = toCameraInfo(cam, true, "camera_right_optical_frame", t);
  if (fisheye_) {
    fisheye_->apply(frame.left, left);
    fisheye_->apply(frame.right, right);
    for (sensor_msgs::CameraInfo* info : {&left_info, &right_info}) {
      info->distortion_model = "equidistant";
      info->D.assign(lens_.D.val, lens_.D.val + 4);
      for (int i = 0; i < 9; ++i) info->K[i] = lens_.K.val[i];
    }
  }
  bag_.write("/stereo/left/image_raw", t, *toImageMsg(left, "mono8", "camera_left_optical_frame", t));
  bag_.write("/stereo/right/image_raw", t, *toImageMsg(right, "mono8", "camera_right_optical_frame", t));
  bag_.write("/stereo/left/camera_info", t, left_info);
  bag_.write("/stereo/right/camera_info", t, right_info);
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
