// The terrain stage on its own: ground-truth depth of the synthetic sequence, placed with the true camera
// poses, through TerrainMapper; the accuracy targets against the scene's true heights, in the
// stairs and stepping-stones scenes.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"
#include "stereo_terrain_mapping/core/terrain/terrain_mapper.h"
#include "stereo_terrain_mapping/core/terrain/terrain_metrics.h"

namespace stm {
namespace {

struct SceneRun {
  TerrainMetrics metrics;
  std::vector<Foothold> footholds;  // found ones, over several steps
  int missing = 0;                  // legs with no reachable known cell
  double worst_foothold_range_m = 0.0;
};

// Frames 0, 3, 6, ... of a 4 s walk; the map follows the robot.
SceneRun runScene(SceneType type) {
  SequenceConfig sc;
  sc.scene.type = type;
  sc.num_frames = 60;
  sc.renderer.camera = sc.renderer.camera.scaled(0.5);  // half VGA: 77k points a frame, plenty at 1-2 m
  const SyntheticSequence seq(sc);
  TerrainMapper mapper;
  const PinholeCamera& cam = sc.renderer.camera;
  std::vector<Eigen::Vector3f> points;
  SceneRun run;
  for (int k = 0; k < sc.num_frames; k += 3) {
    const double t = seq.frameTime(k);
    const StereoFrame frame = seq.renderFrame(k);
    const Eigen::Isometry3d T_map_cam = seq.T_map_left(t);
    points.clear();
    for (int v = 0; v < frame.depth.rows; ++v)
      for (int u = 0; u < frame.depth.cols; ++u) {
        const float z = frame.depth.at<float>(v, u);
        if (std::isfinite(z)) points.push_back((cam.ray(u, v) * z).cast<float>());
      }
    const TerrainUpdateStats s = mapper.update(reinterpret_cast<const uint8_t*>(points.data()), points.size(),
                                               sizeof(Eigen::Vector3f), T_map_cam, T_map_cam.translation(),
                                               seq.T_map_base(t));
    EXPECT_GT(s.fused, points.size() / 2);
  }
  const double t_last = seq.frameTime(sc.num_frames - 1);
  const TerrainScene& scene = seq.scene();
  auto truth = [&scene](double x, double y) { return scene.height(x, y); };
  run.metrics = evaluateTerrain(truth, Eigen::Isometry3d::Identity(), mapper.rawHeights(), mapper.heights(), mapper.cost(),
                                mapper.origin(), mapper.resolutionM(), seq.T_map_left(t_last).translation().head<2>());
  for (double step : {0.0, 0.1, 0.2}) {
    for (const Foothold& f : mapper.footholds(step)) {
      if (!f.found) {
        ++run.missing;
        continue;
      }
      run.footholds.push_back(f);
      run.worst_foothold_range_m = std::max(run.worst_foothold_range_m,
                                            trueHeightRange(truth, Eigen::Isometry3d::Identity(), f.position.head<2>(),
                                                            mapper.config().cost.foot_radius_m));
      int ix, iy;
      EXPECT_TRUE(mapper.map().cellOf(f.position.x(), f.position.y(), &ix, &iy));
      EXPECT_FALSE(std::isnan(mapper.heights().at<float>(iy, ix))) << "a foothold on an unknown cell";
    }
  }
  const TerrainMetrics& m = run.metrics;
  std::printf("%s: %d cells, RMSE %.2f mm (%.2f mm at cell centres, %.2f mm off the edges); edges %d, mean %.2f mm, max %.2f mm; edge cells %d, min cost %.0f, >=80 %.3f; "
              "tread cells %d, max cost %.1f; footholds %zu found, %d missing, worst true height range under a foot %.1f mm\n",
              toString(type).c_str(), m.observed_cells, 1000 * m.height_rmse_m, 1000 * m.height_rmse_centre_m, 1000 * m.height_rmse_off_edges_m, m.edge_samples, 1000 * m.edge_mean_error_m,
              1000 * m.edge_max_error_m, m.edge_cells, m.edge_min_cost, m.edge_cost_fraction_80, m.tread_cells,
              m.tread_max_cost, run.footholds.size(), run.missing, 1000 * run.worst_foothold_range_m);
  return run;
}

void expectTargets(const SceneRun& run) {
  const TerrainMetrics& m = run.metrics;
  EXPECT_GT(m.observed_cells, 40000);
  EXPECT_LE(m.height_rmse_m, 0.01);
  EXPECT_GT(m.edge_cells, 500);
  EXPECT_GE(m.edge_min_cost, 80.0) << "every edge cell costs at least 80";
  EXPECT_GT(m.tread_cells, 10000);
  EXPECT_LT(m.tread_max_cost, 20.0) << "treads away from edges cost below 20";
  EXPECT_GE(run.footholds.size(), 6u);
  EXPECT_LT(run.worst_foothold_range_m, 0.02) << "a foothold within a foot's radius of an edge";
}

TEST(TerrainGroundTruth, StairsMeetTheAccuracyTargets) {
  const SceneRun run = runScene(SceneType::kStairs);
  expectTargets(run);
  EXPECT_GT(run.metrics.edge_samples, 300);
  EXPECT_LE(run.metrics.edge_mean_error_m, 0.01) << "step edges placed within 1 cm";
}

TEST(TerrainGroundTruth, SteppingStonesMeetTheAccuracyTargets) {
  const SceneRun run = runScene(SceneType::kSteppingStones);
  expectTargets(run);
  EXPECT_GT(run.metrics.edge_samples, 300);
  EXPECT_LE(run.metrics.edge_mean_error_m, 0.01) << "stone edges placed within 1 cm";
}

}  // namespace
}  // namespace stm
