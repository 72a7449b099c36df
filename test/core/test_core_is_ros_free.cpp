// The core must know nothing of ROS: no file under src/core or include/.../core may include a ROS header.
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace fs = std::filesystem;

TEST(CoreIsRosFree, NoRosHeadersInCoreSources) {
  const std::regex ros_include(
      R"(#\s*include\s*[<"](ros|nodelet|tf2_ros|tf2_msgs|cv_bridge|image_transport|pcl_ros|pcl_conversions|)"
      R"(dynamic_reconfigure|sensor_msgs|geometry_msgs|std_msgs|stereo_msgs|nav_msgs|visualization_msgs|)"
      R"(rosbag|message_filters|diagnostic_updater|camera_info_manager|image_geometry|XmlRpc)[/.])");
  const std::string root = STM_SOURCE_DIR;
  int files = 0;
  std::vector<std::string> offenders;
  for (const std::string& dir : {root + "/src/core", root + "/include/stereo_terrain_mapping/core"}) {
    ASSERT_TRUE(fs::is_directory(dir)) << dir;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (!e.is_regular_file()) continue;
      ++files;
      std::ifstream in(e.path());
      std::string line;
      int n = 0;
      while (std::getline(in, line)) {
        ++n;
        if (std::regex_search(line, ros_include)) offenders.push_back(e.path().string() + ":" + std::to_string(n));
      }
    }
  }
  EXPECT_GT(files, 20) << "the scan found too few core files to be meaningful";
  EXPECT_TRUE(offenders.empty()) << "core files include ROS headers: " << ::testing::PrintToString(offenders);
}

TEST(CoreIsRosFree, ScannerDetectsARosInclude) {
  // The regex above must catch the forms a ROS include takes; guard against a scanner that matches nothing.
  const std::regex ros_include(R"(#\s*include\s*[<"](ros|sensor_msgs)[/.])");
  // Built from pieces so that this file itself does not look like a ROS include to line-based checks.
  const std::string hash_include = std::string("#") + "include ";
  EXPECT_TRUE(std::regex_search(hash_include + "<ros/ros.h>", ros_include));
  EXPECT_TRUE(std::regex_search(hash_include + "\"sensor_msgs/Image.h\"", ros_include));
  EXPECT_FALSE(std::regex_search("#include <opencv2/core.hpp>", ros_include));
}
