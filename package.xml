<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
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

  <!-- ROS packages: headers and libraries at build time, and at run time. -->
  <depend>camera_calibration_parsers</depend>
  <depend>camera_info_manager</depend>
  <depend>cv_bridge</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>geometry_msgs</depend>
  <depend>image_geometry</depend>
  <depend>image_transport</depend>
  <depend>message_filters</depend>
  <depend>nav_msgs</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>rosbag</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>stereo_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_eigen</depend>
  <depend>tf2_msgs</depend>
  <depend>tf2_ros</depend>
  <depend>visualization_msgs</depend>
  <depend>xmlrpcpp</depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <!-- System libraries, by rosdep key. octomap: the upstream library (Debian: liboctomap-dev). -->
  <depend>boost</depend>
  <depend>eigen</depend>
  <depend>aravis-dev</depend>
  <depend>libglib-dev</depend>
  <depend>libhwy-dev</depend>
  <depend>libopencv-dev</depend>
  <depend>octomap</depend>
  <depend>yaml-cpp</depend>
  <!-- The benchmarks' peers: cv::rgbd (OpenCV contrib) and PCL's VoxelGrid. -->
  <depend>libopencv-contrib-dev</depend>
  <depend>libpcl-all-dev</depend>

  <!-- Run time on the robot: the head's URDF to tf, /diagnostics grouped by stage. -->
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>diagnostic_aggregator</exec_depend>
  <exec_depend>aravis-tools</exec_depend>
  <!-- plot_report.py: the demo report's figures. -->
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- Not a run-time dependency: rviz (launch/rviz.launch) pulls Qt and OpenGL, which a robot's computer
       does not need; install it on the operator's machine. The screenshot test needs it. -->

  <test_depend>rostest</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>bondcpp</test_depend>
  <test_depend>urdf</test_depend>
  <test_depend>rviz</test_depend>
  <test_depend>xvfb</test_depend>
  <test_depend>imagemagick</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
