<launch>
  <!-- rviz with the operator's view (rviz/terrain.rviz): images, clouds, maps, tf and footholds. -->
  <arg name="ns" default="/" doc="namespace of the pipeline's topics"/>
  <arg name="config" default="$(find stereo_terrain_mapping)/rviz/terrain.rviz" doc="rviz configuration"/>
  <group ns="$(arg ns)">
    <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg config)" output="screen"/>
  </group>
</launch>
