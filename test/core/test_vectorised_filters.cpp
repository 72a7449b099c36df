// The vectorised filters (Highway kernels and loops written for GCC's vectoriser) against plain one-pixel
// evaluations of their definitions, on random images with missing pixels, at sizes that are no multiple of
// any vector width, so that every image has interior vectors, a scalar tail and borders. Each test runs
// once per instruction set this CPU has (simd_targets.h narrows Highway's dispatch): the code another
// machine's widest one runs is checked here too.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "each_simd_target.h"
#include "stereo_terrain_mapping/core/common/bilateral_filter.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/sad_matcher.h"
#include "stereo_terrain_mapping/core/terrain/cost_map.h"
#include "stereo_terrain_mapping/core/terrain/height_filters.h"
#include "stereo_terrain_mapping/core/terrain/terrain_mapper.h"

namespace stm {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

// Values around `base` (spread `spread`), a share `holes` of them `missing`; a few steps so that the
// range weights and the edge costs see both small and large differences.
cv::Mat randomImage(int rows, int cols, float base, float spread, double holes, float missing, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(-spread, spread);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  cv::Mat m(rows, cols, CV_32FC1);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x)
      m.at<float>(y, x) = u(rng) < holes ? missing : base + value(rng) + (x > cols / 2 ? 10.0f * spread : 0.0f);
  return m;
}

using test::forEachTarget;

bool sameOrBothMissing(float a, float b, float tolerance) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::fabs(a - b) <= tolerance;
}

// The bilateral filter's definition (bilateral_filter.h), one pixel at a time.
float bilateralAt(const cv::Mat& src, float missing, int x, int y, int r, double sigma_space, double sigma_range) {
  auto valid = [&](float v) { return std::isnan(missing) ? !std::isnan(v) : v != missing; };
  const float c = src.at<float>(y, x);
  if (!valid(c)) return missing;
  double sum = 0.0, weight = 0.0;
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx) {
      if (y + dy < 0 || y + dy >= src.rows || x + dx < 0 || x + dx >= src.cols) continue;
      const float v = src.at<float>(y + dy, x + dx);
      if (!valid(v)) continue;
      const double t = std::max(0.0, 1.0 - (v - c) * (v - c) / (9.0 * sigma_range * sigma_range));
      const double w = std::exp(-(dx * dx + dy * dy) / (2.0 * sigma_space * sigma_space)) * t * t;
      sum += w * v;
      weight += w;
    }
  return static_cast<float>(sum / weight);
}

TEST(VectorisedFilters, BilateralMatchesItsDefinitionForDepthAndHeights) {
  forEachTarget([&] {
    struct Case {
      float missing, base, spread, sigma_range;
    };
    // Depth in metres with 0 missing (the fusion's), heights with NaN missing (the terrain's).
    for (const Case& k : {Case{0.0f, 2.0f, 0.01f, 0.01f}, Case{kNaN, 0.1f, 0.004f, 0.01f}}) {
      for (int r : {1, 2, 3}) {
        for (const cv::Size size : {cv::Size(37, 23), cv::Size(67, 19), cv::Size(5, 3)}) {
          const cv::Mat src = randomImage(size.height, size.width, k.base, k.spread, 0.2, k.missing, 7u + r);
          cv::Mat dst;
          bilateralFilterMissing(src, k.missing, r, 1.5, k.sigma_range, &dst);
          int compared = 0;
          for (int y = 0; y < src.rows; ++y)
            for (int x = 0; x < src.cols; ++x) {
              const float want = bilateralAt(src, k.missing, x, y, r, 1.5, k.sigma_range);
              ASSERT_TRUE(sameOrBothMissing(dst.at<float>(y, x), want, 1e-5f * std::max(1.0f, std::fabs(want))))
                  << "pixel (" << x << ", " << y << ") radius " << r << " size " << size << ": " << dst.at<float>(y, x)
                  << " against " << want;
              compared += std::isnan(k.missing) ? !std::isnan(want) : want != k.missing;
            }
          EXPECT_GT(compared, size.area() / 2);  // most pixels had a value: not a comparison of empty images
        }
      }
    }
  });
}

