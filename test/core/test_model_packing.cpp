// ModelPyramid::packed, the ray-cast model as ICP reads it (16 bits a value, fusion_kernels::packModelRow):
// every value within half a unit of the float model, missing and out-of-range surface marked, on every
// instruction set this CPU has (each_simd_target.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "each_simd_target.h"
#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/fusion/projective_icp.h"

namespace stm {
namespace {

TEST(ModelPyramid, PacksTheModelInSixteenBitsWithinHalfAUnit) {
  // ICP reads the model from ModelPyramid::packed: offsets from the model camera's centre in units of
  // max range / 32767, normals times 32767. Each must come back within half a unit; no vertex, no normal
  // and a vertex beyond the range (on any axis) must read as no surface. 37 columns: whole vectors on
  // every target, and a tail.
  const Eigen::Isometry3d pose = transformFromXyzRpy(Eigen::Vector3d(1.2, -0.4, 0.7), Eigen::Vector3d(0.1, 0.2, -0.3));
  const Eigen::Vector3d centre = pose.translation();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const int cols = 37, rows = 3;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> offset(-3.9f, 3.9f);
  cv::Mat vertices(rows, cols, CV_32FC3), normals(rows, cols, CV_32FC3);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) {
      const Eigen::Vector3f n = Eigen::Vector3f(offset(rng), offset(rng), offset(rng)).normalized();
      vertices.at<cv::Vec3f>(y, x) = cv::Vec3f(centre.x() + offset(rng), centre.y() + offset(rng), centre.z() + offset(rng));
      normals.at<cv::Vec3f>(y, x) = cv::Vec3f(n.x(), n.y(), n.z());
    }
  const std::vector<int> none = {1, 2, 3, 35};
  vertices.at<cv::Vec3f>(1, 1) = cv::Vec3f(nan, nan, nan);
  normals.at<cv::Vec3f>(1, 2) = cv::Vec3f(nan, nan, nan);
  vertices.at<cv::Vec3f>(1, 3)[2] = static_cast<float>(centre.z() - 4.1);  // beyond 4 m on z only
  vertices.at<cv::Vec3f>(1, 35)[0] = static_cast<float>(centre.x() + 4.1);
  const cv::Mat v_in = vertices.clone(), n_in = normals.clone();
  PinholeCamera cam;
  cam.width = cols;
  cam.height = rows;
  cam.fx = cam.fy = 8.0;
  cam.cx = cam.cy = 1.0;
  test::forEachTarget([&] {
    cv::Mat v_work = v_in.clone(), n_work = n_in.clone();
    ModelPyramid model;
    model.build(&v_work, &n_work, cam, pose, 0, 4.0);
    const float unit = model.packed_unit_m;
    EXPECT_NEAR(unit, 4.0 / 32767.0, 1e-9);
    ASSERT_EQ(model.packed[0].type(), CV_16SC(6));
    int surfaces = 0;
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x) {
        const int16_t* p = model.packed[0].ptr<int16_t>(y) + 6 * x;
        if (y == 1 && std::count(none.begin(), none.end(), x)) {
          EXPECT_EQ(p[0], ModelPyramid::kPackedNoSurface) << "pixel " << x;
          continue;
        }
        ASSERT_NE(p[0], ModelPyramid::kPackedNoSurface) << "pixel " << x << " of row " << y;
        ++surfaces;
        const cv::Vec3f v = v_in.at<cv::Vec3f>(y, x), n = n_in.at<cv::Vec3f>(y, x);
        for (int a = 0; a < 3; ++a) {
          EXPECT_NEAR(p[a] / ModelPyramid::kPackedNormalScale, n[a], 0.5f / ModelPyramid::kPackedNormalScale + 1e-7f);
          EXPECT_NEAR(centre[a] + p[3 + a] * static_cast<double>(unit), v[a], 0.5 * unit + 1e-6);
        }
      }
    EXPECT_EQ(surfaces, rows * cols - 4);
  });
}

}  // namespace
}  // namespace stm
