<launch>
  <!-- Replays a bag (recorded on the robot, or written by stm_synth) through the pipeline on its clock. -->
  <arg name="bag" doc="bag file to play"/>
  <arg name="rate" default="1.0" doc="playback rate factor"/>
  <arg name="delay" default="3.0" doc="seconds to wait after advertising, so that subscribers connect"/>
  <arg name="ns" default="/" doc="namespace of the pipeline"/>
  <arg name="enable_stereo" default="true" doc="run the stereo depth nodelet"/>
  <arg name="enable_kinfu" default="true" doc="run the mapping nodelet"/>
  <arg name="enable_terrain" default="true" doc="run the terrain nodelet"/>
  <arg name="output_dir" default="/tmp/stereo_terrain_mapping" doc="the only folder services may write into"/>
  <arg name="robot_description" default="false" doc="the head's tf from the URDF and the bag's ptu/joint_states (true for a bag recorded without the head's tf)"/>
  <arg name="enable_static_tf" default="$(eval not arg('robot_description'))" doc="the calibration's static transforms from the static_tf nodelet (false for a bag with its own /tf_static, as stm_dataset_to_bag writes)"/>

  <include file="$(find stereo_terrain_mapping)/launch/pipeline.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="use_sim_time" value="true"/>
    <arg name="enable_stereo" value="$(arg enable_stereo)"/>
    <arg name="enable_kinfu" value="$(arg enable_kinfu)"/>
    <arg name="enable_terrain" value="$(arg enable_terrain)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="enable_static_tf" value="$(arg enable_static_tf)"/>
    <arg name="robot_description" value="$(arg robot_description)"/>
  </include>
  <node pkg="rosbag" type="play" name="player" required="true" output="screen"
        args="--clock --delay=$(arg delay) --rate=$(arg rate) $(arg bag)"/>
</launch>