// cost_map.h's edge term, one cell at a time: differences over +-k cells, central, one-sided or none;
// the weighted slope in the robot's axes; the frontier next to an unknown 4-neighbour (the border is none).
float edgeAt(const cv::Mat& h, int x, int y, int k, double res, double heading, const CostMapConfig& c) {
  auto at = [&](int xx, int yy) {
    return xx < 0 || yy < 0 || xx >= h.cols || yy >= h.rows ? kNaN : h.at<float>(yy, xx);
  };
  const float z = h.at<float>(y, x);
  if (std::isnan(z)) return 0.0f;
  auto diff = [&](float prev, float next) {
    if (!std::isnan(prev) && !std::isnan(next)) return 0.5 * (next - prev) / (res * k);
    if (!std::isnan(next)) return (next - z) / (res * k);
    if (!std::isnan(prev)) return (z - prev) / (res * k);
    return 0.0;
  };
  const double gx = diff(at(x - k, y), at(x + k, y)), gy = diff(at(x, y - k), at(x, y + k));
  const double along = gx * std::cos(heading) + gy * std::sin(heading);
  const double across = -gx * std::sin(heading) + gy * std::cos(heading);
  const double slope = std::hypot(c.along_weight * along, c.across_weight * across);
  double e = std::min(100.0, std::max(0.0, (slope - c.free_slope) * 100.0 / (c.max_slope - c.free_slope)));
  auto unknown = [&](int xx, int yy) {
    return xx >= 0 && yy >= 0 && xx < h.cols && yy < h.rows && std::isnan(h.at<float>(yy, xx));
  };
  if (unknown(x - 1, y) || unknown(x + 1, y) || unknown(x, y - 1) || unknown(x, y + 1)) e = std::max(e, c.frontier_cost);
  return static_cast<float>(e);
}

TEST(VectorisedFilters, EdgeCostMatchesItsDefinitionInsideAndAtTheBorders) {
  forEachTarget([&] {
    const double res = 0.005;
    for (const double step_m : {0.005, 0.01, 0.015}) {  // k = 1, 2, 3
      CostMapConfig c;
      c.gradient_step_m = step_m;
      c.along_weight = 1.0;
      c.across_weight = 0.6;
      const int k = static_cast<int>(std::lround(step_m / res));
      for (const cv::Size size : {cv::Size(53, 29), cv::Size(6, 5)}) {
        const cv::Mat h = randomImage(size.height, size.width, 0.0f, 0.01f, 0.15, kNaN, 11u + k);
        for (const double heading : {0.0, 0.7}) {
          cv::Mat edge;
          edgeCost(h, res, heading, c, &edge);
          for (int y = 0; y < h.rows; ++y)
            for (int x = 0; x < h.cols; ++x) {
              const float want = edgeAt(h, x, y, k, res, heading, c);
              ASSERT_NEAR(edge.at<float>(y, x), want, 1e-3f)
                  << "cell (" << x << ", " << y << ") k " << k << " heading " << heading << " size " << size;
            }
          EXPECT_GT(cv::countNonZero(edge > 0.0f), size.area() / 4);  // steps and frontiers: not all zero
        }
      }
    }
  });
}

