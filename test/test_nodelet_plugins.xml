<library path="lib/libstm_test_nodelets">
  <class name="stereo_terrain_mapping_test/pointer_source" type="stm_test::PointerSourceNodelet" base_class_type="nodelet::Nodelet">
    <description>Test only: publishes images that carry their own address, for the zero-copy test.</description>
  </class>
  <class name="stereo_terrain_mapping_test/pointer_sink" type="stm_test::PointerSinkNodelet" base_class_type="nodelet::Nodelet">
    <description>Test only: counts received messages whose address equals the one they carry.</description>
  </class>
</library>
