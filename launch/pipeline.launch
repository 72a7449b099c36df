<launch>
  <!-- Every nodelet of stereo_terrain_mapping in one nodelet manager: messages pass as shared pointers. -->
  <arg name="ns" default="/" doc="namespace of the manager and its topics"/>
  <arg name="manager" default="stm_manager" doc="name of the nodelet manager"/>
  <arg name="use_sim_time" default="false" doc="true when replaying a bag with --clock"/>
  <arg name="calibration" default="$(find stereo_terrain_mapping)/config/calibration.yaml" doc="static transforms of the head"/>
  <arg name="stereo_params" default="$(find stereo_terrain_mapping)/config/stereo.yaml" doc="stereo parameters"/>
  <arg name="stereo_matcher" default="$(optenv STM_STEREO_MATCHER)" doc="empty: stereo_params' matcher; 0: the paper's SAD, 1: semi-global matching (the environment's STM_STEREO_MATCHER runs the bag tests with either)"/>
  <arg name="robot_description" default="true" doc="load the head's URDF (generated from the calibration) and run robot_state_publisher on ptu/joint_states: the head's tf, static and moving; false when the robot's own description holds the head, or a bag carries the tf"/>
  <arg name="enable_static_tf" default="false" doc="publish the calibration's static transforms with the static_tf nodelet instead (a system without a URDF; never with robot_description)"/>
  <arg name="enable_stereo" default="true" doc="run the stereo depth nodelet"/>
  <arg name="kinfu_params" default="$(find stereo_terrain_mapping)/config/kinfu.yaml" doc="mapping parameters"/>
  <arg name="enable_kinfu" default="true" doc="run the mapping nodelet (KinFu LS on the CPU)"/>
  <arg name="terrain_params" default="$(find stereo_terrain_mapping)/config/terrain.yaml" doc="terrain parameters"/>
  <arg name="enable_terrain" default="true" doc="run the terrain nodelet (height map, cost map, footholds)"/>
  <arg name="terrain_input" default="mapping/surface" doc="the cloud the terrain fuses"/>
  <arg name="enable_ptu" default="false" doc="run the PTU nodelet (off for bags, which carry the joints already)"/>
  <arg name="ptu_port" default="/dev/ttyUSB0" doc="the PTU's serial device (stm_ptu_simulator makes one: --link PATH)"/>
  <arg name="ptu_params" default="$(find stereo_terrain_mapping)/config/ptu.yaml" doc="PTU parameters"/>
  <arg name="enable_capture" default="false" doc="run the Aravis capture nodelet (off for bags, which carry the images)"/>
  <arg name="left_device_id" default="" doc="left camera's GenICam id, required with enable_capture (arv-tool-0.8 lists them)"/>
  <arg name="right_device_id" default="" doc="right camera's GenICam id, required with enable_capture"/>
  <arg name="enable_fake_interface" default="false" doc="allow Aravis' in-process fake cameras (Fake_1), for tests"/>
  <arg name="enable_diagnostics_aggregator" default="true" doc="group /diagnostics by stage into /diagnostics_agg"/>
  <arg name="capture_params" default="$(find stereo_terrain_mapping)/config/capture.yaml" doc="capture parameters (device ids)"/>
  <arg name="left_camera_info_url" default="file://$(find stereo_terrain_mapping)/config/camera_left.yaml" doc="left camera_info"/>
  <arg name="right_camera_info_url" default="file://$(find stereo_terrain_mapping)/config/camera_right.yaml" doc="right camera_info"/>
  <arg name="enable_calibration" default="false" doc="run the calibration nodelet (services ~start, ~stop, ~solve)"/>
  <arg name="marker_frame" default="foot_marker" doc="the foot marker's frame, from the leg kinematics"/>
  <arg name="output_dir" default="/tmp/stereo_terrain_mapping" doc="the only folder services may write into"/>
  <arg name="manager_prefix" default="$(optenv STM_MANAGER_PREFIX)"
       doc="launch-prefix of the manager, e.g. 'gdb -ex run --args' (default: the environment's STM_MANAGER_PREFIX, which scripts/sanitize.sh sets to preload the sanitizer runtimes)"/>
  <arg name="manager_pkg" default="nodelet" doc="the manager's package (the tests put a manager of their own here)"/>
  <arg name="manager_type" default="nodelet" doc="the manager's executable"/>
  <arg name="manager_args" default="manager" doc="its arguments"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <group ns="$(arg ns)">
    <node pkg="$(arg manager_pkg)" type="$(arg manager_type)" name="$(arg manager)" args="$(arg manager_args)" output="screen"
          launch-prefix="$(arg manager_prefix)">
      <param name="num_worker_threads" value="4"/>
    </node>
    <!-- required: a capture that cannot start (no or wrong device id) stops the launch. -->
    <node if="$(arg enable_capture)" pkg="nodelet" type="nodelet" name="capture"
          args="load stereo_terrain_mapping/capture $(arg manager)" output="screen" required="true">
      <rosparam command="load" file="$(arg capture_params)"/>
      <param name="left_camera_info_url" value="$(arg left_camera_info_url)"/>
      <param name="right_camera_info_url" value="$(arg right_camera_info_url)"/>
      <param name="left_device_id" value="$(arg left_device_id)"/>
      <param name="right_device_id" value="$(arg right_device_id)"/>
      <param name="enable_fake_interface" value="$(arg enable_fake_interface)"/>
    </node>
    <!-- The head's geometry has one owner: robot_state_publisher from the URDF (the PTU's joints from
         ptu/joint_states), or the static_tf nodelet plus the PTU nodelet's ~publish_tf without one. -->
    <param if="$(arg robot_description)" name="robot_description"
           command="rosrun stereo_terrain_mapping stm_head_urdf --calibration $(arg calibration)"/>
    <node if="$(arg robot_description)" pkg="robot_state_publisher" type="robot_state_publisher"
          name="head_state_publisher" output="log">
      <remap from="joint_states" to="ptu/joint_states"/>
    </node>
    <node if="$(arg enable_static_tf)" pkg="nodelet" type="nodelet" name="static_tf"
          args="load stereo_terrain_mapping/static_tf $(arg manager)" output="screen">
      <rosparam command="load" file="$(arg calibration)"/>
    </node>
    <node if="$(arg enable_stereo)" pkg="nodelet" type="nodelet" name="stereo"
          args="load stereo_terrain_mapping/stereo $(arg manager)" output="screen">
      <rosparam command="load" file="$(arg stereo_params)"/>
      <param if="$(eval arg('stereo_matcher') != '')" name="matcher" value="$(arg stereo_matcher)"/>
    </node>
    <node if="$(arg enable_kinfu)" pkg="nodelet" type="nodelet" name="kinfu"
          args="load stereo_terrain_mapping/kinfu $(arg manager)" output="screen">
      <rosparam command="load" file="$(arg kinfu_params)"/>
      <param name="output_dir" value="$(arg output_dir)"/>
    </node>
    <node if="$(arg enable_terrain)" pkg="nodelet" type="nodelet" name="terrain"
          args="load stereo_terrain_mapping/terrain $(arg manager)" output="screen">
      <rosparam command="load" file="$(arg terrain_params)"/>
      <param name="output_dir" value="$(arg output_dir)"/>
      <remap from="input" to="$(arg terrain_input)"/>
    </node>
    <node if="$(arg enable_ptu)" pkg="nodelet" type="nodelet" name="ptu"
          args="load stereo_terrain_mapping/ptu $(arg manager)" output="screen">
      <rosparam command="load" file="$(arg ptu_params)"/>
      <rosparam command="load" file="$(arg calibration)"/>
      <param name="port" value="$(arg ptu_port)"/>
      <param name="publish_tf" value="$(eval not arg('robot_description'))"/>
    </node>
    <node if="$(arg enable_calibration)" pkg="nodelet" type="nodelet" name="calibration"
          args="load stereo_terrain_mapping/calibration $(arg manager)" output="screen">
      <rosparam command="load" file="$(arg calibration)"/>
      <param name="marker_frame" value="$(arg marker_frame)"/>
      <param name="output_dir" value="$(arg output_dir)"/>
    </node>
    <node if="$(arg enable_diagnostics_aggregator)" pkg="diagnostic_aggregator" type="aggregator_node"
          name="diagnostic_aggregator" output="log">
      <rosparam command="load" file="$(find stereo_terrain_mapping)/config/diagnostics.yaml"/>
    </node>
  </group>
</launch>