TEST(VectorisedFilters, RaisingBelowStepsMatchesItsDefinition) {
  forEachTarget([&] {
    const float fraction = 0.5f, min_step = 0.02f;
    // (53 x 70: bands of rows on two threads, each raising from its neighbours' input rows.)
    for (const cv::Size size : {cv::Size(41, 17), cv::Size(3, 2), cv::Size(1, 4), cv::Size(53, 70)}) {
      const cv::Mat in = randomImage(size.height, size.width, 0.0f, 0.03f, 0.2, kNaN, 5u);
      cv::Mat observed = randomImage(size.height, size.width, 0.0f, 0.03f, 0.2, kNaN, 6u), out = in.clone();
      const int raised = raiseCellsBelowSteps(&out, observed, fraction, min_step);
      int want_raised = 0;
      for (int y = 0; y < in.rows; ++y)
        for (int x = 0; x < in.cols; ++x) {
          const float h = in.at<float>(y, x);
          float want = h;
          if (!std::isnan(h) && !std::isnan(observed.at<float>(y, x))) {
            float highest = h;
            const int nb[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
            for (const auto& d : nb) {
              const int xx = x + d[0], yy = y + d[1];
              if (xx < 0 || yy < 0 || xx >= in.cols || yy >= in.rows) continue;
              const float v = in.at<float>(yy, xx);
              if (!std::isnan(v)) highest = std::max(highest, v);
            }
            if (highest - h > min_step) {
              want = h + fraction * (highest - h);
              ++want_raised;
            }
          }
          ASSERT_TRUE(sameOrBothMissing(out.at<float>(y, x), want, 1e-6f)) << "cell (" << x << ", " << y << ") size " << size;
        }
      EXPECT_EQ(raised, want_raised);
      if (size.area() > 100) {
        EXPECT_GT(raised, 0);  // the random steps raise some cells: the test can fail
      }
    }
  });
}

// erodeOcclusionRims's definition (height_filters.h), one cell at a time: known, not surrounded within
// `cells` (a square), an unknown cell within `cells` steps of its ray away from the sensor before the ray
// leaves the grid, and no higher known cell (by step_up) first beyond that gap within `lookahead` steps.
bool rimAt(const cv::Mat& h, float sx, float sy, int cells, int lookahead, float step_up, int x, int y) {
  const float z = h.at<float>(y, x);
  if (std::isnan(z)) return false;
  bool surrounded = true;
  for (int dy = -cells; dy <= cells && surrounded; ++dy)
    for (int dx = -cells; dx <= cells && surrounded; ++dx) {
      const int xx = x + dx, yy = y + dy;
      surrounded = xx < 0 || yy < 0 || xx >= h.cols || yy >= h.rows || !std::isnan(h.at<float>(yy, xx));
    }
  if (surrounded) return false;
  const float ax0 = x + 0.5f - sx, ay0 = y + 0.5f - sy;
  const float norm = std::sqrt(ax0 * ax0 + ay0 * ay0);
  if (norm < 1.0f) return false;
  const float ax = ax0 / norm, ay = ay0 / norm;
  auto at = [&](int k, float* v) {
    const int px = static_cast<int>(std::floor(x + 0.5f + k * ax)), py = static_cast<int>(std::floor(y + 0.5f + k * ay));
    if (px < 0 || py < 0 || px >= h.cols || py >= h.rows) return false;
    *v = h.at<float>(py, px);
    return true;
  };
  float v = 0.0f;
  int gap = 0;
  for (int k = 1; k <= cells && !gap && at(k, &v); ++k)
    if (std::isnan(v)) gap = k;
  if (!gap) return false;
  for (int j = gap + 1; j <= gap + lookahead && at(j, &v); ++j)
    if (!std::isnan(v)) return v <= z + step_up;
  return true;
}

TEST(VectorisedFilters, OcclusionRimsMatchTheirDefinition) {
  forEachTarget([&] {
    std::mt19937 rng(12);
    std::uniform_real_distribution<float> where(-30.0f, 130.0f);
    int total = 0;
    // Sizes no multiple of a vector; sensors on the grid, off it, and on a cell's centre line.
    for (int trial = 0; trial < 12; ++trial) {
      const cv::Size size(trial % 3 == 0 ? 7 : 83 + trial, trial % 4 == 0 ? 5 : 61);
      const cv::Mat in = randomImage(size.height, size.width, 0.0f, 0.03f, 0.05 + 0.03 * (trial % 5), kNaN, 40u + trial);
      const float sx = trial == 5 ? 20.5f : where(rng), sy = trial == 7 ? 30.5f : where(rng);
      const int cells = 1 + trial % 5, lookahead = trial % 11;
      const float step_up = 0.02f;
      cv::Mat out = in.clone(), mask;
      const int removed = erodeOcclusionRims(&out, Eigen::Vector2f(sx, sy), cells, lookahead, step_up, &mask);
      int want_removed = 0;
      for (int y = 0; y < in.rows; ++y)
        for (int x = 0; x < in.cols; ++x) {
          const bool rim = rimAt(in, sx, sy, cells, lookahead, step_up, x, y);
          want_removed += rim;
          ASSERT_TRUE(sameOrBothMissing(out.at<float>(y, x), rim ? kNaN : in.at<float>(y, x), 0.0f))
              << "cell (" << x << ", " << y << ") trial " << trial;
        }
      EXPECT_EQ(removed, want_removed);
      total += removed;
    }
    EXPECT_GT(total, 200);  // rims found, both kept and removed: the test can fail
    // A sensor that is not finite (a broken transform) has no rays: nothing is removed, nothing read
    // outside the grid (7 columns: the scalar tail on every target).
    const float inf = std::numeric_limits<float>::infinity();
    const Eigen::Vector2f broken[3] = {{kNaN, 3.0f}, {inf, 3.0f}, {-inf, inf}};
    for (const Eigen::Vector2f& sensor : broken) {
      for (const int cols : {7, 83}) {
        const cv::Mat in = randomImage(61, cols, 0.0f, 0.03f, 0.2, kNaN, 77u);
        cv::Mat out = in.clone(), mask;
        EXPECT_EQ(erodeOcclusionRims(&out, sensor, 4, 10, 0.02f, &mask), 0) << sensor.transpose();
      }
    }
  });
}

// The terrain's point kernel (terrain_kernels: transform, cell, noise, buckets compressed per band) gives
// the same fused heights on every target, and those heights are the plane's: a cloud of 16-byte points
// (xyz and padding, PCL's layout) on a gentle slope, its count no multiple of a vector.
// The same points in the layouts the bucketing loads as whole vectors (12-byte xyz, PCL's 16 bytes, the
// mapping's 24 with the normal after the xyz) and in one it gathers (20 bytes, normals apart).
struct CloudLayout {
  std::vector<float> data;
  size_t step;         // bytes
  int normal_offset;   // floats from a point's x to its normal; -1: none, -2: a separate array
  std::vector<float> normals;
};

TEST(VectorisedFilters, TerrainBucketingFusesTheSameHeightsOnEveryTarget) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> across(-0.9f, 0.9f), noise(-0.0005f, 0.0005f);
  const int n = 50003;
  auto plane = [](float x, float y) { return 0.1f * x - 0.05f * y; };
  std::vector<CloudLayout> layouts = {{{}, 12, -1, {}}, {{}, 16, -1, {}}, {{}, 24, 3, {}}, {{}, 20, -2, {}}};
  for (CloudLayout& l : layouts) {
    l.data.assign(l.step / sizeof(float) * n, 0.0f);
    if (l.normal_offset == -2) l.normals.assign(l.data.size(), 0.0f);
  }
  for (int i = 0; i < n; ++i) {
    const float x = 0.5f + across(rng), y = across(rng), z = plane(x, y) + noise(rng);
    // A tenth are not finite, and a tenth (too steep) carry a level normal where a layout has normals.
    const bool bad = i % 10 == 3, steep = i % 10 == 7;
    for (CloudLayout& l : layouts) {
      float* p = &l.data[l.step / sizeof(float) * i];
      p[0] = x;
      p[1] = bad ? std::numeric_limits<float>::infinity() : y;
      p[2] = z;
      float* nrm = l.normal_offset >= 0 ? p + l.normal_offset
                                        : (l.normal_offset == -2 ? &l.normals[l.step / sizeof(float) * i] : nullptr);
      if (nrm) {
        nrm[0] = steep ? 1.0f : 0.0f;
        nrm[2] = steep ? 0.0f : 1.0f;
      }
    }
  }
  const Eigen::Isometry3d identity = Eigen::Isometry3d::Identity();
  cv::Mat first[2];  // without normals, with them
  forEachTarget([&] {
    for (const CloudLayout& l : layouts) {
      SCOPED_TRACE(l.step);
      const bool with_normals = l.normal_offset != -1;
      const uint8_t* xyz = reinterpret_cast<const uint8_t*>(l.data.data());
      const uint8_t* normals = l.normal_offset >= 0 ? xyz + l.normal_offset * sizeof(float)
                               : l.normal_offset == -2 ? reinterpret_cast<const uint8_t*>(l.normals.data())
                                                       : nullptr;
      TerrainMapper mapper;
      const TerrainUpdateStats stats =
          mapper.update(xyz, n, l.step, identity, Eigen::Vector3d(0.0, 0.0, 1.0), identity, normals);
      EXPECT_EQ(stats.steep, with_normals ? static_cast<size_t>(n / 10) : 0u);
      const cv::Mat heights = mapper.rawHeights().clone();
      const int known = cv::countNonZero(heights == heights);
      ASSERT_GT(known, 30000);  // most of the 360x360 cells the cloud covers
      double worst_plane = 0.0;
      for (int y = 0; y < heights.rows; ++y)
        for (int x = 0; x < heights.cols; ++x) {
          const float h = heights.at<float>(y, x);
          if (std::isnan(h)) continue;
          const Eigen::Vector2d c =
              mapper.origin() + (Eigen::Vector2d(x, y) + Eigen::Vector2d::Constant(0.5)) * mapper.resolutionM();
          const float want = plane(static_cast<float>(c.x()), static_cast<float>(c.y()));
          worst_plane = std::max(worst_plane, static_cast<double>(std::fabs(h - want)));
        }
      EXPECT_LT(worst_plane, 0.0015);  // the slope within a 5 mm cell (0.35 mm) and the noise
      cv::Mat& reference = first[with_normals];
      if (reference.empty()) {
        reference = heights;
        continue;
      }
      int differ = 0;
      for (int y = 0; y < heights.rows; ++y)
        for (int x = 0; x < heights.cols; ++x)
          differ += !sameOrBothMissing(heights.at<float>(y, x), reference.at<float>(y, x), 1e-5f);
      EXPECT_EQ(differ, 0) << "cells fused differently from the widest target's first layout";
    }
  });
}

