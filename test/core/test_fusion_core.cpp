// The CPU KinFu LS core against exact geometry: TSDF values, the cyclic shift, ICP, failure detection,
// the world model and the 7-Scenes trajectory.
#include <algorithm>
#include <cmath>
#include <random>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <malloc.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "analytic_depth_scene.h"
#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/fusion/depth_pyramid.h"
#include "stereo_terrain_mapping/core/fusion/depth_sequence.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/fusion/raycaster.h"
#include "stereo_terrain_mapping/core/fusion/tsdf_volume.h"

extern std::string g_data_dir;

namespace stm {
namespace {

using test::AnalyticScene;

PinholeCamera kinectCamera() {
  PinholeCamera c;
  c.fx = c.fy = 525.0;
  c.cx = 319.5;
  c.cy = 239.5;
  return c;
}

double angleDeg(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return rotationAngleBetween(a.linear(), b.linear()) * 180.0 / M_PI;
}

// Integrates `frames` views of the scene from small offsets around the origin.
TsdfVolume integratedVolume(const AnalyticScene& scene, int resolution, double size_m, double trunc_m,
                            const Eigen::Vector3d& centre, int frames) {
  TsdfVolume volume(resolution, size_m, trunc_m, 128);
  volume.reset(volume.originCentredAt(centre));
  const PinholeCamera cam = kinectCamera();
  for (int k = 0; k < frames; ++k) {
    const Eigen::Isometry3d T = transformFromXyzRpy(Eigen::Vector3d(0.02 * k, -0.01 * k, 0.0),
                                                    Eigen::Vector3d(0.01 * k, 0.005 * k, 0.0));
    volume.integrate(scene.render(cam, T), cam, T);
  }
  return volume;
}

TEST(TsdfVolume, PlaneAndSphereDistancesMatchTheAnalyticOnesWithinAVoxel) {
  AnalyticScene scene;
  scene.planes.push_back({Eigen::Vector3d(0, 0, -1), -1.8});  // a wall 1.8 m ahead
  scene.spheres.push_back({Eigen::Vector3d(-0.25, 0.0, 1.2), 0.25});
  const TsdfVolume volume = integratedVolume(scene, 512, 3.0, 0.03, Eigen::Vector3d(0, 0, 1.5), 3);
  const double voxel = volume.voxelSizeM(), trunc = volume.truncationM();
  int checked = 0;
  double worst = 0.0;
  const Eigen::Vector3i lo = volume.origin(), hi = lo + Eigen::Vector3i::Constant(volume.resolution());
  for (int z = lo.z(); z < hi.z(); ++z)
    for (int y = lo.y(); y < hi.y(); y += 3)
      for (int x = lo.x(); x < hi.x(); x += 3) {
        float tsdf;
        int weight;
        if (!volume.voxel(Eigen::Vector3i(x, y, z), &tsdf, &weight)) continue;
        const Eigen::Vector3d p = (Eigen::Vector3d(x, y, z) + Eigen::Vector3d::Constant(0.5)) * voxel;
        const double truth = scene.signedDistance(p);
        if (std::fabs(truth) > 0.7 * trunc) continue;
        // Projective distances equal Euclidean ones only where the surface faces the camera.
        const Eigen::Vector3d to_cam = -p.normalized();
        Eigen::Vector3d normal(0, 0, -1);
        if ((p - scene.spheres[0].centre).norm() < scene.spheres[0].radius + trunc)
          normal = (p - scene.spheres[0].centre).normalized();
        if (normal.dot(to_cam) < std::cos(25.0 * M_PI / 180.0)) continue;
        worst = std::max(worst, std::fabs(tsdf * trunc - truth));
        ++checked;
      }
  EXPECT_GT(checked, 20000);
  EXPECT_LT(worst, voxel) << "largest difference from the analytic distance, m";
}

TEST(TsdfVolume, RaycastSurfaceLiesOnTheAnalyticSurface) {
  AnalyticScene scene = test::roomCornerScene();
  const TsdfVolume volume = integratedVolume(scene, 512, 3.0, 0.03, Eigen::Vector3d(0, 0, 1.5), 3);
  const PinholeCamera cam = kinectCamera();
  const Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  cv::Mat vertices, normals;
  const cv::Mat hint = scene.render(cam, T);
  const RaycastStats stats = raycastVolume(volume, cam, T, hint, 0.3, 3.5, &vertices, &normals, false);
  EXPECT_GT(stats.hits, cam.width * cam.height * 9 / 10);
  std::vector<double> distances;
  for (int v = 0; v < vertices.rows; ++v)
    for (int u = 0; u < vertices.cols; ++u) {
      const cv::Vec3f p = vertices.at<cv::Vec3f>(v, u);
      if (std::isnan(p[0])) continue;
      distances.push_back(std::fabs(scene.signedDistance(Eigen::Vector3d(p[0], p[1], p[2]))));
    }
  ASSERT_GT(distances.size(), 0u);
  double sum = 0.0;
  for (double d : distances) sum += d;
  EXPECT_LT(sum / distances.size(), 0.05 * volume.voxelSizeM()) << "mean distance of ray-cast vertices from the surface, m";
  // The tail: a refinement that gives up on the interpolated field wherever it does not bracket zero
  // between the samples put a third of the crossings up to half a voxel off (95th percentile 0.36 voxel).
  std::nth_element(distances.begin(), distances.begin() + distances.size() * 95 / 100, distances.end());
  EXPECT_LT(distances[distances.size() * 95 / 100], 0.15 * volume.voxelSizeM())
      << "95th percentile of the ray-cast vertices' distance from the surface, m";
}

// The hinted search is the vector march (fusion_kernels::marchRays); without a hint every ray takes the
// scalar march over its whole range. The two bracket each crossing with different samples, and they part
// at silhouettes (a ray that grazes the sphere in the volume but met the wall in the hint's frame), so
// each is held to the analytic surface, and the hinted one must find nearly every surface the full one
// does.
TEST(TsdfVolume, HintedVectorMarchIsAsAccurateAsTheScalarFullMarch) {
  AnalyticScene scene = test::roomCornerScene();
  scene.spheres.push_back({Eigen::Vector3d(0.2, 0.1, 1.1), 0.2});
  const TsdfVolume volume = integratedVolume(scene, 512, 3.0, 0.03, Eigen::Vector3d(0, 0, 1.5), 3);
  const PinholeCamera cam = kinectCamera();
  const Eigen::Isometry3d T = transformFromXyzRpy(Eigen::Vector3d(0.01, 0.0, 0.0), Eigen::Vector3d(0.0, 0.01, 0.0));
  cv::Mat hinted, hinted_normals, full, full_normals;
  const RaycastStats hs = raycastVolume(volume, cam, T, scene.render(cam, T), 0.3, 3.5, &hinted, &hinted_normals, true);
  const RaycastStats fs = raycastVolume(volume, cam, T, cv::Mat(), 0.3, 3.5, &full, &full_normals, false);
  EXPECT_EQ(fs.hinted, 0);
  EXPECT_EQ(hs.full_marches, 0);
  EXPECT_GT(hs.hits, fs.hits * 98 / 100) << "the hinted search found " << hs.hits << " of " << fs.hits;
  auto meanDistance = [&](const cv::Mat& vertices) {
    double sum = 0.0;
    int n = 0;
    for (int v = 0; v < vertices.rows; ++v)
      for (int u = 0; u < vertices.cols; ++u) {
        const cv::Vec3f p = vertices.at<cv::Vec3f>(v, u);
        if (std::isnan(p[0])) continue;
        sum += std::fabs(scene.signedDistance(Eigen::Vector3d(p[0], p[1], p[2])));
        ++n;
      }
    return n ? sum / n : 1e9;
  };
  const double hinted_mean = meanDistance(hinted), full_mean = meanDistance(full);
  EXPECT_LT(hinted_mean, 0.25 * volume.voxelSizeM()) << "mean distance of the hinted surface, m";
  EXPECT_LT(hinted_mean, full_mean + 0.05 * volume.voxelSizeM()) << "against " << full_mean << " m for the full march";
}

// Normals by the vector kernel over whole vectors and the scalar loop over the rest of each row and the
// border rows: a width that is no multiple of any vector, holes, and a pixel lifted off the plane. Every
// pixel on the plane has the plane's normal, its neighbours across the step and the holes included (the
// difference turns one-sided there); the holes, the lifted pixel (no neighbour on its surface) and the
// row's last pixel beside the tail's hole (no neighbour in x at all) have none.
TEST(DepthPyramid, NormalsOfATiltedPlaneAreExactAndNaNWhereUndefined) {
  PinholeCamera cam;
  cam.width = 53;
  cam.height = 7;
  cam.fx = cam.fy = 60.0;
  cam.cx = 26.0;
  cam.cy = 3.0;
  const Eigen::Vector3d n_true = Eigen::Vector3d(0.3, -0.2, -1.0).normalized();  // faces the camera
  const double offset = 1.5;  // plane n . p = -offset
  cv::Mat depth(cam.height, cam.width, CV_32FC1);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d ray((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      depth.at<float>(v, u) = static_cast<float>(-offset / n_true.dot(ray));
    }
  depth.at<float>(2, 5) = 0.0f;   // a hole in the kernel's part of the row
  depth.at<float>(3, 51) = 0.0f;  // and in the scalar tail
  depth.at<float>(4, 20) += 0.5f; // a step: its edges are longer than the limit
  cv::Mat vertices, normals;
  computeVertexMap(depth, cam, &vertices);
  computeNormalMap(vertices, Eigen::Vector3f::Zero(), 0.1f, &normals);
  ASSERT_EQ(normals.size(), depth.size());
  auto undefined = [&](int v, int u) {
    const cv::Point q(u, v);
    return q == cv::Point(5, 2) || q == cv::Point(51, 3) || q == cv::Point(52, 3) || q == cv::Point(20, 4);
  };
  int defined = 0;
  double worst_deg = 0.0;
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const cv::Vec3f n = normals.at<cv::Vec3f>(v, u);
      EXPECT_EQ(std::isnan(n[0]), undefined(v, u)) << "at (" << u << ", " << v << ")";
      if (std::isnan(n[0])) continue;
      const Eigen::Vector3d nd(n[0], n[1], n[2]);
      EXPECT_NEAR(nd.norm(), 1.0, 1e-5);
      worst_deg = std::max(worst_deg, std::acos(std::min(1.0, nd.normalized().dot(n_true))) * 180.0 / M_PI);
      ++defined;
    }
  EXPECT_EQ(defined, cam.width * cam.height - 4);
  EXPECT_LT(worst_deg, 0.05) << "largest angle from the plane's normal, degrees";
}

// Along a crease (a stair's edge seen from above: a tread meeting a riser) the normals are symmetric about
// it: the pixel on the crease blends both faces equally, and each face's pixels next to it keep their
// face's normal to within the blend of one neighbour. The forward difference (KinFu's) put the tread's
// normal on the riser's first pixel and not the other way round, a one-sided bias ICP followed sideways.
TEST(DepthPyramid, NormalsAreSymmetricAboutACrease) {
  const int cols = 41, rows = 5, crease = 20;
  cv::Mat vertices(rows, cols, CV_32FC3);
  // A roof in x: z rises 1 mm per pixel to the crease and falls as much after it, at 2 mm pixel pitch.
  for (int v = 0; v < rows; ++v)
    for (int u = 0; u < cols; ++u)
      vertices.at<cv::Vec3f>(v, u) = cv::Vec3f(0.002f * u, 0.002f * v, 1.0f - 0.001f * (crease - std::abs(u - crease)));
  cv::Mat normals;
  computeNormalMap(vertices, Eigen::Vector3f::Zero(), 0.1f, &normals);
  for (int v = 0; v < rows; ++v) {
    const cv::Vec3f c = normals.at<cv::Vec3f>(v, crease);
    EXPECT_NEAR(c[0], 0.0f, 1e-6) << "the crease pixel leans to neither face, row " << v;
    for (int d = 1; d < 6; ++d) {
      const cv::Vec3f l = normals.at<cv::Vec3f>(v, crease - d), r = normals.at<cv::Vec3f>(v, crease + d);
      EXPECT_NEAR(l[0], -r[0], 1e-6) << d << " pixels either side, row " << v;
      EXPECT_NEAR(l[2], r[2], 1e-6);
    }
  }
}

// A wall measured with noise two thirds of the truncation (stereo's 2 cm at 1.5 m against 3 cm), 60 frames:
// with the band behind each measurement at 3 sigmas the fused surface is where the wall is; with one
// truncation the short measurements drop out at the surface's voxels and the long ones do not, which moves
// the surface away from the camera.
#ifdef __GLIBC__
// The ray caster reads bricks by 32-bit offsets from the first chunk. glibc serves a chunk (1.5 MB) by
// mmap below its threshold and from the heap above it, and moves the threshold with what the process freed
// before, so chunks allocated one by one landed terabytes apart: test_euroc_tracking run on its own ray
// cast with the scalar fallback. Forced here: the first chunk while blocks that size are mmapped, the
// next ones while they come from the heap; the offsets must stay usable.
TEST(TsdfVolume, BrickOffsetsStayUsableWhereverTheAllocatorPutsChunks) {
  // A sanitizer's allocator replaces glibc's and refuses mallopt (returns 0): there the placement is its
  // own, and the offsets must be usable all the same.
  const bool forced = mallopt(M_MMAP_THRESHOLD, 128 * 1024) == 1;
  TsdfVolume volume(256, 3.0, 0.03, 128);
  volume.reset(volume.originCentredAt(Eigen::Vector3d(0, 0, 1.5)));
  volume.reserveBricks(1024);
  if (forced) {
    ASSERT_EQ(mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024), 1);
  }
  volume.reserveBricks(6 * 1024);
  if (forced) {
    ASSERT_EQ(mallopt(M_MMAP_THRESHOLD, 128 * 1024), 1);
  }
  const PinholeCamera cam = kinectCamera();
  const cv::Mat wall(cam.height, cam.width, CV_32FC1, cv::Scalar(1.5));
  ASSERT_GT(volume.integrate(wall, cam, Eigen::Isometry3d::Identity()), 100);
  EXPECT_NE(volume.brickOffsets(), nullptr);
}
#endif

TEST(TsdfVolume, NoisyDepthFusesUnbiasedWithTheNoiseBandBehind) {
  const PinholeCamera cam = kinectCamera();
  const double wall = 1.5, sigma = 0.02, trunc = 0.03, k = sigma / (wall * wall);
  auto fusedCrossing = [&](double behind_k) {
    TsdfVolume volume(256, 3.0, trunc, 128);
    volume.reset(volume.originCentredAt(Eigen::Vector3d(0, 0, wall)));
    std::mt19937 rng(5);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(sigma));
    cv::Mat depth(cam.height, cam.width, CV_32FC1);
    for (int f = 0; f < 60; ++f) {
      for (int v = 0; v < depth.rows; ++v)
        for (int u = 0; u < depth.cols; ++u) depth.at<float>(v, u) = static_cast<float>(wall) + noise(rng);
      volume.integrate(depth, cam, Eigen::Isometry3d::Identity(), behind_k);
    }
    // The zero crossing of the interpolated field along the optical axis, averaged over a patch of rays.
    double sum = 0.0;
    int n = 0;
    for (double x = -0.1; x <= 0.1; x += 0.02)
      for (double y = -0.1; y <= 0.1; y += 0.02) {
        float f_prev = 0.0f;
        double z_prev = 0.0;
        for (double z = wall - 0.1; z < wall + 0.1; z += 0.001) {
          float f;
          if (!volume.interpolate(Eigen::Vector3f(x, y, z), &f)) continue;
          if (z_prev > 0.0 && f_prev > 0.0f && f <= 0.0f) {
            sum += z_prev + 0.001 * f_prev / (f_prev - f);
            ++n;
            break;
          }
          f_prev = f;
          z_prev = z;
        }
      }
    EXPECT_GT(n, 50);
    return n ? sum / n : 0.0;
  };
  const double banded = fusedCrossing(3.0 * k), kinfu = fusedCrossing(0.0);
  std::printf("fused wall at %.1f mm with the 3-sigma band, %.1f mm with one truncation (truth %.1f mm)\n",
              1000 * banded, 1000 * kinfu, 1000 * wall);
  EXPECT_NEAR(banded, wall, 0.001);  // measured 0.3 mm
  EXPECT_GT(kinfu - wall, 0.002) << "the bias the band removes";  // measured 3.3 mm
}

