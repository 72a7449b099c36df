cmake_minimum_required(VERSION 3.16)
project(stereo_terrain_mapping)
# rviz is not a run-time dependency (it pulls Qt and OpenGL onto the robot); launch/rviz.launch is for the
# operator's machine, README says to install it there.
#catkin_lint: ignore launch_depend

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Portable: no -march=native. SIMD goes through OpenCV's universal intrinsics (compiled for the x86-64
# baseline, SSE2), Highway in the SAD matcher's and the terrain's point kernels, which compiles them for
# several targets and picks the widest the CPU has at run time (SSE4, AVX2, AVX-512), and GCC's
# target_clones (an AVX2 + FMA copy beside the baseline one, picked at load time) on a few hot loops.
add_compile_options(-Wall -Wextra)

# Sorted (catkin_lint), spelled out twice: message_generation at build time, message_runtime exported.
find_package(catkin REQUIRED COMPONENTS camera_calibration_parsers camera_info_manager cv_bridge
    diagnostic_msgs diagnostic_updater dynamic_reconfigure geometry_msgs image_geometry image_transport
    message_filters message_generation nav_msgs nodelet pluginlib rosbag roscpp sensor_msgs std_msgs std_srvs
    stereo_msgs tf2 tf2_eigen tf2_msgs tf2_ros visualization_msgs xmlrpcpp)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d video)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(hwy REQUIRED)  # Highway: SIMD with run-time dispatch (libhwy-dev)
# Highway compiles the kernels for each target of the architecture that the compiler can attain, except the
# sizeless ones (Arm's SVE, RISC-V's vectors): the kernels keep vectors in arrays and structs (ICP's 28 sums,
# the semi-global paths' register chains), which sizeless vector types cannot be, so with them the package
# did not compile on aarch64. An Arm board runs the NEON code (128 bits), all that Cortex-A cores without
# SVE (Raspberry Pi, Jetson) have in any case.
add_compile_definitions("HWY_DISABLED_TARGETS=(HWY_SVE|HWY_SVE2|HWY_SVE_256|HWY_SVE2_128|HWY_RVV)")
find_package(octomap REQUIRED)  # the fusion world model (liboctomap-dev)

add_service_files(FILES SaveTerrain.srv SaveWorld.srv SelectFootholds.srv SolveCalibration.srv)
generate_messages(DEPENDENCIES geometry_msgs std_msgs)
generate_dynamic_reconfigure_options(cfg/Stereo.cfg cfg/Kinfu.cfg cfg/Terrain.cfg cfg/Ptu.cfg cfg/Calibration.cfg cfg/Capture.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES stm_capture stm_core stm_eval stm_ros
  CATKIN_DEPENDS camera_calibration_parsers camera_info_manager cv_bridge diagnostic_msgs diagnostic_updater
    dynamic_reconfigure geometry_msgs image_geometry image_transport message_filters message_runtime nav_msgs
    nodelet pluginlib rosbag roscpp sensor_msgs std_msgs std_srvs stereo_msgs tf2 tf2_eigen tf2_msgs tf2_ros
    visualization_msgs xmlrpcpp
  DEPENDS OpenCV)