// The hole filler's definition (disparity_filters.h), one pixel at a time: the previous frame's value, else
// the median of the nine with invalid ones (and those outside) as +inf, where at least five are valid.
float holeFillAt(const cv::Mat& d, const cv::Mat& previous, int x, int y, bool median) {
  const float c = d.at<float>(y, x);
  if (!std::isnan(c)) return c;
  if (!previous.empty() && !std::isnan(previous.at<float>(y, x))) return previous.at<float>(y, x);
  if (!median) return c;
  std::vector<float> v;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const bool inside = y + dy >= 0 && y + dy < d.rows && x + dx >= 0 && x + dx < d.cols;
      const float value = inside ? d.at<float>(y + dy, x + dx) : kNaN;
      v.push_back(std::isnan(value) ? std::numeric_limits<float>::infinity() : value);
    }
  std::sort(v.begin(), v.end());
  return std::isinf(v[4]) ? c : v[4];
}

TEST(VectorisedFilters, HoleFillerMatchesItsDefinitionAcrossThreadBands) {
  // Sparse and dense holes, a band of holes at the left as the matcher leaves it, the temporal fill on and
  // off, one thread and three (the bands' seams: each band fills from its neighbours' unfilled rows).
  const int threads = cv::getNumThreads();
  int filled = 0;
  forEachTarget([&] {
    for (int trial = 0; trial < 12; ++trial) {
      const int rows = 7 + 9 * trial, cols = 3 + 23 * trial;
      cv::Mat d = randomImage(rows, cols, 40.0f, 5.0f, 0.1 + 0.07 * trial, kNaN, 100 + trial);
      d.colRange(0, std::min(cols, 2 + trial)).setTo(kNaN);
      const cv::Mat previous = trial % 3 == 0 ? cv::Mat() : randomImage(rows, cols, 41.0f, 5.0f, 0.5, kNaN, 7 + trial);
      const bool median = trial % 4 != 1;
      cv::Mat want(rows, cols, CV_32FC1);
      for (int y = 0; y < rows; ++y)
        for (int x = 0; x < cols; ++x) want.at<float>(y, x) = holeFillAt(d, previous, x, y, median);
      for (const int t : {1, 3}) {
        cv::setNumThreads(t);
        cv::Mat got = d.clone();
        fillDisparityHoles(got, previous, !previous.empty(), median);
        int differ = 0;
        for (int y = 0; y < rows; ++y)
          for (int x = 0; x < cols; ++x) {
            differ += !sameOrBothMissing(got.at<float>(y, x), want.at<float>(y, x), 0.0f);
            filled += std::isnan(d.at<float>(y, x)) && !std::isnan(got.at<float>(y, x));
          }
        EXPECT_EQ(differ, 0) << rows << "x" << cols << ", " << t << " threads";
      }
    }
  });
  cv::setNumThreads(threads);
  EXPECT_GT(filled, 10000) << "too few holes filled for the test to mean much";
}

