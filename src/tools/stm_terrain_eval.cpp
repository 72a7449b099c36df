// stm_terrain_eval: the whole pipeline on a synthetic scene without ROS (stereo, KinFu LS, terrain) and the
// terrain targets against the scene's truth, in seconds: for trying an idea before the bag tests.
//
//   stm_terrain_eval [--scene flat|stairs|stepping_stones|rocks] [--frames N] [--depth stereo|truth] [--matcher sad|sgm]
//   [--dump PREFIX]
//
// Each frame is rendered, matched (or its true depth taken), fused and ray cast; the ray cast's every second
// row and column, with normals (what the mapping nodelet publishes), goes into the terrain mapper, which
// follows the true robot pose. The mapping starts at the true first camera pose, so its frame is the
// scene's. The figures are evaluateTerrain's, twice: over the cells that received points (as the terrain
// core tests count them) and over every known cell of the filtered map (as the bag checker does). --dump writes the
// filtered heights and the known cells' errors (against the highest point in each, as scored) as PREFIX_height.pfm and
// PREFIX_error.pfm, and the fused heights before filtering as PREFIX_fused.pfm.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "command_line.h"
#include "stereo_terrain_mapping/core/common/pfm_io.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"
#include "stereo_terrain_mapping/core/terrain/terrain_mapper.h"
#include "stereo_terrain_mapping/core/terrain/terrain_metrics.h"

