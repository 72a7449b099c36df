# Tests: gtest for the ROS-free core (no roscore), rostest for the nodelets, file checks for launch files.
find_package(rostest REQUIRED)
find_package(roslaunch REQUIRED)

set(STM_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH "shared/data with the real stereo pairs")

# Every gtest shares one main that takes --data DIR (default: the repository's sibling shared/data).
function(stm_add_gtest name)
  catkin_add_gtest(${name} ${ARGN} test/core/test_main_data_dir.cpp)
  target_compile_definitions(${name} PRIVATE STM_DEFAULT_DATA_DIR="${STM_DATA_DIR}"
                                             STM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
endfunction()

stm_add_gtest(test_core_is_ros_free test/core/test_core_is_ros_free.cpp)
stm_add_gtest(test_synthetic test/core/test_synthetic.cpp)
target_link_libraries(test_synthetic stm_core)
stm_add_gtest(test_stereo_core test/core/test_stereo_core.cpp)
target_link_libraries(test_stereo_core stm_core)
stm_add_gtest(test_fusion_core test/core/test_fusion_core.cpp)
target_link_libraries(test_fusion_core stm_core)
stm_add_gtest(test_fusion_helpers test/core/test_fusion_helpers.cpp)
target_link_libraries(test_fusion_helpers stm_core)
stm_add_gtest(test_terrain_core test/core/test_terrain_core.cpp)
target_link_libraries(test_terrain_core stm_core)
stm_add_gtest(test_terrain_ground_truth test/core/test_terrain_ground_truth.cpp)
target_link_libraries(test_terrain_ground_truth stm_core)
stm_add_gtest(test_terrain_cost test/core/test_terrain_cost.cpp)
target_link_libraries(test_terrain_cost stm_core)
stm_add_gtest(test_calibration_yaml test/ros/test_calibration_yaml.cpp)
target_link_libraries(test_calibration_yaml stm_ros)

# Test-only nodelets (zero-copy probes), exported through test/test_nodelet_plugins.xml.
add_library(stm_test_nodelets test/ros/pointer_probe_nodelets.cpp)
target_link_libraries(stm_test_nodelets stm_ros)

# Checker nodes used by the rostests.
add_executable(test_zero_copy_checker test/ros/zero_copy_checker.cpp)
target_link_libraries(test_zero_copy_checker stm_ros ${GTEST_LIBRARIES})
add_executable(test_stereo_bag_checker test/ros/stereo_bag_checker.cpp)
target_link_libraries(test_stereo_bag_checker stm_ros ${GTEST_LIBRARIES})
add_executable(test_stereo_bad_input test/ros/stereo_bad_input.cpp)
target_link_libraries(test_stereo_bad_input stm_ros ${GTEST_LIBRARIES})
add_executable(test_kinfu_bad_input test/ros/kinfu_bad_input.cpp)
target_link_libraries(test_kinfu_bad_input stm_ros ${GTEST_LIBRARIES})
add_dependencies(test_kinfu_bad_input ${PROJECT_NAME}_generate_messages_cpp)
add_executable(test_terrain_bad_input test/ros/terrain_bad_input.cpp)
target_link_libraries(test_terrain_bad_input stm_ros ${GTEST_LIBRARIES})
add_dependencies(test_terrain_bad_input ${PROJECT_NAME}_generate_messages_cpp)
add_executable(test_terrain_bag_checker test/ros/terrain_bag_checker.cpp)
target_link_libraries(test_terrain_bag_checker stm_ros ${GTEST_LIBRARIES})
add_dependencies(test_terrain_bag_checker ${PROJECT_NAME}_generate_messages_cpp)
add_executable(test_kinfu_bag_checker test/ros/kinfu_bag_checker.cpp)
target_link_libraries(test_kinfu_bag_checker stm_ros ${GTEST_LIBRARIES})
add_dependencies(tests stm_test_nodelets test_kinfu_bad_input test_terrain_bad_input test_terrain_bag_checker test_kinfu_bag_checker test_zero_copy_checker test_stereo_bag_checker test_stereo_bad_input
                 stm_nodelets stm_synth)

add_rostest(test/ros/zero_copy_manager.test)
add_rostest(test/ros/zero_copy_standalone.test)
add_rostest(test/ros/stereo_synthetic_bag.test)
add_rostest(test/ros/stereo_bad_input.test)
add_rostest(test/ros/kinfu_bad_input.test)
add_rostest(test/ros/kinfu_synthetic_bag.test)
add_rostest(test/ros/terrain_bad_input.test)
add_rostest(test/ros/terrain_synthetic_bag.test)
add_rostest(test/ros/terrain_stones_bag.test)

roslaunch_add_file_check(launch/pipeline.launch)
roslaunch_add_file_check(launch/replay.launch bag:=/tmp/check.bag)
roslaunch_add_file_check(launch/demo.launch bag:=/tmp/check.bag out:=/tmp)