// The SAD matcher's definition (sad_matcher.h), one pixel at a time on prefiltered images: the window's
// sum of |L - R| with replicated borders for each disparity of the range, the largest disparity among the
// lowest costs, none at the range's ends, none that fails the uniqueness ratio, none left of the last
// disparity; the equiangular (V) fit between the costs on either side.
float sadAt(const cv::Mat& l, const cv::Mat& r, const StereoConfig& c, int x, int y) {
  const int d0 = c.min_disparity, nd = c.num_disparities, half = c.window_size / 2;
  if (x < d0 + nd - 1) return kNaN;
  std::vector<int> cost(nd, 0);
  for (int k = 0; k < nd; ++k)
    for (int dy = -half; dy <= half; ++dy)
      for (int dx = -half; dx <= half; ++dx) {
        const int yy = std::clamp(y + dy, 0, l.rows - 1), xx = std::clamp(x + dx, 0, l.cols - 1);
        cost[k] += std::abs(l.at<uint8_t>(yy, xx) - r.at<uint8_t>(yy, std::clamp(xx - d0 - k, 0, l.cols - 1)));
      }
  int best = 0;
  for (int k = 1; k < nd; ++k)
    if (cost[k] <= cost[best]) best = k;
  if (best == 0 || best == nd - 1) return kNaN;
  if (c.uniqueness_ratio > 0)
    for (int k = 0; k < nd; ++k)
      if (std::abs(k - best) > 1 && cost[k] * 100 <= cost[best] * (100 + c.uniqueness_ratio)) return kNaN;
  const float below = static_cast<float>(cost[best - 1]), above = static_cast<float>(cost[best + 1]);
  const float rise = std::max(below, above) - static_cast<float>(cost[best]);
  const float offset = rise > 0.0f ? 0.5f * (above - below) / rise : 0.0f;
  return static_cast<float>(d0 + best) - offset;
}