namespace {

const char* kUsage =
    "usage: stm_terrain_eval [--scene flat|stairs|stepping_stones|rocks] [--frames N] [--depth stereo|truth] [--matcher sad|sgm]\n"
    "       [--dump PREFIX]\n";

// Every second row and column of the ray cast, organised (NaN where the ray missed), as the mapping
// nodelet's surface_stride 2 publishes it. Returns the cloud's width.
int surfacePoints(const stm::SurfaceLevel& model, std::vector<Eigen::Vector3f>* points,
                  std::vector<Eigen::Vector3f>* normals) {
  points->clear();
  normals->clear();
  for (int v = 0; v < model.vertices.rows; v += 2)
    for (int u = 0; u < model.vertices.cols; u += 2) {
      const cv::Vec3f p = model.vertices.at<cv::Vec3f>(v, u), n = model.normals.at<cv::Vec3f>(v, u);
      points->emplace_back(p[0], p[1], p[2]);
      normals->emplace_back(n[0], n[1], n[2]);
    }
  return (model.vertices.cols + 1) / 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_name = "stepping_stones", depth_source = "stereo", matcher = "sad", dump;
  stm::SceneType scene_type = stm::SceneType::kSteppingStones;
  int frames = 45;  // the terrain bag tests' length
  try {
    for (stm::CommandLine args(argc, argv); args.next();) {
      const std::string& a = args.flag();
      auto next = [&args]() { return args.value(); };
      if (a == "--scene") scene_name = next();
      else if (a == "--frames") frames = args.integer();
      else if (a == "--depth") depth_source = args.word({"stereo", "truth"});
      else if (a == "--matcher") matcher = args.word({"sad", "sgm"});
      else if (a == "--dump") dump = next();
      else args.unknown();
    }
    if (frames < 2) throw std::invalid_argument("--frames must be at least 2");
    scene_type = stm::sceneTypeFromString(scene_name);  // throws on an unknown scene
  } catch (const std::exception& e) {
    std::cerr << "stm_terrain_eval: " << e.what() << "\n" << kUsage;
    return 2;
  }
  stm::SequenceConfig sc;
  sc.scene.type = scene_type;
  sc.num_frames = frames;
  const stm::SyntheticSequence seq(sc);
  const stm::StereoCamera stereo_camera = seq.stereoCamera();
  const stm::PinholeCamera& cam = stereo_camera.left;
  stm::StereoConfig stereo_config;  // the defaults, as config/stereo.yaml gives them
  if (matcher == "sgm") stereo_config.matcher = stm::MatcherType::kSemiGlobal;
  stm::StereoPipeline stereo(stereo_config);
  stm::FusionConfig fusion_config;
  stm::repairFusionConfig(&fusion_config);
  stm::KinfuLargeScale kinfu(fusion_config, cam, seq.T_map_left(seq.frameTime(0)));
  stm::TerrainMapper mapper;
  std::vector<Eigen::Vector3f> points, normals;
  cv::Mat disparity, depth;
  int tracked = 0;
  double fuse_ms = 0.0, filter_ms = 0.0, cost_ms = 0.0;  // the terrain update's, mean over the frames
  for (int k = 0; k < frames; ++k) {
    const double t = seq.frameTime(k);
    const stm::StereoFrame frame = seq.renderFrame(k);
    if (depth_source == "truth") {
      depth = frame.depth;
    } else {
      stereo.process(frame.left, frame.right, disparity);
      stm::disparityToDepth(disparity, cam.fx, stereo_camera.baseline_m, depth);
    }
    tracked += kinfu.processFrame(depth).tracked;
    const int width = surfacePoints(kinfu.model().levels[0], &points, &normals);
    const stm::TerrainUpdateStats u =
        mapper.update(reinterpret_cast<const uint8_t*>(points.data()), points.size(), sizeof(Eigen::Vector3f),
                      Eigen::Isometry3d::Identity(), kinfu.pose().translation(), seq.T_map_base(t),
                      reinterpret_cast<const uint8_t*>(normals.data()), width);
    fuse_ms += u.fuse_ms / frames;
    filter_ms += u.filter_ms / frames;
    cost_ms += u.cost_ms / frames;
  }
  const stm::TerrainScene& scene = seq.scene();
  auto truth = [&scene](double x, double y) { return scene.height(x, y); };
  const Eigen::Isometry3d error = seq.T_map_left(seq.frameTime(frames - 1)).inverse() * kinfu.pose();
  std::printf("stm_terrain_eval: %s, %d frames, %s depth (%s); %d tracked, last pose off by %.2f mm and %.3f deg\n",
              scene_name.c_str(), frames, depth_source.c_str(),
              depth_source == "truth" ? "no matcher" : matcher.c_str(), tracked, 1000 * error.translation().norm(),
              Eigen::AngleAxisd(error.rotation()).angle() * 180.0 / M_PI);
  std::printf("  terrain update, mean: fuse %.2f ms (with the lip mask), filter %.2f ms, cost %.2f ms\n", fuse_ms,
              filter_ms, cost_ms);
  // Over the cells that received points (the core tests' rule), then over every known cell of the
  // filtered map, filled ones included (the bag checker's rule).
  cv::Mat errors;  // of the known cells, against the metric's truth
  for (const bool fused_only : {true, false}) {
    const stm::TerrainMetrics m = stm::evaluateTerrain(
        truth, Eigen::Isometry3d::Identity(), fused_only ? mapper.rawHeights() : mapper.heights(), mapper.heights(),
        mapper.cost(), mapper.origin(), mapper.resolutionM(), kinfu.pose().translation().head<2>(),
        stm::TerrainMetricsConfig(), &errors);
    std::printf("  %s: %d cells within 2 m: RMSE %.2f mm (%.2f at centres, %.2f over %d cells off the edges' band)\n",
                fused_only ? "fused" : "known", m.observed_cells, 1000 * m.height_rmse_m,
                1000 * m.height_rmse_centre_m, 1000 * m.height_rmse_off_edges_m, m.off_edge_cells);
    std::printf("    edges %d, mean %.2f mm, max %.2f mm; edge cells %d, min cost %.0f; tread cells %d, max cost %.1f\n",
                m.edge_samples, 1000 * m.edge_mean_error_m, 1000 * m.edge_max_error_m, m.edge_cells,
                m.edge_min_cost, m.tread_cells, m.tread_max_cost);
  }
  if (!dump.empty()) {
    stm::writePfm(dump + "_height.pfm", mapper.heights());
    stm::writePfm(dump + "_fused.pfm", mapper.rawHeights());
    stm::writePfm(dump + "_error.pfm", errors);
  }
  return 0;
}
