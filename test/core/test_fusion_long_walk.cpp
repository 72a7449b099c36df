// A long walk through the large-scale mapping (issue 20): 62 m along a corridor of ground and boulders, the
// volume shifting every 1.5 m. The volume's memory stays what its first metres needed (its bricks are a pool
// that shifts return to), and the world model's octree, which grows with the ground walked over, stays within
// FusionConfig::world_keep_radius_m. Exact depth of analytic primitives (no stereo): this is about memory,
// not accuracy, but every frame must still be tracked and the drift stay under 1 % of the distance. The camera's motion comes as the odom prior a legged
// robot's leg odometry gives.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "analytic_depth_scene.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/fusion/motion_prior.h"

namespace stm {
namespace {

// Ground z = 0 and a boulder every 0.6 m, left and right of the path in turn (they constrain the motion
// along the walk, which the ground alone leaves free).
test::AnalyticScene corridor(double length_m) {
  test::AnalyticScene scene;
  scene.planes.push_back({Eigen::Vector3d::UnitZ(), 0.0});
  int i = 0;
  for (double x = 0.6; x < length_m + 5.0; x += 0.6, ++i)
    scene.spheres.push_back({Eigen::Vector3d(x, (i % 2 ? 0.45 : -0.45) + 0.1 * std::sin(x), 0.05), 0.22});
  return scene;
}

// The camera 0.6 m up at (x, 0), looking along +x and 40 degrees down (optical frame: z forward, y down).
Eigen::Isometry3d cameraAt(double x) {
  const double pitch = 40.0 * M_PI / 180.0;
  const Eigen::Vector3d z(std::cos(pitch), 0.0, -std::sin(pitch)), xr(0.0, -1.0, 0.0);
  Eigen::Matrix3d R;
  R.col(0) = xr;
  R.col(1) = z.cross(xr);
  R.col(2) = z;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(x, 0.0, 0.6);
  return T;
}

// Depth (metres along the optical axis) of the primitives within 5 m of the camera.
cv::Mat render(const test::AnalyticScene& all, const PinholeCamera& cam, const Eigen::Isometry3d& T_wc) {
  test::AnalyticScene near;
  near.planes = all.planes;
  for (const test::Sphere& s : all.spheres)
    if ((s.centre - T_wc.translation()).norm() < 5.0) near.spheres.push_back(s);
  cv::Mat depth(cam.height, cam.width, CV_32FC1, cv::Scalar(0.0f));
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d ray_c = cam.ray(u, v).normalized();
      const double t = near.intersect(T_wc.translation(), T_wc.linear() * ray_c);
      if (std::isfinite(t)) depth.at<float>(v, u) = static_cast<float>(t * ray_c.z());
    }
  return depth;
}

struct Sample {
  double walked_m;
  double world_mb, volume_mb;
  size_t world_cells;
};

double maxOver(const std::vector<Sample>& s, double from_m, double to_m, double Sample::*field) {
  double m = 0.0;
  for (const Sample& x : s)
    if (x.walked_m >= from_m && x.walked_m <= to_m) m = std::max(m, x.*field);
  return m;
}

TEST(FusionLongWalk, VolumeAndWorldMemoryBoundedByConfiguration) {
  const double length_m = 62.0, step_m = 0.05, radius_m = 10.0;
  const test::AnalyticScene scene = corridor(length_m);
  const PinholeCamera cam = PinholeCamera().scaled(0.5);  // the synthetic head's camera at 320x240, f 200 px
  FusionConfig config;
  config.world_keep_radius_m = radius_m;
  config.depth_noise_k = 0.0015;  // exact depth: the weights of a good depth camera
  KinfuLargeScale kinfu(config, cam, cameraAt(0.0));

  std::vector<Sample> samples;
  int frames = 0, tracked = 0, shifts = 0;
  double worst_error_m = 0.0;
  Eigen::Isometry3d T_prev = cameraAt(0.0);
  for (double x = 0.0; x <= length_m; x += step_m, ++frames) {
    const Eigen::Isometry3d T_wc = cameraAt(x);
    MotionPrior prior;
    prior.stamp_s = frames / 15.0;
    prior.has_motion = frames > 0;
    prior.motion = T_prev.inverse() * T_wc;
    T_prev = T_wc;
    const FusionFrameResult r = kinfu.processFrame(render(scene, cam, T_wc), prior);
    tracked += r.tracked;
    shifts += r.shifted;
    worst_error_m = std::max(worst_error_m, (r.T_world_camera.translation() - T_wc.translation()).norm());
    if (r.shifted)
      samples.push_back({x, kinfu.world().memoryBytes() / 1e6, kinfu.volume().memoryBytes() / 1e6,
                         kinfu.world().occupiedCells()});
  }
  ASSERT_FALSE(samples.empty());
  const Sample& last = samples.back();
  // The octree's growth while nothing is pruned yet (the first radius walked), per 10 m.
  const double growth_mb_per_10m = maxOver(samples, 0.0, radius_m, &Sample::world_mb) / (radius_m / 10.0);
  std::printf("long walk: %.1f m, %d frames (%d tracked), %d shifts, worst position error %.1f mm\n"
              "  world model: %.2f MB per 10 m unbounded; with world_keep_radius %.0f m: %.2f MB, %zu cells at the "
              "end (max %.2f MB over the last 30 m; all 62 m would be about %.1f MB)\n"
              "  volume: %.1f MB after the first shift, %.1f MB at the end\n",
              length_m, frames, tracked, shifts, 1e3 * worst_error_m, growth_mb_per_10m, radius_m, last.world_mb,
              last.world_cells, maxOver(samples, length_m - 30.0, length_m, &Sample::world_mb),
              growth_mb_per_10m * length_m / 10.0, samples.front().volume_mb, last.volume_mb);

  EXPECT_EQ(tracked, frames);
  // A bound on the drift of frame-to-model tracking over the walk: 42.9 mm measured over 62 m (0.07 %) with
  // ICP's points from the raw depth (FusionConfig::icp_vertices_from_raw_depth, the default). From the
  // bilateral-filtered depth it drifted 0.7 % of the distance, in heading and pitch (457 mm; 250-674 mm over
  // the model's unit sizes tried): the filter deforms the slanted ground the same way each frame.
  EXPECT_LT(worst_error_m, 0.0025 * length_m);
  EXPECT_GE(shifts, 30);
  // The volume: no growth after the first metres (its brick pool is reused across shifts).
  EXPECT_LE(maxOver(samples, length_m / 2, length_m, &Sample::volume_mb),
            1.05 * maxOver(samples, 0.0, length_m / 2, &Sample::volume_mb));
  // The world model: a plateau once the walk is longer than the radius (pruned every quarter radius, so it
  // holds between 1 and 1.25 radii of ground), far below what the whole walk would take.
  const double plateau_mb = maxOver(samples, 2 * radius_m, 4 * radius_m, &Sample::world_mb);
  EXPECT_GT(plateau_mb, 0.0);
  EXPECT_LE(maxOver(samples, 4 * radius_m, length_m, &Sample::world_mb), 1.1 * plateau_mb);
  EXPECT_LT(last.world_mb, 0.5 * growth_mb_per_10m * length_m / 10.0);
}

}  // namespace
}  // namespace stm
