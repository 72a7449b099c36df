<launch>
  <!-- On the robot: capture, PTU, stereo, mapping and terrain in one nodelet manager (zero copy throughout),
       the calibration from config/. With split:=true, capture and PTU run in their own manager on the robot's
       computer and the rest on the vision computer: the images then cross the network, serialised (zero copy
       ends at that boundary; see README "Multi-machine" for the bandwidth). -->
  <arg name="ns" default="/" doc="namespace of the managers and their topics"/>
  <!-- No default cameras: on the robot a forgotten id must stop the launch (the capture nodelet refuses an
       empty id and is required), not show Aravis' test pattern. `arv-tool-0.8` lists the cameras' ids. -->
  <arg name="left_device_id" default="" doc="required: left camera's GenICam id (arv-tool-0.8 lists them)"/>
  <arg name="right_device_id" default="" doc="required: right camera's GenICam id (arv-tool-0.8 lists them)"/>
  <arg name="enable_fake_interface" default="false" doc="allow Aravis' in-process fake cameras (Fake_1), for tests only"/>
  <arg name="ptu_port" default="/dev/ttyUSB0" doc="PTU serial device"/>
  <arg name="calibration" default="$(find stereo_terrain_mapping)/config/calibration.yaml" doc="head calibration (static transforms)"/>
  <arg name="left_camera_info_url" default="file://$(find stereo_terrain_mapping)/config/camera_left.yaml"/>
  <arg name="right_camera_info_url" default="file://$(find stereo_terrain_mapping)/config/camera_right.yaml"/>
  <arg name="output_dir" default="/tmp/stereo_terrain_mapping" doc="the only folder services may write into"/>
  <arg name="split" default="false" doc="capture and PTU on robot_address, the rest on vision_address"/>
  <arg name="robot_address" default="localhost" doc="the robot's computer (split:=true)"/>
  <arg name="vision_address" default="localhost" doc="the vision computer (split:=true)"/>
  <arg name="env_loader" default="/opt/stm/env.sh" doc="env-loader script on both computers (split:=true): sources the workspace"/>
  <arg name="ssh_user" default="$(optenv USER root)" doc="user on both computers (split:=true)"/>

  <machine if="$(arg split)" name="robot" address="$(arg robot_address)" env-loader="$(arg env_loader)" user="$(arg ssh_user)"/>
  <machine if="$(arg split)" name="vision" address="$(arg vision_address)" env-loader="$(arg env_loader)" user="$(arg ssh_user)" default="true"/>

  <!-- One computer: everything in one manager. -->
  <include unless="$(arg split)" file="$(find stereo_terrain_mapping)/launch/pipeline.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="calibration" value="$(arg calibration)"/>
    <arg name="enable_capture" value="true"/>
    <arg name="enable_ptu" value="true"/>
    <arg name="ptu_port" value="$(arg ptu_port)"/>
    <arg name="left_camera_info_url" value="$(arg left_camera_info_url)"/>
    <arg name="right_camera_info_url" value="$(arg right_camera_info_url)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="left_device_id" value="$(arg left_device_id)"/>
    <arg name="right_device_id" value="$(arg right_device_id)"/>
    <arg name="enable_fake_interface" value="$(arg enable_fake_interface)"/>
  </include>

  <!-- Two computers: the hardware's manager on the robot, the vision pipeline (default machine) on the other. -->
  <group if="$(arg split)" ns="$(arg ns)">
    <node machine="robot" pkg="nodelet" type="nodelet" name="robot_manager" args="manager" output="screen"/>
    <node machine="robot" pkg="nodelet" type="nodelet" name="capture" args="load stereo_terrain_mapping/capture robot_manager" output="screen" required="true">
      <rosparam command="load" file="$(find stereo_terrain_mapping)/config/capture.yaml"/>
      <param name="left_device_id" value="$(arg left_device_id)"/>
      <param name="right_device_id" value="$(arg right_device_id)"/>
      <param name="enable_fake_interface" value="$(arg enable_fake_interface)"/>
      <param name="left_camera_info_url" value="$(arg left_camera_info_url)"/>
      <param name="right_camera_info_url" value="$(arg right_camera_info_url)"/>
    </node>
    <node machine="robot" pkg="nodelet" type="nodelet" name="ptu" args="load stereo_terrain_mapping/ptu robot_manager" output="screen">
      <rosparam command="load" file="$(find stereo_terrain_mapping)/config/ptu.yaml"/>
      <rosparam command="load" file="$(arg calibration)"/>
      <param name="port" value="$(arg ptu_port)"/>
      <param name="publish_tf" value="false"/>  <!-- robot_state_publisher, in the pipeline below -->
    </node>
  </group>
  <include if="$(arg split)" file="$(find stereo_terrain_mapping)/launch/pipeline.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="calibration" value="$(arg calibration)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
  </include>
</launch>