# ---------------------------------------------------------------------------------------------------------
# ROS-free core. Its target sees only this package's include/ plus Eigen and OpenCV: never catkin's include
# directories (test_core_is_ros_free also scans its sources for ROS headers).
add_library(stm_core
  src/core/calibration/calibration_solver.cpp
  src/core/calibration/camera_model.cpp
  src/core/calibration/marker_tracker.cpp
  src/core/capture/clock_mapper.cpp
  src/core/common/attitude_filter.cpp
  src/core/common/bilateral_filter.cpp
  src/core/common/bilateral_kernels.cpp
  src/core/common/downstream_pacer.cpp
  src/core/common/gravity_levelling.cpp
  src/core/common/imu_attitude_buffer.cpp
  src/core/common/output_path.cpp
  src/core/common/pfm_io.cpp
  src/core/common/relevel_policy.cpp
  src/core/common/speckle_filter.cpp
  src/core/common/speckle_kernels.cpp
  src/core/common/take_share_monitor.cpp
  src/core/fusion/depth_pyramid.cpp
  src/core/fusion/fusion_config.cpp
  src/core/fusion/fusion_kernels.cpp
  src/core/fusion/gyro_integrator.cpp
  src/core/fusion/icp_kernels.cpp
  src/core/fusion/icp_limit_cycle.cpp
  src/core/fusion/kinfu_large_scale.cpp
  src/core/fusion/model_update_policy.cpp
  src/core/fusion/motion_prior.cpp
  src/core/fusion/odometry_estimate.cpp
  src/core/fusion/projective_icp.cpp
  src/core/fusion/raycaster.cpp
  src/core/fusion/tsdf_volume.cpp
  src/core/fusion/world_model.cpp
  src/core/head/camera_head.cpp
  src/core/ptu/gaze_controller.cpp
  src/core/ptu/ptu_driver.cpp
  src/core/ptu/ptu_limits.cpp
  src/core/ptu/ptu_protocol.cpp
  src/core/ptu/serial_port.cpp
  src/core/stereo/disparity_filters.cpp
  src/core/stereo/edge_prefilter.cpp
  src/core/stereo/hole_fill_kernels.cpp
  src/core/stereo/sad_kernels.cpp
  src/core/stereo/sad_matcher.cpp
  src/core/stereo/sgm_kernels.cpp
  src/core/stereo/sgm_matcher.cpp
  src/core/stereo/stereo_config.cpp
  src/core/stereo/stereo_pipeline.cpp
  src/core/stereo/stereo_rectifier.cpp
  src/core/stereo/window_masks.cpp
  src/core/terrain/cost_kernels.cpp
  src/core/terrain/cost_map.cpp
  src/core/terrain/foothold_selection.cpp
  src/core/terrain/height_filters.cpp
  src/core/terrain/height_map.cpp
  src/core/terrain/rim_kernels.cpp
  src/core/terrain/terrain_files.cpp
  src/core/terrain/terrain_kernels.cpp
  src/core/terrain/terrain_mapper.cpp
)
target_include_directories(stm_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# sad_kernels.cpp and sgm_kernels.cpp re-include themselves by their path from the package root (Highway's
# foreach_target).
target_include_directories(stm_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${OCTOMAP_INCLUDE_DIRS})
find_package(Threads REQUIRED)
# Eigen and OpenCV reach the core's users through their imported targets' include paths.
target_link_libraries(stm_core PUBLIC ${OpenCV_LIBS} Eigen3::Eigen Threads::Threads PRIVATE hwy::hwy ${OCTOMAP_LIBRARIES})
# Calls between the core's own functions go direct, not through the PLT (nothing interposes them): the
# ray caster's trilinear lookups spent 5 % of a mapping frame in TsdfVolume::voxel via its PLT stub.
target_compile_options(stm_core PRIVATE -fno-semantic-interposition)
# The core reads neither floating-point traps nor errno after a math call. Under the defaults GCC may not
# if-convert a loop whose float compares could trap, nor vectorise std::sqrt (errno): each cell's test of
# an unknown (NaN) height then stayed a branch (the terrain's edge-raising pass, 0.20 ms at 400x400). The
# values are the same; only what the compiler may assume about flags changes.
target_compile_options(stm_core PRIVATE -fno-trapping-math -fno-math-errno)

# Evaluation, ROS-free as well: the synthetic scenes and their renderer, dataset loaders, metrics, the OpenCV
# baseline matchers, the PTU simulator. Tools, tests and benchmarks link it; the nodelets do not.
add_library(stm_eval
  src/core/calibration/calibration_scene.cpp
  src/core/common/simd_targets.cpp
  src/core/common/trajectory_io.cpp
  src/core/fusion/depth_sequence.cpp
  src/core/ptu/compensation_simulation.cpp
  src/core/ptu/ptu_simulator.cpp
  src/core/ptu/pty_simulator_server.cpp
  src/core/stereo/disparity_metrics.cpp
  src/core/stereo/euroc_dataset.cpp
  src/core/stereo/kalibr_dataset.cpp
  src/core/stereo/opencv_matchers.cpp
  src/core/stereo/stereo_datasets.cpp
  src/core/synthetic/fisheye_view.cpp
  src/core/synthetic/sequence_files.cpp
  src/core/synthetic/stereo_renderer.cpp
  src/core/synthetic/synthetic_sequence.cpp
  src/core/synthetic/terrain_scene.cpp
  src/core/synthetic/trot_motion.cpp
  src/core/synthetic/value_noise.cpp
  src/core/terrain/terrain_metrics.cpp
)
target_link_libraries(stm_eval PUBLIC stm_core PRIVATE hwy::hwy yaml-cpp)
target_compile_options(stm_eval PRIVATE -fno-semantic-interposition)

# The Aravis camera wrapper: ROS-free too, in its own library so that only capture links glib and Aravis.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)  # libaravis-dev
add_library(stm_capture src/core/capture/aravis_camera.cpp)
target_link_libraries(stm_capture PUBLIC stm_core PRIVATE PkgConfig::ARAVIS)

# ---------------------------------------------------------------------------------------------------------
# ROS layer: message conversions shared by nodelets and tools, then the nodelets.
# From here on every target sees catkin's headers (the core above never does).
include_directories(SYSTEM ${catkin_INCLUDE_DIRS})
add_library(stm_ros
  src/ros/calibration_output.cpp
  src/ros/calibration_yaml.cpp
  src/ros/cloud_layout.cpp
  src/ros/conversions.cpp
  src/ros/head_urdf.cpp
  src/ros/image_layout.cpp
  src/ros/image_views.cpp
  src/ros/point_clouds.cpp
  src/ros/stage_diagnostics.cpp
  src/ros/tf_lookup.cpp
  src/ros/zero_copy_audit.cpp
)
target_link_libraries(stm_ros PUBLIC stm_core ${catkin_LIBRARIES} yaml-cpp)
# The zero-copy audit (ros/zero_copy_audit.h) is for the tests' proof that messages are shared, not copied:
# off by default, so a plain catkin_make (tests or not) builds nodelets whose audit calls are empty inline
# stubs. scripts/run_tests.sh turns it on; without it the zero-copy rostests are not registered and the bag
# checkers skip their zero-copy assertions (test/tests.cmake says so at configure time).
option(${PROJECT_NAME}_ZERO_COPY_AUDIT "compile the zero-copy audit into the nodelets (the zero-copy tests need it)"
       OFF)
if(${PROJECT_NAME}_ZERO_COPY_AUDIT)
  target_compile_definitions(stm_ros PUBLIC STM_ZERO_COPY_AUDIT)
endif()
add_dependencies(stm_ros ${catkin_EXPORTED_TARGETS})

add_library(stm_nodelets
  src/nodelets/calibration_nodelet.cpp
  src/nodelets/capture_nodelet.cpp
  src/nodelets/kinfu_nodelet.cpp
  src/nodelets/kinfu_outputs.cpp
  src/nodelets/ptu_nodelet.cpp
  src/nodelets/static_tf_nodelet.cpp
  src/nodelets/stereo_nodelet.cpp
  src/nodelets/terrain_nodelet.cpp
)
target_link_libraries(stm_nodelets PUBLIC stm_ros stm_capture)
add_dependencies(stm_nodelets ${PROJECT_NAME}_gencfg ${PROJECT_NAME}_generate_messages_cpp)

# ---------------------------------------------------------------------------------------------------------
# Tools
add_executable(stm_synth src/tools/bag_writer.cpp src/tools/stm_synth.cpp)
target_link_libraries(stm_synth stm_eval stm_ros)

add_executable(stm_evaluate src/tools/stm_evaluate.cpp)
target_link_libraries(stm_evaluate stm_eval stm_ros)

add_executable(stm_disparity src/tools/stm_disparity.cpp)
target_link_libraries(stm_disparity stm_eval stm_core)

add_executable(stm_fusion src/tools/stm_fusion.cpp)
target_link_libraries(stm_fusion stm_eval stm_core)
add_executable(stm_dataset_to_bag src/tools/bag_writer.cpp src/tools/stm_dataset_to_bag.cpp)
target_link_libraries(stm_dataset_to_bag stm_eval stm_ros)
add_executable(stm_head_urdf src/tools/stm_head_urdf.cpp)
target_link_libraries(stm_head_urdf stm_ros)
add_executable(stm_terrain_eval src/tools/stm_terrain_eval.cpp)
target_link_libraries(stm_terrain_eval stm_eval stm_core)

add_executable(stm_stereo_benchmark bench/stereo_benchmark.cpp)
target_link_libraries(stm_stereo_benchmark stm_eval stm_core)

add_executable(stm_fusion_benchmark bench/fusion_benchmark.cpp)
# opencv_rgbd: an imported target of OpenCV's config whatever COMPONENTS asked for (libopencv-contrib-dev).
target_link_libraries(stm_fusion_benchmark stm_eval stm_core opencv_rgbd)
target_compile_definitions(stm_fusion_benchmark PRIVATE STM_DEFAULT_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared/data")

add_executable(stm_capture_benchmark bench/capture_benchmark.cpp)
target_link_libraries(stm_capture_benchmark stm_capture)

add_executable(stm_calibrate src/tools/stm_calibrate.cpp)
target_link_libraries(stm_calibrate stm_eval stm_ros)

add_executable(stm_ptu_benchmark bench/ptu_benchmark.cpp)
target_link_libraries(stm_ptu_benchmark stm_eval stm_core)

add_executable(stm_ptu_simulator src/tools/stm_ptu_simulator.cpp)
target_link_libraries(stm_ptu_simulator stm_eval stm_core)

# The terrain benchmark's peer is built from PCL (VoxelGrid) and OpenCV parts.
find_package(PCL REQUIRED COMPONENTS common filters)
add_executable(stm_terrain_benchmark bench/terrain_benchmark.cpp)
target_include_directories(stm_terrain_benchmark PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(stm_terrain_benchmark stm_eval stm_core ${PCL_LIBRARIES})

install(TARGETS stm_calibrate stm_capture stm_capture_benchmark stm_core stm_dataset_to_bag stm_disparity stm_eval stm_evaluate stm_fusion
  stm_fusion_benchmark stm_head_urdf stm_nodelets stm_ptu_benchmark stm_ptu_simulator stm_ros stm_stereo_benchmark stm_synth stm_terrain_benchmark stm_terrain_eval
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
# The demo report's figures (matplotlib), run by scripts/run_demo.sh after stm_evaluate.
catkin_install_python(PROGRAMS scripts/plot_report.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY config launch rviz urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---------------------------------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  include(test/tests.cmake)
endif()
