<launch>
  <!-- The README's main job: replay a synthetic bag through the pipeline and score it against ground truth. -->
  <arg name="bag" doc="bag written by stm_synth"/>
  <arg name="out" doc="folder for metrics.csv and summary.md"/>
  <arg name="rate" default="1.0"/>
  <arg name="scene" default="stairs" doc="the scene the bag was rendered from, for the terrain's ground truth; none for a dataset's bag (stm_dataset_to_bag)"/>
  <arg name="seed" default="1" doc="the seed it was rendered with"/>
  <arg name="enable_static_tf" default="true" doc="false for a bag with its own /tf_static (stm_dataset_to_bag's)"/>
  <include file="$(find stereo_terrain_mapping)/launch/replay.launch">
    <arg name="bag" value="$(arg bag)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="enable_static_tf" value="$(arg enable_static_tf)"/>
  </include>
  <node pkg="stereo_terrain_mapping" type="stm_evaluate" name="evaluate" output="screen">
    <param name="out" value="$(arg out)"/>
    <param name="scene" value="$(arg scene)"/>
    <param name="seed" value="$(arg seed)"/>
    <!-- Only the last map is scored: the maps are taken over the bag's last half second. -->
    <param name="bag" value="$(arg bag)"/>
  </node>
</launch>
