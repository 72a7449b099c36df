<library path="lib/libstm_nodelets">
  <class name="stereo_terrain_mapping/static_tf" type="stm::StaticTfNodelet" base_class_type="nodelet::Nodelet">
    <description>Publishes the calibration's static transforms (parameter static_transforms) on /tf_static.</description>
  </class>
  <class name="stereo_terrain_mapping/stereo" type="stm::StereoNodelet" base_class_type="nodelet::Nodelet">
    <description>Rectified pair to disparity, depth and points: SAD on edge images, sub-pixel, hole and speckle filters.</description>
  </class>
  <class name="stereo_terrain_mapping/kinfu" type="stm::KinfuNodelet" base_class_type="nodelet::Nodelet">
    <description>Depth to the camera pose in map and the fused surface: CPU KinectFusion Large Scale (moving TSDF volume, 3-level ICP, ray casting, OctoMap world model).</description>
  </class>
  <class name="stereo_terrain_mapping/terrain" type="stm::TerrainNodelet" base_class_type="nodelet::Nodelet">
    <description>Fused surface to a robot-centric 5 mm height map (hole filling, edge-preserving smoothing), the foothold cost map and footholds.</description>
  </class>
  <class name="stereo_terrain_mapping/ptu" type="stm::PtuNodelet" base_class_type="nodelet::Nodelet">
    <description>FLIR PTU-D46 over a serial line: IMU-driven gaze compensation with a PD loop per axis, joint states and their tf.</description>
  </class>
  <class name="stereo_terrain_mapping/calibration" type="stm::CalibrationNodelet" base_class_type="nodelet::Nodelet">
    <description>Camera-to-robot calibration from a coloured marker on the foot: CAMShift tracking in both images, tf for the marker, Levenberg-Marquardt with Brown distortion; writes the calibration yaml and camera_info files.</description>
  </class>
  <class name="stereo_terrain_mapping/capture" type="stm::CaptureNodelet" base_class_type="nodelet::Nodelet">
    <description>Two GenICam cameras through Aravis as one synchronised pair (software, hardware or free-running), timestamps paired, published from the driver's buffers without a copy, with camera_info.</description>
  </class>
</library>
