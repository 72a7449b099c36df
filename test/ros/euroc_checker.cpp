// Checks the pipeline on real stereo (EuRoC V1_01's first 95 frames, converted by stm_dataset_to_bag and
// replayed): depth on every pair at a useful density, every frame the mapping takes tracked, the still
// camera near its first pose, the map levelled from the accelerometer (the bag's IMU has no orientation),
// and the floor flat in the terrain's height map (its floor cells: the known cells within 10 cm of the median
// height, the floor being most of what the camera sees): their plane's residual at most max_floor_residual_m
// (the map's own noise), the plane's tilt at most max_floor_tilt_deg (the levelling's error: the
// accelerometer's bias, about 0.8 deg on this IMU, which no still sequence can separate from gravity), and
// their height std, which holds both, at most max_floor_std_m.
#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "wait_for.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace {

using stm::test::waitFor;

TEST(EurocReplay, DepthTrackingStillnessAndLevelling) {
  ros::NodeHandle nh, pnh("~");
  int min_frames = 40;
  double min_density = 0.5, max_move_m = 0.008, max_turn_deg = 0.25, wait_s = 240.0;
  pnh.param("min_frames", min_frames, min_frames);
  pnh.param("min_density", min_density, min_density);
  pnh.param("max_move_m", max_move_m, max_move_m);
  pnh.param("max_turn_deg", max_turn_deg, max_turn_deg);
  pnh.param("wait_s", wait_s, wait_s);
  double max_floor_std_m = 0.015, max_floor_residual_m = 0.01, max_floor_tilt_deg = 1.5;
  int min_floor_cells = 20000;
  pnh.param("max_floor_std_m", max_floor_std_m, max_floor_std_m);
  pnh.param("max_floor_residual_m", max_floor_residual_m, max_floor_residual_m);
  pnh.param("max_floor_tilt_deg", max_floor_tilt_deg, max_floor_tilt_deg);
  pnh.param("min_floor_cells", min_floor_cells, min_floor_cells);

  std::vector<Eigen::Isometry3d> poses;
  std::vector<double> density;
  int lost = 0, odom = 0;
  double last_pose_wall = 0.0;
  std::map<std::string, std::string> diag;
  ros::Subscriber s1 = nh.subscribe<geometry_msgs::PoseStamped>("mapping/pose", 200, [&](const geometry_msgs::PoseStampedConstPtr& m) {
    poses.push_back(stm::fromPoseMsg(m->pose));
    last_pose_wall = ros::WallTime::now().toSec();
  });
  ros::Subscriber s2 = nh.subscribe<nav_msgs::Odometry>("mapping/odometry", 200, [&](const nav_msgs::OdometryConstPtr& m) {
    ++odom;
    lost += m->pose.covariance[0] < 0.0;
  });
  ros::Subscriber s3 = nh.subscribe<sensor_msgs::Image>("stereo/depth", 200, [&](const sensor_msgs::ImageConstPtr& m) {
    const float* z = reinterpret_cast<const float*>(m->data.data());
    const size_t n = static_cast<size_t>(m->width) * m->height;
    size_t valid = 0;
    for (size_t i = 0; i < n && i * 4 < m->data.size(); ++i) valid += std::isfinite(z[i]) && z[i] > 0.0f;
    density.push_back(static_cast<double>(valid) / n);
  });
  ros::Subscriber s4 = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& s : m->status)
      if (s.name.find("mapping") != std::string::npos)
        for (const auto& kv : s.values) diag[kv.key] = kv.value;
  });
  sensor_msgs::ImageConstPtr height_map;
  nav_msgs::MapMetaDataConstPtr height_info;  // the cell size, as terrain_bag_checker reads it
  std::mutex height_mutex;
  ros::Subscriber s6 = nh.subscribe<nav_msgs::MapMetaData>("terrain/height_map_info", 5, [&](const nav_msgs::MapMetaDataConstPtr& m) {
    std::lock_guard<std::mutex> lock(height_mutex);
    height_info = m;
  });
  ros::Subscriber s5 = nh.subscribe<sensor_msgs::Image>("terrain/height_map", 5, [&](const sensor_msgs::ImageConstPtr& m) {
    std::lock_guard<std::mutex> lock(height_mutex);
    height_map = m;
  });
  ASSERT_TRUE(waitFor([&] { return static_cast<int>(poses.size()) >= min_frames; }, wait_s))
      << "only " << poses.size() << " poses on mapping/pose";
  // The rest of the bag: until no pose came for 2 s.
  ASSERT_TRUE(waitFor([&] { return ros::WallTime::now().toSec() - last_pose_wall > 2.0; }, 60.0));
  ASSERT_TRUE(waitFor([&] { return !diag.empty(); }, 10.0));

  double max_t = 0.0, max_r = 0.0;
  for (const Eigen::Isometry3d& T : poses) {
    const Eigen::Isometry3d d = poses.front().inverse() * T;
    max_t = std::max(max_t, d.translation().norm());
    max_r = std::max(max_r, Eigen::AngleAxisd(d.linear()).angle() * 180.0 / M_PI);
  }
  std::sort(density.begin(), density.end());
  const double median_density = density.empty() ? 0.0 : density[density.size() / 2];
  std::printf("EuRoC replay: %zu depth frames, median density %.2f; %zu poses, %d of %d lost; still camera moved at "
              "most %.2f mm and %.3f deg; levelled from: %s (roll, pitch %s deg)\n",
              density.size(), median_density, poses.size(), lost, odom, 1000 * max_t, max_r,
              diag["levelled from"].c_str(), diag["levelling roll, pitch (deg)"].c_str());
  // The floor in the last height map.
  std::vector<float> heights;
  std::vector<Eigen::Vector3d> cells;  // x, y (metres, from the grid's corner), height
  {
    std::lock_guard<std::mutex> lock(height_mutex);
    ASSERT_TRUE(height_map) << "no terrain/height_map";
    ASSERT_TRUE(height_info) << "no terrain/height_map_info";
    const double cell = height_info->resolution;
    ASSERT_EQ(height_map->encoding, "32FC1");
    ASSERT_EQ(height_map->data.size(), static_cast<size_t>(height_map->step) * height_map->height);
    for (uint32_t r = 0; r < height_map->height; ++r) {
      const float* h = reinterpret_cast<const float*>(&height_map->data[static_cast<size_t>(r) * height_map->step]);
      for (uint32_t c = 0; c < height_map->width; ++c)
        if (std::isfinite(h[c])) heights.push_back(h[c]), cells.emplace_back(cell * c, cell * r, h[c]);
    }
  }
  ASSERT_FALSE(heights.empty()) << "the height map has no known cell";
  std::vector<float> sorted = heights;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double floor_level = sorted[sorted.size() / 2];
  double sum = 0.0, sum2 = 0.0;
  int floor_cells = 0;
  for (const float h : heights)
    if (std::fabs(h - floor_level) < 0.1) sum += h, sum2 += static_cast<double>(h) * h, ++floor_cells;
  const double mean = sum / std::max(1, floor_cells);
  const double floor_std = std::sqrt(std::max(0.0, sum2 / std::max(1, floor_cells) - mean * mean));
  // The floor's plane: its tilt is the levelling's error, its residual the map's own noise.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : cells)
    if (std::fabs(p.z() - floor_level) < 0.1) {
      const Eigen::Vector3d row(p.x(), p.y(), 1.0);
      A += row * row.transpose();
      b += row * p.z();
    }
  const Eigen::Vector3d plane = A.ldlt().solve(b);
  double res2 = 0.0;
  for (const Eigen::Vector3d& p : cells)
    if (std::fabs(p.z() - floor_level) < 0.1) res2 += std::pow(p.z() - plane.dot(Eigen::Vector3d(p.x(), p.y(), 1.0)), 2);
  const double tilt_deg = std::atan(std::hypot(plane.x(), plane.y())) * 180.0 / M_PI;
  const double residual_std = std::sqrt(res2 / std::max(1, floor_cells));
  std::printf("terrain: %zu known cells, floor %d cells at %.3f m, height std %.1f mm; its plane tilted %.2f deg, "
              "residual std %.1f mm\n", heights.size(), floor_cells, floor_level, 1000 * floor_std, tilt_deg,
              1000 * residual_std);
  EXPECT_GT(floor_cells, min_floor_cells);
  EXPECT_LE(residual_std, max_floor_residual_m);
  EXPECT_LE(tilt_deg, max_floor_tilt_deg);
  EXPECT_LE(floor_std, max_floor_std_m);
  EXPECT_GT(median_density, min_density);
  EXPECT_EQ(lost, 0);
  EXPECT_LT(max_t, max_move_m);
  EXPECT_LT(max_r, max_turn_deg);
  EXPECT_EQ(diag["map levelled by the IMU"], "yes");
  EXPECT_NE(diag["levelled from"].find("accelerometer"), std::string::npos) << diag["levelled from"];
  // The bag's IMU starts with its camera: the map was first levelled from a fraction of a second of the
  // accelerometer, then, the vehicle standing, restarted once levelled over the full re-levelling window.
  EXPECT_EQ(diag["map restarts to re-level"], "1");
  EXPECT_GE(std::atof(diag["levelling window (s)"].c_str()), 1.9) << diag["levelling window (s)"];
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "euroc_checker");
  return RUN_ALL_TESTS();
}
