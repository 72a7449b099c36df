// The depth pyramid's vectorised steps (fusion_kernels: downsampleDepthRow, downsampleVertexRow,
// countSurfaceRow and packSurfaceRow) against the scalar loops they replace, to the bit (NaN as NaN,
// whatever its sign), on every instruction set this CPU has (each_simd_target.h): missing, negative and NaN
// depths, blocks across the gate, NaN normals, ICP's strides and one the kernels leave to the scalar loop,
// rows with a vector tail; and which pixels ICP's sample grids take (SampleGrid).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "each_simd_target.h"
#include "stereo_terrain_mapping/core/fusion/depth_pyramid.h"

namespace stm {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

// The same float to the bit, or NaN both: which of two NaNs a sum passes on (its sign and payload) is the
// compiler's choice of operand order (a NaN and a negated NaN met in a block under the ASan build's -O2).
::testing::AssertionResult sameFloat(float actual, float expected) {
  if ((std::isnan(actual) && std::isnan(expected)) || bits(actual) == bits(expected))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << actual << " (bits " << bits(actual) << ") against " << expected << " (bits "
                                       << bits(expected) << ")";
}

// downsampleDepth as it was written before its kernel: per 2x2 block, the mean of the pixels not <= 0 and
// within the gate of the first of them. *gated: the pixels the gate left out.
cv::Mat downsampleReference(const cv::Mat& depth, float gate, int* gated) {
  *gated = 0;
  cv::Mat half(depth.rows / 2, depth.cols / 2, CV_32FC1);
  for (int y = 0; y < half.rows; ++y)
    for (int x = 0; x < half.cols; ++x) {
      const float block[4] = {depth.at<float>(2 * y, 2 * x), depth.at<float>(2 * y, 2 * x + 1),
                              depth.at<float>(2 * y + 1, 2 * x), depth.at<float>(2 * y + 1, 2 * x + 1)};
      float ref = 0.0f, sum = 0.0f;
      int n = 0;
      for (float d : block) {
        if (d <= 0.0f) continue;
        if (n == 0) ref = d;
        if (std::fabs(d - ref) > gate) {
          ++*gated;
          continue;
        }
        sum += d;
        ++n;
      }
      half.at<float>(y, x) = n ? sum / n : 0.0f;
    }
  return half;
}

TEST(PyramidKernels, DownsampleMatchesTheScalarBlockMeanToTheBit) {
  // 151 columns: 75 blocks a row, whole vectors on every target and a tail. Depths of 1-3 m with steps of
  // about the gate (0.03 m) inside blocks, missing (0), negative and NaN pixels.
  const float gate = 0.03f;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> depth(1.0f, 3.0f), step(-0.05f, 0.05f), u(0.0f, 1.0f);
  cv::Mat in(8, 151, CV_32FC1);
  for (int y = 0; y < in.rows; ++y)
    for (int x = 0; x < in.cols; ++x) {
      const float r = u(rng);
      // The block's first pixel anywhere in range, the others near it.
      const float d = (x % 2 || y % 2) ? std::fabs(in.at<float>(y & ~1, x & ~1)) + step(rng) : depth(rng);
      in.at<float>(y, x) = r < 0.15f ? 0.0f : r < 0.2f ? -d : r < 0.23f ? kNaN : d;
    }
  int gated = 0;
  const cv::Mat expected = downsampleReference(in, gate, &gated);
  ASSERT_GT(cv::countNonZero(expected > 0.0f), static_cast<int>(expected.total() / 2));
  ASSERT_GT(gated, 10);  // the gate is exercised
  test::forEachTarget([&] {
    cv::Mat out;
    downsampleDepth(in, gate / 3.0, &out);
    ASSERT_EQ(out.size(), expected.size());
    for (int y = 0; y < out.rows; ++y)
      for (int x = 0; x < out.cols; ++x)
        ASSERT_TRUE(sameFloat(out.at<float>(y, x), expected.at<float>(y, x))) << "block " << x << ", " << y;
  });
}

TEST(PyramidKernels, VertexDownsampleMatchesTheScalarBlockMeanToTheBit) {
  // downsampleVertexMap (the model pyramid's coarse levels, vertices and normals alike): per 2x2 block the
  // mean of the vertices with an x, NaN where none. 151 columns (a tail on every target), a quarter missing.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> value(-3.0f, 3.0f), u(0.0f, 1.0f);
  cv::Mat in(6, 151, CV_32FC3);
  for (int y = 0; y < in.rows; ++y)
    for (int x = 0; x < in.cols; ++x)
      in.at<cv::Vec3f>(y, x) = u(rng) < 0.25f ? cv::Vec3f(kNaN, kNaN, kNaN) : cv::Vec3f(value(rng), value(rng), value(rng));
  for (int x = 0; x < 4; ++x)  // a block with none
    in.at<cv::Vec3f>(x / 2, 20 + x % 2) = cv::Vec3f(kNaN, kNaN, kNaN);
  cv::Mat expected(in.rows / 2, in.cols / 2, CV_32FC3);
  for (int y = 0; y < expected.rows; ++y)
    for (int x = 0; x < expected.cols; ++x) {
      cv::Vec3f sum(0, 0, 0);
      int n = 0;
      for (int k = 0; k < 4; ++k) {
        const cv::Vec3f& v = in.at<cv::Vec3f>(2 * y + k / 2, 2 * x + k % 2);
        if (std::isnan(v[0])) continue;
        sum += v;
        ++n;
      }
      expected.at<cv::Vec3f>(y, x) = n ? sum * (1.0f / n) : cv::Vec3f(kNaN, kNaN, kNaN);
    }
  ASSERT_TRUE(std::isnan(expected.at<cv::Vec3f>(0, 10)[0]));
  test::forEachTarget([&] {
    cv::Mat out;
    downsampleVertexMap(in, &out);
    ASSERT_EQ(out.size(), expected.size());
    for (int y = 0; y < out.rows; ++y)
      for (int x = 0; x < out.cols; ++x)
        for (int c = 0; c < 3; ++c)
          ASSERT_TRUE(sameFloat(out.at<cv::Vec3f>(y, x)[c], expected.at<cv::Vec3f>(y, x)[c])) << x << ", " << y;
  });
}

TEST(PyramidKernels, PackedSurfaceHoldsEverySampledPixelWithANormalInOrder) {
  // 75 columns, 9 rows; a third of the normals missing. Strides 1 and 2 run the kernels' vectors (the
  // balanced grid's odd rows from column 1), 3 their scalar loop. Every plane must hold, in row-major order, exactly the sampled pixels with a normal, and
  // nx must be NaN a whole vector past the count.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> value(-2.0f, 2.0f), u(0.0f, 1.0f);
  SurfaceLevel level;
  level.vertices.create(9, 75, CV_32FC3);
  level.normals.create(9, 75, CV_32FC3);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 75; ++x) {
      level.vertices.at<cv::Vec3f>(y, x) = cv::Vec3f(value(rng), value(rng), value(rng));
      level.normals.at<cv::Vec3f>(y, x) =
          u(rng) < 0.33f ? cv::Vec3f(kNaN, kNaN, kNaN) : cv::Vec3f(value(rng), value(rng), value(rng));
    }
  for (int x = 0; x < 75; ++x) level.normals.at<cv::Vec3f>(4, x) = cv::Vec3f(kNaN, kNaN, kNaN);  // an empty row
  for (const SampleGrid grid : {SampleGrid{1, false}, SampleGrid{2, false}, SampleGrid{3, false}, SampleGrid{2, true}}) {
    const int stride = grid.step;
    SCOPED_TRACE(std::to_string(stride) + (grid.balanced ? " balanced" : ""));
    std::vector<cv::Vec3f> v_expected, n_expected;
    for (int r = 0; grid.row(r) < 9; ++r)  // a balanced grid's odd rows one pixel down and right
      for (int x = grid.offset(r); x < 75; x += stride)
        if (!std::isnan(level.normals.at<cv::Vec3f>(grid.row(r), x)[0])) {
          v_expected.push_back(level.vertices.at<cv::Vec3f>(grid.row(r), x));
          n_expected.push_back(level.normals.at<cv::Vec3f>(grid.row(r), x));
        }
    ASSERT_GT(v_expected.size(), 9u);
    test::forEachTarget([&] {
      PackedSurface packed;
      packSurface(level, grid, &packed);
      ASSERT_EQ(packed.count, static_cast<int>(v_expected.size()));
      ASSERT_TRUE(packed.grid == grid);
      for (int i = 0; i < packed.count; ++i)
        for (int c = 0; c < 3; ++c) {
          ASSERT_EQ(bits(packed.plane(c)[i]), bits(v_expected[i][c])) << "point " << i << ", axis " << c;
          ASSERT_EQ(bits(packed.plane(3 + c)[i]), bits(n_expected[i][c])) << "point " << i << ", axis " << c;
        }
      ASSERT_GE(packed.padded, packed.count + 16);
      for (int i = packed.count; i < packed.count + 16; ++i) EXPECT_TRUE(std::isnan(packed.plane(3)[i])) << i;
    });
  }
}

