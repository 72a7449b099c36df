// TsdfVolume::integrate's Highway kernels (fusion_kernels: the brick claims, the voxel update) against
// plain evaluations of their definitions, on a slanted floor with holes, once per instruction set this CPU
// has (each_simd_target.h).
#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "each_simd_target.h"
#include "stereo_terrain_mapping/core/common/pinhole_camera.h"
#include "stereo_terrain_mapping/core/fusion/tsdf_volume.h"

namespace stm {
namespace {

using test::forEachTarget;

// A slanted floor with holes, 0.8-3.5 m, seen from a turned camera: the integration tests' view.
struct SlantedFloorView {
  PinholeCamera cam;
  cv::Mat depth;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // world <- camera
  static constexpr double kBehindK = 0.01;  // a band behind wider than the truncation from about 1.7 m on

  SlantedFloorView() {
    cam.width = 203;
    cam.height = 97;
    cam.fx = cam.fy = 150.0;
    cam.cx = 101.0;
    cam.cy = 48.5;
    depth.create(cam.height, cam.width, CV_32FC1);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int y = 0; y < depth.rows; ++y)
      for (int x = 0; x < depth.cols; ++x)
        depth.at<float>(y, x) = u(rng) < 0.1 ? 0.0f : static_cast<float>(0.8 + 2.7 * x / depth.cols + 0.3 * u(rng));
    T.linear() = (Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.1, -0.2, 0.05);
  }
  TsdfVolume emptyVolume() const {
    TsdfVolume volume(256, 6.0, 0.05, 128);
    volume.reset(volume.originCentredAt(Eigen::Vector3d(0.5, -0.2, 2.0)));
    return volume;
  }
};

// TsdfVolume::integrate's first step (fusion_kernels::claimBricksRow): the bricks its rule names, every
// second pixel and row, samples from a truncation in front to the band behind no farther apart than half
// a brick, counted here one sample at a time. The kernel's multiply-adds round a few samples on a brick's
// face differently: the counts agree within half a percent.
TEST(IntegrationKernels, ClaimTheBricksTheSamplingRuleNames) {
  const SlantedFloorView view;
  const PinholeCamera& cam = view.cam;
  const cv::Mat& depth = view.depth;
  const Eigen::Isometry3d& T = view.T;
  const double behind_k = SlantedFloorView::kBehindK;
  forEachTarget([&] {
    TsdfVolume volume = view.emptyVolume();
    const int claimed = volume.integrate(depth, cam, T, behind_k);
    const double voxel = volume.voxelSizeM(), brick = TsdfVolume::kBrickSide * voxel, trunc = volume.truncationM();
    const Eigen::Vector3i o = volume.origin();
    std::set<std::tuple<int, int, int>> bricks;
    for (int v = 0; v < depth.rows; v += 2)
      for (int x = 0; x < depth.cols; x += 2) {
        const double d = depth.at<float>(v, x);
        if (!(d > 0.0)) continue;
        const Eigen::Vector3d ray = T.linear() * Eigen::Vector3d((x - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
        const double band = trunc + std::max(trunc, behind_k * d * d);
        const int samples = static_cast<int>(band * ray.norm() / (0.5 * brick)) + 2;
        for (int s = 0; s < samples; ++s) {
          const Eigen::Vector3d p = (T.translation() + ray * (d - trunc + s * band / (samples - 1))) / voxel;
          const Eigen::Vector3i g(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())),
                                  static_cast<int>(std::floor(p.z())));
          if (((g - o).array() < 0).any() || ((g - o).array() >= volume.resolution()).any()) continue;
          bricks.emplace(g.x() >> 3, g.y() >> 3, g.z() >> 3);
        }
      }
    ASSERT_GT(bricks.size(), 200u);  // the floor crosses many bricks: not an empty comparison
    EXPECT_NEAR(claimed, static_cast<double>(bricks.size()), 0.005 * bricks.size() + 2.0);
    EXPECT_EQ(volume.allocatedBricks(), static_cast<size_t>(claimed));
  });
}

// The voxel update's definition (TsdfVolume::integrate), in doubles: voxel g's centre projected into the
// depth image (the pixel truncated towards zero), its projective distance along the ray, kept from the
// band behind on, as a fraction of the truncation clamped to [-1, 1]. False where it takes no update.
bool definedUpdate(const SlantedFloorView& view, const cv::Mat& depth, const TsdfVolume& volume, const Eigen::Vector3i& g,
                   double* t_new) {
  const Eigen::Vector3d pc = view.T.inverse() * ((g.cast<double>() + Eigen::Vector3d::Constant(0.5)) * volume.voxelSizeM());
  if (!(pc.z() > 0.05)) return false;
  const double xn = pc.x() / pc.z(), yn = pc.y() / pc.z();
  const double u = view.cam.fx * xn + view.cam.cx + 0.5, v = view.cam.fy * yn + view.cam.cy + 0.5;
  if (!(u > -1.0 && u < depth.cols && v > -1.0 && v < depth.rows)) return false;
  const double d = depth.at<float>(static_cast<int>(v), static_cast<int>(u));
  if (!(d > 0.0)) return false;
  const double trunc = volume.truncationM();
  const double sdf = (d - pc.z()) * std::sqrt(1.0 + xn * xn + yn * yn);
  if (sdf < -std::max(trunc, SlantedFloorView::kBehindK * d * d)) return false;
  *t_new = std::max(-1.0, std::min(1.0, sdf / trunc));
  return true;
}

// Two frames from one pose, the second's depth 4 mm farther: each voxel of the bricks they reached holds
// what the definition gives, in the volume's 16-bit steps: the average of both frames' distances (weight 2)
// or one frame's (weight 1: its brick was reached by that frame alone), and is never observed where
// neither frame defines an update. Voxels sampled along every pixel's ray, from three truncations in front
// to twice the band behind, on every target.
TEST(IntegrationKernels, UpdateEachVoxelAsItsDefinitionSays) {
  const SlantedFloorView view;
  const cv::Mat farther = view.depth + 0.004;  // missing pixels (0) stay missing: 0.004 m is no depth here
  cv::Mat second = farther.clone();
  second.setTo(0.0f, view.depth == 0.0f);
  forEachTarget([&] {
    TsdfVolume volume = view.emptyVolume();
    volume.integrate(view.depth, view.cam, view.T, SlantedFloorView::kBehindK);
    volume.integrate(second, view.cam, view.T, SlantedFloorView::kBehindK);
    const double voxel = volume.voxelSizeM(), trunc = volume.truncationM(), step = 1.0 / TsdfVolume::kTsdfScale;
    std::set<std::tuple<int, int, int>> seen;
    int compared = 0, averaged = 0, wrong = 0;
    for (int y = 0; y < view.depth.rows; ++y)
      for (int x = 0; x < view.depth.cols; ++x) {
        const double d = view.depth.at<float>(y, x);
        if (!(d > 0.0)) continue;
        const Eigen::Vector3d ray((x - view.cam.cx) / view.cam.fx, (y - view.cam.cy) / view.cam.fy, 1.0);
        const double behind = std::max(trunc, SlantedFloorView::kBehindK * d * d);
        for (double z = d - 3.0 * trunc; z < d + 2.0 * behind; z += 0.5 * voxel) {
          const Eigen::Vector3d p = view.T * (ray * z) / voxel;
          const Eigen::Vector3i g(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())),
                                  static_cast<int>(std::floor(p.z())));
          if (!volume.brickAt(g) || !seen.emplace(g.x(), g.y(), g.z()).second) continue;
          double t1 = 0.0, t2 = 0.0;
          const bool u1 = definedUpdate(view, view.depth, volume, g, &t1), u2 = definedUpdate(view, second, volume, g, &t2);
          float t = 0.0f;
          int w = 0;
          if (!volume.voxel(g, &t, &w)) w = 0;
          ++compared;
          bool ok = false;
          if (w == 2) {
            ++averaged;
            ok = u1 && u2 && std::fabs(t - 0.5 * (t1 + t2)) <= 1.5 * step;
          } else if (w == 1) {
            ok = (u1 && std::fabs(t - t1) <= step) || (u2 && std::fabs(t - t2) <= step);
          } else {
            ok = !(u1 && u2);  // its brick was reached by one of them at least, which then updated it
          }
          wrong += !ok;
        }
      }
    ASSERT_GT(averaged, 20000);  // most of the floor's band: not an empty comparison
    // Ties at a pixel's border or at the band's end can fall either way between floats and doubles.
    EXPECT_LE(wrong, compared / 10000) << wrong << " of " << compared;
  });
}

}  // namespace
}  // namespace stm
