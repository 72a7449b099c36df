// rviz in a real X server (Xvfb): once the pipeline publishes cost maps and clouds, screenshots of the whole
// screen (ImageMagick's import) are taken until the view shows the cost map, the point
// clouds and the head model, or a deadline passes. The last screenshot is kept with the test results
// (ROS_TEST_RESULTS_DIR or ~/.ros/test_results, stereo_terrain_mapping/rviz_screenshot.png). It also checks that
// /diagnostics_agg groups the running stages (Stereo, Mapping, Terrain).
//
// What is counted: rviz's "costmap" scheme draws unknown cells (-1) a blue-green grey found nowhere else,
// cost 100 magenta and costs 1-98 from blue (240 deg) to red; the clouds are coloured by height from yellow
// to cyan (hues 60-180), so many such pixels appear only if a cloud is drawn (the background is dark grey,
// the images grey); the head's RobotModel (its URDF, the tf from robot_state_publisher on the bag's joint
// states) has an azure camera bar (hue 213), a hue nothing else in the view has.

#include <cstdlib>
#include <filesystem>
#include <string>

#include <set>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <nav_msgs/OccupancyGrid.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>

#include "wait_for.h"

namespace {

using stm::test::waitFor;

struct ColourCounts {
  int magenta = 0;   // cost map: lethal (edges, the known cells at the frontier)
  int unknown = 0;   // cost map: unknown cells (-1)
  int cost_scale = 0;  // cost map: blue-to-red gradient (hue 0-120 deg... in rviz's costmap palette)
  int rainbow = 0;   // the clouds: yellow (low) to cyan (high) by height
  int head = 0;      // the head's RobotModel: its camera bar is azure
  int total = 0;
};

ColourCounts count(const cv::Mat& bgr) {
  cv::Mat hsv;
  cv::cvtColor(bgr, hsv, cv::COLOR_BGR2HSV);
  ColourCounts c;
  c.total = static_cast<int>(bgr.total());
  for (int y = 0; y < hsv.rows; ++y)
    for (int x = 0; x < hsv.cols; ++x) {
      const cv::Vec3b p = hsv.at<cv::Vec3b>(y, x);
      const int h = p[0] * 2, s = p[1], v = p[2];  // h in degrees
      // The cost map's unknown cells: rviz's costmap scheme draws -1 blue-green grey (0x70 0x89 0x86), at
      // alpha 0.8 over the dark background.
      if (h >= 160 && h <= 190 && s >= 25 && s <= 80 && v >= 90 && v <= 160) ++c.unknown;
      if (s < 120 || v < 90) continue;  // greys and dark: background, grid, images
      if (h >= 280 && h <= 320) ++c.magenta;
      else if (h >= 60 && h <= 190) ++c.rainbow;
      // TF's blue axes and cost 1 are at 240; the panels' blue link text is left of the 3D view (x < 29 %).
      else if (h >= 200 && h <= 228 && s >= 150 && x >= hsv.cols * 29 / 100) ++c.head;
      else ++c.cost_scale;
    }
  return c;
}

std::string resultsDir() {
  const char* env = std::getenv("ROS_TEST_RESULTS_DIR");
  std::string base = env ? env : std::string(std::getenv("HOME") ? std::getenv("HOME") : "/tmp") + "/.ros/test_results";
  base += "/stereo_terrain_mapping";
  // With its parents: on a fresh machine under catkin's run_tests nothing has made ~/.ros/test_results
  // yet, and import could not write the screenshot there (every attempt failed, the test with it).
  std::error_code ignored;
  std::filesystem::create_directories(base, ignored);
  return base;
}

TEST(RvizScreenshot, CostMapCloudsAndHeadModelAreDrawn) {
  ros::NodeHandle nh, pnh("~");
  std::string display;
  pnh.param<std::string>("display", display, ":97");
  int maps = 0, clouds = 0;
  auto sub_map = nh.subscribe<nav_msgs::OccupancyGrid>("terrain/cost_map", 2, [&](const nav_msgs::OccupancyGridConstPtr&) { ++maps; });
  auto sub_cloud = nh.subscribe<sensor_msgs::PointCloud2>("terrain/height_cloud", 2, [&](const sensor_msgs::PointCloud2ConstPtr&) { ++clouds; });
  // The aggregated health (what rqt_robot_monitor shows): one group per running stage.
  std::set<std::string> groups;
  auto sub_agg = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics_agg", 5, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& st : m->status) groups.insert(st.name);
  });
  ASSERT_TRUE(waitFor([&] { return maps >= 5 && clouds >= 5; }, 240.0)) << maps << " cost maps, " << clouds << " height clouds";
  ASSERT_TRUE(waitFor([&] { return groups.count("/Stereo") && groups.count("/Mapping") && groups.count("/Terrain"); }, 30.0))
      << groups.size() << " groups in /diagnostics_agg";

  const std::string path = resultsDir() + "/rviz_screenshot.png";
  const std::string cmd = "DISPLAY=" + display + " import -window root " + path + " 2>/dev/null";
  ColourCounts c;
  // Screenshots until what is counted shows (rviz draws the next frame when data arrives), or 60 s.
  const bool shown = waitFor([&] {
    if (std::system(cmd.c_str()) != 0) return false;
    const cv::Mat shot = cv::imread(path);
    if (shot.empty()) return false;
    c = count(shot);
    return c.unknown > 2000 && c.rainbow > 2000 && c.head > 100;
  }, 60.0);
  RecordProperty("screenshot", path);
  RecordProperty("magenta_px", c.magenta);
  RecordProperty("unknown_px", c.unknown);
  RecordProperty("head_px", c.head);
  RecordProperty("rainbow_px", c.rainbow);
  RecordProperty("cost_scale_px", c.cost_scale);
  EXPECT_TRUE(shown) << "screenshot " << path << ": " << c.unknown << " unknown-cell px, " << c.magenta
                     << " cost-map magenta px, " << c.head << " head px, " << c.rainbow
                     << " cloud rainbow px, " << c.cost_scale << " other saturated px of " << c.total;
  EXPECT_GT(c.unknown, 2000);
  EXPECT_GT(c.rainbow, 2000);
  EXPECT_GT(c.head, 100) << "the head model's azure camera bar";
  // Not a blank frame: the screen holds the 1280x800 view.
  EXPECT_EQ(c.total, 1280 * 800);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "rviz_screenshot");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
