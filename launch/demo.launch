<launch>
  <!-- The README's main job: replay a synthetic bag through the pipeline and score it against ground truth. -->
  <arg name="bag" doc="bag written by stm_synth"/>
  <arg name="out" doc="folder for metrics.csv and summary.md"/>
  <arg name="rate" default="1.0"/>
  <include file="$(find stereo_terrain_mapping)/launch/replay.launch">
    <arg name="bag" value="$(arg bag)"/>
    <arg name="rate" value="$(arg rate)"/>
  </include>
  <node pkg="stereo_terrain_mapping" type="stm_evaluate" name="evaluate" output="screen">
    <param name="out" value="$(arg out)"/>
  </node>
</launch>