// A shift by k voxels along one axis, in either direction, keeps every voxel the two windows share,
// hands the surface of the slab that leaves to the visitor, and leaves the entering slab empty.
class TsdfShift : public ::testing::TestWithParam<std::tuple<int, int>> {};

TEST_P(TsdfShift, KeepsTheSharedSurfaceIdenticalToAnUnshiftedVolume) {
  const int axis = std::get<0>(GetParam()), k = std::get<1>(GetParam());
  const AnalyticScene scene = test::roomCornerScene();
  const TsdfVolume reference = integratedVolume(scene, 128, 3.0, 0.06, Eigen::Vector3d(0, 0, 1.5), 2);
  TsdfVolume shifted = integratedVolume(scene, 128, 3.0, 0.06, Eigen::Vector3d(0, 0, 1.5), 2);
  Eigen::Vector3i new_origin = shifted.origin();
  new_origin[axis] += k;
  int left_surface = 0;
  shifted.shiftTo(new_origin, 1, [&](const Eigen::Vector3f& p, float, int) {
    const Eigen::Vector3i g = (p / static_cast<float>(shifted.voxelSizeM())).array().floor().cast<int>();
    const Eigen::Vector3i rel = g - new_origin;
    EXPECT_TRUE(rel.minCoeff() < 0 || rel.maxCoeff() >= shifted.resolution()) << "a voxel that stays was handed out";
    ++left_surface;
  });
  int reference_surface_outside = 0;
  reference.forEachSurfaceVoxel(1, [&](const Eigen::Vector3f& p, float, int) {
    const Eigen::Vector3i g = (p / static_cast<float>(reference.voxelSizeM())).array().floor().cast<int>();
    reference_surface_outside += !shifted.inWindow(g);
  });
  EXPECT_EQ(left_surface, reference_surface_outside);
  if (std::abs(k) >= 100) {
    EXPECT_GT(left_surface, 0) << "a shift this far moves surface out of the window";
  }

  int shared = 0, mismatched = 0, stale = 0;
  const Eigen::Vector3i lo = shifted.origin(), hi = lo + Eigen::Vector3i::Constant(shifted.resolution());
  for (int z = lo.z(); z < hi.z(); ++z)
    for (int y = lo.y(); y < hi.y(); ++y)
      for (int x = lo.x(); x < hi.x(); ++x) {
        const Eigen::Vector3i g(x, y, z);
        float a = 0.f, b = 0.f;
        int wa = 0, wb = 0;
        const bool in_a = reference.voxel(g, &a, &wa), in_b = shifted.voxel(g, &b, &wb);
        if (reference.inWindow(g)) {
          shared += in_a;
          mismatched += (in_a != in_b) || (in_a && (a != b || wa != wb));
        } else {
          stale += in_b;  // entered the window: must hold nothing from the slab that left
        }
      }
  EXPECT_GT(shared, 10000);
  EXPECT_EQ(mismatched, 0);
  EXPECT_EQ(stale, 0);

  // Integration after the shift writes the same values as into the unshifted volume.
  TsdfVolume reference_after = integratedVolume(scene, 128, 3.0, 0.06, Eigen::Vector3d(0, 0, 1.5), 2);
  const PinholeCamera cam = kinectCamera();
  const Eigen::Isometry3d T = transformFromXyzRpy(Eigen::Vector3d(0.05, 0.0, 0.1), Eigen::Vector3d(0, 0.03, 0));
  const cv::Mat depth = scene.render(cam, T);
  reference_after.integrate(depth, cam, T);
  shifted.integrate(depth, cam, T);
  mismatched = 0;
  for (int z = lo.z(); z < hi.z(); ++z)
    for (int y = lo.y(); y < hi.y(); y += 2)
      for (int x = lo.x(); x < hi.x(); x += 2) {
        const Eigen::Vector3i g(x, y, z);
        if (!reference_after.inWindow(g)) continue;
        float a = 0.f, b = 0.f;
        int wa = 0, wb = 0;
        const bool in_a = reference_after.voxel(g, &a, &wa), in_b = shifted.voxel(g, &b, &wb);
        mismatched += (in_a != in_b) || (in_a && (a != b || wa != wb));
      }
  EXPECT_EQ(mismatched, 0);
}

