// Checks the terrain nodelet on a synthetic bag played through the whole pipeline (stereo -> kinfu ->
// terrain in one manager): the height map against the scene's true heights (RMSE within 2 m of the
// camera, where the step edges are), the costs on and away from edges, the footholds ~select_footholds
// returns (none on an edge or an unknown cell), and zero copy of the surface clouds.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "wait_for.h"
#include "stereo_terrain_mapping/SelectFootholds.h"
#include "stereo_terrain_mapping/core/common/pfm_io.h"
#include "stereo_terrain_mapping/core/common/trajectory_io.h"
#include "stereo_terrain_mapping/core/synthetic/terrain_scene.h"
#include "stereo_terrain_mapping/core/terrain/terrain_metrics.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

namespace {

using stm::test::waitFor;

TEST(TerrainBag, HeightsCostsAndFootholdsAgainstTheScene) {
  ros::NodeHandle nh, pnh("~");
  int min_maps = 30;
  double max_rmse_m = 0.01, max_edge_error_m = 0.01, max_rmse_off_edges_m = 0.01;
  std::string scene_name = "stairs";
  pnh.param("min_maps", min_maps, min_maps);
  pnh.param("max_height_rmse_m", max_rmse_m, max_rmse_m);
  pnh.param("max_edge_error_m", max_edge_error_m, max_edge_error_m);
  pnh.param("max_height_rmse_off_edges_m", max_rmse_off_edges_m, max_rmse_off_edges_m);
  pnh.param<std::string>("scene", scene_name, scene_name);

  std::vector<stm::StampedPose> estimate, truth;
  std::map<std::string, std::string> diag;
  sensor_msgs::ImageConstPtr height, cost;
  nav_msgs::MapMetaDataConstPtr info;
  nav_msgs::OccupancyGridConstPtr grid;
  int maps = 0;
  ros::Subscriber s1 = nh.subscribe<geometry_msgs::PoseStamped>("mapping/pose", 200, [&](const geometry_msgs::PoseStampedConstPtr& m) {
    estimate.push_back({m->header.stamp.toSec(), stm::fromPoseMsg(m->pose)});
  });
  ros::Subscriber s2 = nh.subscribe<geometry_msgs::PoseStamped>("ground_truth/camera_pose", 200, [&](const geometry_msgs::PoseStampedConstPtr& m) {
    truth.push_back({m->header.stamp.toSec(), stm::fromPoseMsg(m->pose)});
  });
  // The height map and its cost image of one update: the checker keeps the latest pair with equal stamps.
  sensor_msgs::ImageConstPtr pending_height;
  ros::Subscriber s3 = nh.subscribe<sensor_msgs::Image>("terrain/height_map", 5, [&](const sensor_msgs::ImageConstPtr& m) {
    pending_height = m;
  });
  ros::Subscriber s4 = nh.subscribe<sensor_msgs::Image>("terrain/cost_image", 5, [&](const sensor_msgs::ImageConstPtr& m) {
    if (pending_height && pending_height->header.stamp == m->header.stamp && info &&
        info->map_load_time == m->header.stamp) {
      height = pending_height;
      cost = m;
      ++maps;
    }
  });
  ros::Subscriber s5 = nh.subscribe<nav_msgs::MapMetaData>("terrain/height_map_info", 5,
                                                           [&](const nav_msgs::MapMetaDataConstPtr& m) { info = m; });
  ros::Subscriber s6 = nh.subscribe<nav_msgs::OccupancyGrid>("terrain/cost_map", 5,
                                                             [&](const nav_msgs::OccupancyGridConstPtr& m) { grid = m; });
  ros::Subscriber s7 = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& s : m->status)
      if (s.name.find("terrain") != std::string::npos)
        for (const auto& kv : s.values) diag[kv.key] = kv.value;
  });

  ASSERT_TRUE(waitFor([&] { return maps >= min_maps; }, 280.0)) << "only " << maps << " height maps";
  ASSERT_TRUE(waitFor([&] { return grid && !diag.empty(); }, 30.0));
  // Everything about one update, frozen here (callbacks keep running while we call the service).
  const sensor_msgs::ImageConstPtr h = height, c = cost;
  const nav_msgs::MapMetaData in = *info;
  const ros::Time stamp = h->header.stamp;
  ASSERT_EQ(h->header.frame_id, "map");

  // Where map lies in the scene: at the first frame the estimate is exact (it starts from tf), so the
  // first estimated pose and its partner in truth place map.
  std::vector<stm::StampedPose> e_m, t_m;
  stm::matchByStamp(estimate, truth, 1e-4, &e_m, &t_m);
  ASSERT_GT(e_m.size(), 10u);
  const Eigen::Isometry3d T_world_map = t_m.front().pose * e_m.front().pose.inverse();
  Eigen::Vector2d camera_xy(0.0, 0.0);
  for (const auto& e : estimate)
    if (std::fabs(e.t - stamp.toSec()) < 1e-4) camera_xy = e.pose.translation().head<2>();
  stm::SceneConfig scene_config;
  scene_config.type = stm::sceneTypeFromString(scene_name);
  const stm::TerrainScene scene(scene_config);
  auto truth_fn = [&scene](double x, double y) { return scene.height(x, y); };
  const cv::Mat heights = cv_bridge::toCvShare(h, "32FC1")->image, costs = cv_bridge::toCvShare(c, "32FC1")->image;
  const Eigen::Vector2d origin(in.origin.position.x, in.origin.position.y);
  const stm::TerrainMetrics m =
      stm::evaluateTerrain(truth_fn, T_world_map, heights, heights, costs, origin, in.resolution, camera_xy);
  std::printf("terrain after %d maps: %d cells within 2 m, RMSE %.2f mm (%.2f at centres, %.2f over %d cells off the "
              "edges' 1 cm band); edges %d, mean %.2f mm, max %.2f mm; "
              "edge cells %d, min cost %.0f; tread cells %d, max cost %.1f; update %s ms, zero-copy clouds %s of %s\n",
              maps, m.observed_cells, 1000 * m.height_rmse_m, 1000 * m.height_rmse_centre_m,
              1000 * m.height_rmse_off_edges_m, m.off_edge_cells, m.edge_samples,
              1000 * m.edge_mean_error_m, 1000 * m.edge_max_error_m, m.edge_cells, m.edge_min_cost, m.tread_cells,
              m.tread_max_cost, diag["last update ms"].c_str(), diag["zero-copy clouds"].c_str(), diag["clouds"].c_str());
  if (const char* dump = std::getenv("STM_TERRAIN_DUMP")) {  // for looking at a failure by eye
    cv::Mat err(heights.size(), CV_32FC1, cv::Scalar(0.0f));
    for (int iy = 0; iy < heights.rows; ++iy)
      for (int ix = 0; ix < heights.cols; ++ix) {
        const float hh = heights.at<float>(iy, ix);
        if (std::isnan(hh)) continue;
        const Eigen::Vector3d p = T_world_map * Eigen::Vector3d(origin.x() + (ix + 0.5) * in.resolution, origin.y() + (iy + 0.5) * in.resolution, hh);
        err.at<float>(iy, ix) = static_cast<float>(p.z() - scene.height(p.x(), p.y()));
      }
    stm::writePfm(std::string(dump) + "_err.pfm", err);
    stm::writePfm(std::string(dump) + "_height.pfm", heights);
    stm::writePfm(std::string(dump) + "_cost.pfm", costs);
    std::printf("T_world_map\n");
    std::cout << T_world_map.matrix() << "\ncamera " << camera_xy.transpose() << " origin " << origin.transpose() << std::endl;
  }
  EXPECT_GT(m.observed_cells, 30000);
  EXPECT_LE(m.height_rmse_m, max_rmse_m);
  EXPECT_LE(m.height_rmse_off_edges_m, max_rmse_off_edges_m);
  // Enough edge crossings for the placement statistics to mean something (not a quality figure: which
  // crossings have flat ground on both sides within the search window moves with the mapping's arithmetic;
  // 147 on the stairs bag with the model ray cast at half resolution, 189-216 at full, 390+ on the stones;
  // 122 and 243 since step gaps across the line of sight stay unknown, TerrainConfig::step_gap_cells).
  EXPECT_GT(m.edge_samples, 100);
  EXPECT_LE(m.edge_mean_error_m, max_edge_error_m);
  EXPECT_GT(m.edge_cells, 300);
  EXPECT_GE(m.edge_min_cost, 80.0) << "every edge cell costs at least 80";
  EXPECT_GT(m.tread_cells, 10000);
  EXPECT_LT(m.tread_max_cost, 20.0) << "treads away from edges cost below 20";
  // The OccupancyGrid carries the same costs, 0-100, and -1 on unknown cells (nav_msgs' convention).
  ASSERT_EQ(grid->data.size(), static_cast<size_t>(costs.rows) * static_cast<size_t>(costs.cols));
  EXPECT_EQ(grid->info.width, in.width);
  size_t unknown = 0, mismatched = 0;
  for (int8_t v : grid->data) {
    EXPECT_GE(v, -1);
    EXPECT_LE(v, 100);
    unknown += v == -1;
  }
  EXPECT_GT(unknown, 0u) << "the grid reaches beyond what the camera saw";
  if (grid->header.stamp == h->header.stamp && grid->header.stamp == c->header.stamp) {
    for (int iy = 0; iy < heights.rows; ++iy)
      for (int ix = 0; ix < heights.cols; ++ix) {
        const int8_t v = grid->data[static_cast<size_t>(iy) * heights.cols + ix];
        const bool known = std::isfinite(heights.at<float>(iy, ix));
        const float cost = costs.at<float>(iy, ix);
        mismatched += known ? std::fabs(v - cost) > 0.51f : v != -1;
      }
    EXPECT_EQ(mismatched, 0u) << "grid cells that are neither the cost image's cost nor -1 where unknown";
  }

  // Footholds from the nodelet's current map: never on an edge (the true height under the foot varies by
  // less than 2 cm) or an unknown cell.
  ros::ServiceClient select = nh.serviceClient<stereo_terrain_mapping::SelectFootholds>("terrain/select_footholds");
  ASSERT_TRUE(select.waitForExistence(ros::Duration(10.0)));
  int found = 0;
  for (double step : {0.0, 0.1, 0.2}) {
    stereo_terrain_mapping::SelectFootholds srv;
    srv.request.step_length = step;
    ASSERT_TRUE(select.call(srv));
    ASSERT_TRUE(srv.response.success) << srv.response.message;
    for (size_t leg = 0; leg < srv.response.legs.size(); ++leg) {
      if (!srv.response.found[leg]) continue;
      ++found;
      const auto& p = srv.response.positions[leg];
      EXPECT_LT(srv.response.costs[leg], 100.0);
      EXPECT_TRUE(std::isfinite(srv.response.heights[leg]));
      const double range = stm::trueHeightRange(truth_fn, T_world_map, Eigen::Vector2d(p.x, p.y), 0.03);
      EXPECT_LT(range, 0.02) << srv.response.legs[leg] << " at step " << step << " on an edge: (" << p.x << ", " << p.y << ")";
    }
  }
  EXPECT_GE(found, 6) << "footholds for most legs and steps";
  if (stm::kZeroCopyAudit) {  // the count exists only with the audit compiled in (scripts/run_tests.sh)
    EXPECT_GE(std::stol(diag["zero-copy clouds"]), std::stol(diag["clouds"]) * 9 / 10) << "the surface arrives as a shared pointer";
  }
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "terrain_bag_checker");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