// ICP's sample grid against a model ray cast at half resolution: balanced (FusionConfig::icp_balanced_samples),
// each full-resolution sample must round to a half-resolution model pixel as often on one side of its
// centre as on the other, in x and in y; the plain grid at step 2 rounds every sample the same way, which
// drew a still camera 1.7 mm off over 40 frames of one EuRoC pair (test_euroc_tracking). Vertices hold
// their pixel, so the packed surface says which pixels were taken.
TEST(DepthPyramid, BalancedSampleGridRoundsToTheHalfResolutionModelEvenly) {
  for (const int step : {2, 3, 4})
    for (const bool balanced : {true, false}) {
      const SampleGrid grid{step, balanced};
      SurfaceLevel level;
      level.vertices.create(37, 50, CV_32FC3);
      for (int v = 0; v < level.vertices.rows; ++v)
        for (int u = 0; u < level.vertices.cols; ++u) level.vertices.at<cv::Vec3f>(v, u) = cv::Vec3f(u, v, 1.0f);
      level.normals = cv::Mat(level.vertices.size(), CV_32FC3, cv::Scalar(0.0f, 0.0f, -1.0f));
      PackedSurface packed;
      packSurface(level, grid, &packed);
      const std::string what = "step " + std::to_string(step) + (balanced ? ", balanced" : ", plain");
      double side_u = 0.0, side_v = 0.0;
      // Where the half-resolution pixel a sample rounds to has its centre, in full-resolution pixels.
      auto centre = [](int p) { return 2.0 * std::floor((p + 0.5) / 2.0) + 0.5; };
      for (int i = 0; i < packed.count; ++i) {
        const int u = static_cast<int>(packed.plane(0)[i]), v = static_cast<int>(packed.plane(1)[i]);
        ASSERT_TRUE(grid.samplesRow(v)) << "row " << v << ", " << what;
        ASSERT_EQ((u - grid.offset(v / step)) % step, 0) << u << " " << v << ", " << what;
        side_u += centre(u) > u ? 1.0 : -1.0;
        side_v += centre(v) > v ? 1.0 : -1.0;
      }
      ASSERT_GT(packed.count, 100) << what;
      if (balanced || step % 2 == 1) {
        EXPECT_LT(std::abs(side_u) / packed.count, 0.15) << what;
        EXPECT_LT(std::abs(side_v) / packed.count, 0.15) << what;
      } else {
        EXPECT_EQ(side_u, packed.count) << what << ": every sample even, its model pixel's centre after it";
        EXPECT_EQ(side_v, packed.count) << what;
      }
    }
}

}  // namespace
}  // namespace stm