INSTANTIATE_TEST_SUITE_P(AxesSignsAndWrapAround, TsdfShift,
                         ::testing::Combine(::testing::Values(0, 1, 2), ::testing::Values(-37, -5, 5, 37, 100)),
                         [](const ::testing::TestParamInfo<std::tuple<int, int>>& i) {
                           const int k = std::get<1>(i.param);
                           return std::string("xyz").substr(std::get<0>(i.param), 1) + (k < 0 ? "_minus" : "_plus") +
                                  std::to_string(std::abs(k));
                         });

FusionConfig testConfig() {
  FusionConfig c;
  c.lost_frames_before_reset = 3;
  return c;
}

TEST(KinfuLargeScale, IcpRecoversASixDofOffsetWithinAMillimetreAndATenthOfADegree) {
  const AnalyticScene scene = test::roomCornerScene();
  const PinholeCamera cam = kinectCamera();
  KinfuLargeScale kinfu(testConfig(), cam);
  ASSERT_TRUE(kinfu.processFrame(scene.render(cam, Eigen::Isometry3d::Identity())).tracked);
  const Eigen::Isometry3d truth =
      transformFromXyzRpy(Eigen::Vector3d(0.025, -0.015, 0.02),
                          Eigen::Vector3d(1.0, -1.5, 0.8) * M_PI / 180.0);
  const FusionFrameResult r = kinfu.processFrame(scene.render(cam, truth));
  ASSERT_TRUE(r.tracked) << r.failure;
  EXPECT_LT((r.T_world_camera.translation() - truth.translation()).norm(), 0.001);
  EXPECT_LT(angleDeg(r.T_world_camera, truth), 0.1);
  EXPECT_EQ(r.icp.degenerate_directions, 0);
}