TEST(VectorisedFilters, SadMatcherMatchesItsDefinition) {
  // Ranges of 1 to 8 vectors on each target, windows of 5 to 11, with and without the uniqueness ratio;
  // edge images (0..62) of a textured scene at a disparity that varies across the image.
  const int threads = cv::getNumThreads();
  forEachTarget([&] {
    int compared = 0;
    for (int trial = 0; trial < 6; ++trial) {
      StereoConfig c;
      c.min_disparity = 3 * trial;
      c.num_disparities = 16 * (1 + trial + (trial > 3 ? trial : 0));
      c.window_size = 5 + 2 * (trial % 4);
      c.uniqueness_ratio = trial % 2 ? 5 : 0;
      const int rows = 23 + 3 * trial, cols = c.min_disparity + c.num_disparities + 37 + 11 * trial;
      std::mt19937 rng(40 + trial);
      cv::Mat l(rows, cols, CV_8UC1), r(rows, cols, CV_8UC1);
      cv::randu(l, 0, 63);
      for (int y = 0; y < rows; ++y)
        for (int x = 0; x < cols; ++x) {
          const int d = c.min_disparity + 1 + (c.num_disparities - 3) * (x + y) / (rows + cols);
          r.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(l.at<uint8_t>(y, std::min(cols - 1, x + d)) +
                                                           static_cast<int>(rng() % 5) - 2);
        }
      cv::min(r, 62, r);
      for (const int t : {1, 2}) {
        cv::setNumThreads(t);
        SadMatcher matcher(c);
        cv::Mat got;
        matcher.compute(l, r, got);
        int differ = 0, found = 0;
        for (int y = 0; y < rows; ++y)
          for (int x = 0; x < cols; ++x) {
            const float want = sadAt(l, r, c, x, y);
            differ += !sameOrBothMissing(got.at<float>(y, x), want, 1e-4f);
            found += !std::isnan(want);
          }
        EXPECT_EQ(differ, 0) << c.num_disparities << " disparities from " << c.min_disparity << ", window "
                             << c.window_size << ", uniqueness " << c.uniqueness_ratio << ", " << t << " threads";
        compared += found;
      }
    }
    EXPECT_GT(compared, 5000);
  });
  cv::setNumThreads(threads);
}

}  // namespace
}  // namespace stm
