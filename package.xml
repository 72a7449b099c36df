<?xml version="1.0"?>
<package format="2">
  <name>stereo_terrain_mapping</name>
  <version>0.1.0</version>
  <description>
    Terrain mapping for legged robots with a pan-and-tilt stereo camera: stereo depth (SAD on edge images),
    KinectFusion-style mapping on the CPU, PTU motion compensation, a robot-frame height map and foothold
    cost map, and camera-to-robot calibration, as nodelets in one manager over a ROS-free core.
  </description>
  <maintainer email="perception@example.com">Perception team</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>cv_bridge</depend>
  <depend>image_transport</depend>
  <depend>image_geometry</depend>
  <depend>camera_info_manager</depend>
  <depend>sensor_msgs</depend>
  <depend>stereo_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>message_filters</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>rosbag</depend>
  <depend>diagnostic_updater</depend>
  <depend>visualization_msgs</depend>
  <depend>liboctomap-dev</depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>libopencv-dev</depend>
  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <depend>libhwy-dev</depend>

  <exec_depend>diagnostic_aggregator</exec_depend>
  <exec_depend>rviz</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
    <nodelet plugin="${prefix}/test/test_nodelet_plugins.xml"/>
  </export>
</package>