TEST(KinfuLargeScale, ImuRotationPriorLetsIcpFollowAFastTurn) {
  const AnalyticScene scene = test::roomCornerScene();
  const PinholeCamera cam = kinectCamera();
  const Eigen::Isometry3d truth =
      transformFromXyzRpy(Eigen::Vector3d(0.01, 0.0, 0.0), Eigen::Vector3d(0.0, 14.0, 3.0) * M_PI / 180.0);
  const Eigen::Quaterniond prior(truth.linear());
  for (bool use_prior : {false, true}) {
    KinfuLargeScale kinfu(testConfig(), cam);
    kinfu.processFrame(scene.render(cam, Eigen::Isometry3d::Identity()));
    const FusionFrameResult r = kinfu.processFrame(scene.render(cam, truth), use_prior ? &prior : nullptr);
    const double error_m = (r.T_world_camera.translation() - truth.translation()).norm();
    if (use_prior) {
      ASSERT_TRUE(r.tracked) << r.failure;
      EXPECT_TRUE(r.used_imu_prior);
      EXPECT_LT(error_m, 0.002);
      EXPECT_LT(angleDeg(r.T_world_camera, truth), 0.2);
    } else {
      // 14 degrees in one frame is beyond the motion limit: without the prior the frame must not be
      // accepted with a wrong pose.
      EXPECT_TRUE(!r.tracked || (error_m < 0.002 && angleDeg(r.T_world_camera, truth) < 0.2));
    }
  }
}

TEST(KinfuLargeScale, BlankAndPlanarFramesAreFailuresNotTracked) {
  const AnalyticScene room = test::roomCornerScene();
  AnalyticScene wall;  // the room's back wall alone, as a camera close to it would see it
  wall.planes.push_back(room.planes[1]);
  const PinholeCamera cam = kinectCamera();
  const cv::Mat blank(cam.height, cam.width, CV_32FC1, cv::Scalar(0.0f));
  cv::Mat all_nan(cam.height, cam.width, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));

  KinfuLargeScale kinfu(testConfig(), cam);
  FusionFrameResult r = kinfu.processFrame(wall.render(cam, Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(r.tracked);
  EXPECT_EQ(r.state, TrackingState::kEmpty);
  EXPECT_NE(r.failure.find("too plain"), std::string::npos) << r.failure;

  ASSERT_TRUE(kinfu.processFrame(room.render(cam, Eigen::Isometry3d::Identity())).tracked);
  const Eigen::Isometry3d held = kinfu.pose();
  r = kinfu.processFrame(blank);
  EXPECT_FALSE(r.tracked);
  EXPECT_EQ(r.state, TrackingState::kLost);
  EXPECT_NE(r.failure.find("too few valid depth pixels"), std::string::npos) << r.failure;
  EXPECT_TRUE(r.T_world_camera.isApprox(held)) << "a lost frame holds the pose";

  // The back wall alone, from where the camera is: three directions are free, so the frame is not
  // tracked (ICP would slide along the wall) and the pose is held.
  r = kinfu.processFrame(wall.render(cam, Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(r.tracked);
  EXPECT_NE(r.failure.find("too plain"), std::string::npos) << r.failure;
  EXPECT_TRUE(r.T_world_camera.isApprox(held));

  // Recovery: a frame of the room again tracks, at the right pose.
  const Eigen::Isometry3d truth = transformFromXyzRpy(Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0, 0));
  r = kinfu.processFrame(room.render(cam, truth));
  ASSERT_TRUE(r.tracked) << r.failure;
  EXPECT_LT((r.T_world_camera.translation() - truth.translation()).norm(), 0.001);

  // lost_frames_before_reset (3) NaN frames in a row clear the volume; the pose is kept.
  const Eigen::Isometry3d before_reset = kinfu.pose();
  for (int i = 0; i < 3; ++i) r = kinfu.processFrame(all_nan);
  EXPECT_TRUE(r.volume_reset);
  EXPECT_EQ(r.state, TrackingState::kEmpty);
  EXPECT_EQ(kinfu.volume().allocatedBricks(), 0u);
  r = kinfu.processFrame(room.render(cam, truth));
  EXPECT_TRUE(r.tracked);
  EXPECT_TRUE(r.T_world_camera.isApprox(before_reset)) << "mapping restarts where tracking was lost";
}

TEST(KinfuLargeScale, VolumeFollowsTheCameraAndTheWorldModelKeepsWhatLeft) {
  const AnalyticScene scene = test::roomCornerScene();
  const PinholeCamera cam = kinectCamera();
  FusionConfig config = testConfig();
  config.shift_threshold_m = 0.1;  // a pan of a few degrees moves the target point that far
  KinfuLargeScale kinfu(config, cam);
  const Eigen::Vector3i origin0 = kinfu.volume().origin();
  int shifts = 0;
  for (int k = 0; k <= 12; ++k) {
    // Panning left (towards the side wall) while stepping sideways: the volume follows towards -x, and
    // the slab at +x (back wall and floor) leaves it.
    const Eigen::Isometry3d truth = transformFromXyzRpy(Eigen::Vector3d(-0.005 * k, 0, 0),
                                                        Eigen::Vector3d(0, -1.2 * k * M_PI / 180.0, 0));
    const FusionFrameResult r = kinfu.processFrame(scene.render(cam, truth));
    ASSERT_TRUE(r.tracked) << "frame " << k << ": " << r.failure;
    EXPECT_LT((r.T_world_camera.translation() - truth.translation()).norm(), 0.003) << "frame " << k;
    EXPECT_LT(angleDeg(r.T_world_camera, truth), 0.1) << "frame " << k;
    shifts += r.shifted;
  }
  EXPECT_GE(shifts, 1);
  EXPECT_LT(kinfu.volume().origin().x(), origin0.x());
  ASSERT_GT(kinfu.world().occupiedCells(), 0u);
  // Every occupied cell holds surface: its centre is within a cell diagonal of the analytic surface.
  double worst = 0.0;
  kinfu.world().forEachOccupied([&](const Eigen::Vector3f& c, float size) {
    worst = std::max(worst, std::fabs(scene.signedDistance(c.cast<double>())) / (0.87 * size));
  });
  EXPECT_LE(worst, 1.0);
  const std::string path = ::testing::TempDir() + "/stm_world.bt";
  ASSERT_TRUE(kinfu.world().saveBinary(path));
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  EXPECT_GT(static_cast<long>(in.tellg()), 100);
}

TEST(DepthPyramid, BilateralFilterKeepsHolesAndEdges) {
  cv::Mat depth(40, 40, CV_32FC1, cv::Scalar(1.0f));
  depth(cv::Rect(20, 0, 20, 40)).setTo(2.0f);  // a 1 m step
  depth.at<float>(10, 10) = 0.0f;                // a hole
  cv::Mat out;
  bilateralFilterDepth(depth, 2, 4.5, 0.03, &out);
  EXPECT_EQ(out.at<float>(10, 10), 0.0f);
  EXPECT_FLOAT_EQ(out.at<float>(10, 11), 1.0f) << "the hole must not pull its neighbour towards 0";
  EXPECT_FLOAT_EQ(out.at<float>(5, 19), 1.0f);
  EXPECT_FLOAT_EQ(out.at<float>(5, 20), 2.0f);
}

TEST(DepthSequence, ReadsTumDepthScaledBy5000) {
  const std::string dir = ::testing::TempDir() + "/stm_tum_seq";
  std::system(("mkdir -p " + dir + "/depth").c_str());
  cv::Mat png(480, 640, CV_16UC1, cv::Scalar(7500));  // 1.5 m
  ASSERT_TRUE(cv::imwrite(dir + "/depth/1.png", png));
  std::ofstream(dir + "/depth.txt") << "# timestamp filename\n1305031102.160407 depth/1.png\n";
  const DepthSequence seq(dir, DepthSequenceFormat::kTum, kinectCamera());
  ASSERT_EQ(seq.size(), 1);
  EXPECT_DOUBLE_EQ(seq.stamp(0), 1305031102.160407);
  EXPECT_FLOAT_EQ(seq.depth(0).at<float>(100, 100), 1.5f);
  EXPECT_TRUE(seq.truth().empty());
  EXPECT_THROW(DepthSequence(dir + "/missing", DepthSequenceFormat::kTum), std::runtime_error);
}

// The real-data bound of issue 4: 7-Scenes redkitchen frames 0-99, poses from KinectFusion.
TEST(KinfuLargeScale, SevenScenesRedkitchenAteWithinTwoCentimetres) {
  const DepthSequence seq(g_data_dir + "/7scenes_redkitchen_0-99", DepthSequenceFormat::k7Scenes);
  ASSERT_EQ(seq.size(), 100);
  ASSERT_EQ(seq.truth().size(), 100u);
  EXPECT_DOUBLE_EQ(seq.camera().fx, 585.0);
  FusionConfig config;
  config.depth_noise_k = kStructuredLightDepthNoise;  // Kinect depth
  KinfuLargeScale kinfu(config, seq.camera());
  std::vector<StampedPose> estimate;
  int untracked = 0, capped = 0;
  for (int i = 0; i < seq.size(); ++i) {
    const FusionFrameResult r = kinfu.processFrame(seq.depth(i));
    untracked += !r.tracked;
    for (int level = 0; level < kPyramidLevels; ++level)
      capped += r.icp.level_iterations[level] >= config.icp_iterations[level];
    estimate.push_back({seq.stamp(i), r.T_world_camera});
  }
  const double ate = trajectoryRmseFirstAligned(estimate, seq.truth());
  std::printf("7-Scenes redkitchen 0-99: ATE %.2f mm, %d frames not tracked, %d levels at their iteration cap\n",
              1000.0 * ate, untracked, capped);
  EXPECT_EQ(untracked, 0);
  EXPECT_LT(ate, 0.02);
  // ICP's levels converge or end their limit cycle (icp_limit_cycle.h): hopping between two pair sets,
  // the coarsest level used to run out its 20 iterations in 4 of these frames (7 with AVX2's sums).
  EXPECT_EQ(capped, 0);
}

TEST(FusionConfig, RepairNamesTheDampingKeysAndRestoresTheirDefaults) {
  FusionConfig c;
  c.icp_coarse_damping = std::nan("");
  c.icp_coarse_damping_decay = 1.0;  // would never release the weak directions
  const std::string repairs = repairFusionConfig(&c);
  EXPECT_NE(repairs.find("icp_coarse_damping must"), std::string::npos) << repairs;
  EXPECT_NE(repairs.find("icp_coarse_damping_decay"), std::string::npos) << repairs;
  EXPECT_EQ(c.icp_coarse_damping, FusionConfig().icp_coarse_damping);
  EXPECT_EQ(c.icp_coarse_damping_decay, FusionConfig().icp_coarse_damping_decay);
  FusionConfig undamped;
  undamped.icp_coarse_damping = 0.0;  // Gauss-Newton: allowed
  EXPECT_EQ(repairFusionConfig(&undamped).find("damping"), std::string::npos);
}

}  // namespace
}  // namespace stm
