// The terrain core's height map and filters: the rolling grid, per-cell fusion, the paper's hole filler
// and the edge-preserving smoothing, against exact values and the synthetic scene's true heights.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/synthetic/stereo_renderer.h"
#include "stereo_terrain_mapping/core/synthetic/terrain_scene.h"
#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/common/speckle_filter.h"
#include "stereo_terrain_mapping/core/terrain/height_filters.h"
#include "stereo_terrain_mapping/core/terrain/height_map.h"

namespace stm {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

HeightMapConfig smallMap() {
  HeightMapConfig c;
  c.cells_x = 60;
  c.cells_y = 40;
  c.resolution_m = 0.01;
  return c;
}

// A height that identifies the world cell it was written for.
float tag(double x, double y) { return static_cast<float>(std::floor(x * 100.0) * 0.001 + std::floor(y * 100.0) * 1e-6); }

TEST(HeightMap, RollsByIndexOffsetKeepingCellsAtTheirWorldPlaceAndClearingOnlyWhatEnters) {
  HeightMap map(smallMap());
  map.moveTo(Eigen::Vector2d(0.0, 0.0));
  auto fillAll = [&map]() {
    for (int iy = 0; iy < map.cellsY(); ++iy)
      for (int ix = 0; ix < map.cellsX(); ++ix) {
        const double x = map.origin().x() + (ix + 0.5) * map.resolutionM();
        const double y = map.origin().y() + (iy + 0.5) * map.resolutionM();
        map.addPoint(Eigen::Vector3f(x, y, tag(x, y)), 1e-6f);
      }
  };
  fillAll();
  for (const Eigen::Vector2d& step : {Eigen::Vector2d(0.13, 0.0), Eigen::Vector2d(-0.27, 0.05), Eigen::Vector2d(0.0, -0.31),
                                     Eigen::Vector2d(0.41, 0.22)}) {
    const Eigen::Vector2d old_origin = map.origin();
    const Eigen::Vector2d centre = old_origin + Eigen::Vector2d(0.30, 0.20) + step;
    const int cleared = map.moveTo(centre);
    const Eigen::Vector2i shift = ((map.origin() - old_origin) / map.resolutionM()).array().round().cast<int>();
    const int kept_x = map.cellsX() - std::abs(shift.x()), kept_y = map.cellsY() - std::abs(shift.y());
    EXPECT_EQ(cleared, map.cellsX() * map.cellsY() - kept_x * kept_y +
                           std::abs(shift.x()) * std::abs(shift.y()))
        << "each entering column and row cleared once (their overlap counted twice)";
    int kept = 0, unknown = 0;
    for (int iy = 0; iy < map.cellsY(); ++iy)
      for (int ix = 0; ix < map.cellsX(); ++ix) {
        const double x = map.origin().x() + (ix + 0.5) * map.resolutionM();
        const double y = map.origin().y() + (iy + 0.5) * map.resolutionM();
        const bool was_inside = x > old_origin.x() && y > old_origin.y() &&
                                x < old_origin.x() + map.cellsX() * map.resolutionM() &&
                                y < old_origin.y() + map.cellsY() * map.resolutionM();
        if (was_inside) {
          ASSERT_FLOAT_EQ(map.height(ix, iy), tag(x, y)) << ix << " " << iy;
          ++kept;
        } else {
          ASSERT_TRUE(std::isnan(map.height(ix, iy))) << "entering cell " << ix << " " << iy << " holds stale data";
          ++unknown;
        }
      }
    EXPECT_EQ(kept, kept_x * kept_y);
    fillAll();
  }
  // A jump larger than the map forgets everything.
  EXPECT_EQ(map.moveTo(Eigen::Vector2d(50.0, -20.0)), map.cellsX() * map.cellsY());
  EXPECT_TRUE(std::isnan(map.height(10, 10)));
}

TEST(HeightMap, FusesNoisyPointsToTheirMeanAndGatesOutliers) {
  HeightMap map(smallMap());
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  for (int i = 0; i < 400; ++i) map.addPoint(Eigen::Vector3f(0.105f, 0.055f, 0.20f + noise(rng)), 0.004f * 0.004f);
  int ix, iy;
  ASSERT_TRUE(map.cellOf(0.105, 0.055, &ix, &iy));
  EXPECT_NEAR(map.height(ix, iy), 0.20f, 0.001f) << "400 points of 4 mm noise: standard error 0.2 mm";
  EXPECT_EQ(map.count(ix, iy), 400);
  EXPECT_NEAR(std::sqrt(map.variance(ix, iy)), 0.004f / 20.0f, 1e-4f);
  // A point far below (a mixed pixel under an edge) is dropped; one far above restarts the cell.
  map.addPoint(Eigen::Vector3f(0.105f, 0.055f, 0.10f), 0.004f * 0.004f);
  EXPECT_NEAR(map.height(ix, iy), 0.20f, 0.001f);
  // ...also when many come in one frame (a cell straddling an edge sees both sides)...
  for (int i = 0; i < 50; ++i) map.addPoint(Eigen::Vector3f(0.105f, 0.055f, 0.10f), 0.004f * 0.004f);
  EXPECT_NEAR(map.height(ix, iy), 0.20f, 0.001f);
  // ...unless lower points keep coming frame after frame: the max_rejections-th frame restarts the cell.
  for (int f = 1; f < map.config().max_rejections - 1; ++f) {
    map.beginFrame();
    map.addPoint(Eigen::Vector3f(0.105f, 0.055f, 0.10f), 0.004f * 0.004f);
  }
  EXPECT_NEAR(map.height(ix, iy), 0.20f, 0.001f) << "one frame short of max_rejections";
  map.beginFrame();
  map.addPoint(Eigen::Vector3f(0.105f, 0.055f, 0.10f), 0.004f * 0.004f);
  EXPECT_FLOAT_EQ(map.height(ix, iy), 0.10f);
  EXPECT_EQ(map.count(ix, iy), 1);
  for (int i = 0; i < 400; ++i) map.addPoint(Eigen::Vector3f(0.105f, 0.055f, 0.20f + noise(rng)), 0.004f * 0.004f);
  map.addPoint(Eigen::Vector3f(0.105f, 0.055f, 0.35f), 0.004f * 0.004f);
  EXPECT_FLOAT_EQ(map.height(ix, iy), 0.35f);
  EXPECT_EQ(map.count(ix, iy), 1);
  // Outside the grid and not finite: skipped.
  EXPECT_EQ(map.addPoint(Eigen::Vector3f(5.0f, 0.0f, 0.0f), 1e-6f), 0);
  EXPECT_EQ(map.addPoint(Eigen::Vector3f(kNaN, 0.0f, 0.0f), 1e-6f), 0);
}

TEST(HeightMap, GroundTruthDepthOfTheStairsGivesTheTrueHeightsWithinAMillimetre) {
  SceneConfig scene_config;
  scene_config.type = SceneType::kStairs;
  const TerrainScene scene(scene_config);
  RendererConfig rc;
  rc.camera.width = 320;
  rc.camera.height = 240;
  rc.camera.fx = rc.camera.fy = 200.0;
  rc.camera.cx = 159.5;
  rc.camera.cy = 119.5;
  const StereoRenderer renderer(scene, rc);
  // Looking down the stairs' first risers from 0.7 m up, 50 deg below the horizon.
  Eigen::Isometry3d T_map_cam = Eigen::Isometry3d::Identity();
  T_map_cam.linear() = rotationFromRpy(-M_PI / 2 - 50.0 * M_PI / 180.0, 0.0, -M_PI / 2);
  T_map_cam.translation() = Eigen::Vector3d(1.2, 0.0, 0.7);
  const StereoFrame frame = renderer.render(T_map_cam, T_map_cam, 0);
  std::vector<Eigen::Vector3f> points;
  for (int v = 0; v < frame.depth.rows; ++v)
    for (int u = 0; u < frame.depth.cols; ++u) {
      const float z = frame.depth.at<float>(v, u);
      if (std::isfinite(z)) points.push_back((T_map_cam * (rc.camera.ray(u, v) * z)).cast<float>());
    }
  ASSERT_GT(points.size(), 50000u);
  HeightMapConfig hc;  // 5 mm, 2 m x 2 m
  HeightMap map(hc);
  map.moveTo(Eigen::Vector2d(2.0, 0.0));
  EXPECT_GT(map.addPoints(points, T_map_cam.translation().cast<float>()), 20000);
  double sum2 = 0.0;
  int n = 0;
  for (int iy = 0; iy < map.cellsY(); ++iy)
    for (int ix = 0; ix < map.cellsX(); ++ix) {
      if (map.count(ix, iy) == 0) continue;
      const double x = map.origin().x() + (ix + 0.5) * map.resolutionM();
      const double y = map.origin().y() + (iy + 0.5) * map.resolutionM();
      // Cells straddling a riser hold whichever side their points came from: judge the treads.
      const double h = scene.height(x, y);
      if (std::fabs(scene.height(x - 0.01, y) - h) > 0.01 || std::fabs(scene.height(x + 0.01, y) - h) > 0.01) continue;
      if (std::fabs(scene.height(x, y - 0.01) - h) > 0.01 || std::fabs(scene.height(x, y + 0.01) - h) > 0.01) continue;
      sum2 += (map.height(ix, iy) - h) * (map.height(ix, iy) - h);
      ++n;
    }
  ASSERT_GT(n, 10000);
  EXPECT_LT(std::sqrt(sum2 / n), 0.001) << "height RMSE over " << n << " observed cells, m";
}

TEST(HeightFilters, HoleFillingMatchesItsDefinitionOverBandsOfRows) {
  // A 70 x 90 map, half unknown, with a previous map known in a third of its cells: filled in place by
  // bands of rows (two threads), each from the unfilled rows at its seams. Against the rule cell by cell.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  cv::Mat h(70, 90, CV_32FC1), previous(70, 90, CV_32FC1);
  for (int y = 0; y < h.rows; ++y)
    for (int x = 0; x < h.cols; ++x) {
      h.at<float>(y, x) = u(rng) < 0.5f ? kNaN : 0.1f * u(rng);
      previous.at<float>(y, x) = u(rng) < 0.67f ? kNaN : 0.2f + 0.1f * u(rng);
    }
  for (const bool with_previous : {false, true}) {
    cv::Mat want = h.clone();
    int want_filled = 0;
    for (int y = 0; y < h.rows; ++y)
      for (int x = 0; x < h.cols; ++x) {
        if (!std::isnan(h.at<float>(y, x))) continue;
        if (with_previous && !std::isnan(previous.at<float>(y, x))) {
          want.at<float>(y, x) = previous.at<float>(y, x);
          ++want_filled;
          continue;
        }
        std::vector<float> known;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int yy = y + dy, xx = x + dx;
            if (yy >= 0 && xx >= 0 && yy < h.rows && xx < h.cols && !std::isnan(h.at<float>(yy, xx)))
              known.push_back(h.at<float>(yy, xx));
          }
        if (known.size() < 3) continue;
        std::nth_element(known.begin(), known.begin() + known.size() / 2, known.end());
        want.at<float>(y, x) = known[known.size() / 2];
        ++want_filled;
      }
    cv::Mat got = h.clone();
    EXPECT_EQ(fillHeightHoles(&got, with_previous ? previous : cv::Mat(), 3), want_filled);
    ASSERT_GT(want_filled, 1000);
    int differ = 0;
    for (int y = 0; y < h.rows; ++y)
      for (int x = 0; x < h.cols; ++x) {
        const float a = got.at<float>(y, x), b = want.at<float>(y, x);
        differ += !(a == b || (std::isnan(a) && std::isnan(b)));
      }
    EXPECT_EQ(differ, 0) << (with_previous ? "with" : "without") << " the previous map";
  }
}

TEST(HeightFilters, HolesTakeThePreviousValueElseTheMedianOfTheirNeighbours) {
  cv::Mat h(5, 5, CV_32FC1, cv::Scalar(0.1f));
  h.at<float>(1, 1) = 0.5f;
  h.at<float>(2, 2) = kNaN;  // neighbours: seven at 0.1 and one at 0.5 -> median 0.1
  h.at<float>(4, 4) = kNaN;  // has a previous value
  cv::Mat previous(5, 5, CV_32FC1, cv::Scalar(kNaN));
  previous.at<float>(4, 4) = 0.3f;
  EXPECT_EQ(fillHeightHoles(&h, previous, 3), 2);
  EXPECT_FLOAT_EQ(h.at<float>(2, 2), 0.1f);
  EXPECT_FLOAT_EQ(h.at<float>(4, 4), 0.3f);
  // A hole with too few known neighbours stays a hole.
  cv::Mat sparse(3, 3, CV_32FC1, cv::Scalar(kNaN));
  sparse.at<float>(0, 0) = 0.2f;
  EXPECT_EQ(fillHeightHoles(&sparse, cv::Mat(), 3), 0);
  EXPECT_TRUE(std::isnan(sparse.at<float>(1, 1)));
}

TEST(HeightFilters, SmallIsolatedRegionsAreRemovedAsSpecklesLargeOnesStay) {
  cv::Mat h(60, 60, CV_32FC1, cv::Scalar(0.0f));
  h(cv::Rect(10, 10, 3, 3)).setTo(0.10f);  // 9 cells 10 cm up: a stray surface
  h(cv::Rect(30, 30, 10, 10)).setTo(0.10f);  // 100 cells: a stone
  h(cv::Rect(50, 50, 2, 2)).setTo(0.01f);  // 1 cm up: connected to the ground within 3 cm
  SpeckleScratch scratch;
  EXPECT_EQ(removeSpeckles(&h, 49, 0.03f, &scratch), 9);
  EXPECT_TRUE(std::isnan(h.at<float>(11, 11)));
  EXPECT_FLOAT_EQ(h.at<float>(35, 35), 0.10f);
  EXPECT_FLOAT_EQ(h.at<float>(50, 50), 0.01f);
  EXPECT_FLOAT_EQ(h.at<float>(0, 0), 0.0f);
}

// Rows 0-9: ground (0) up to column 9, a gap 10-15 (the riser, its foot and lip left out), a 10 cm
// landing from 16. The riser's points, 3 a cell: in column 11 low (the foot, 2 cm), in 12 and 13 up the
// face, in 14 high (the lip, 9 cm): the split falls between 12 (4 cm) and 13 (7 cm).
void stepWithGap(cv::Mat* h, cv::Mat* riser) {
  *h = cv::Mat(10, 30, CV_32FC1, cv::Scalar(0.0f));
  (*h)(cv::Rect(10, 0, 6, 10)).setTo(kNaN);
  (*h)(cv::Rect(16, 0, 14, 10)).setTo(0.10f);
  *riser = cv::Mat(h->size(), CV_32FC2, cv::Scalar::all(0));
  const float heights[] = {0.02f, 0.04f, 0.07f, 0.09f};
  for (int y = 0; y < 10; ++y)
    for (int k = 0; k < 4; ++k) riser->at<cv::Vec2f>(y, 11 + k) = cv::Vec2f(3 * heights[k], 3.0f);
}

TEST(HeightFilters, StepGapsAreSplitWhereTheRisersPointsClimbPastHalfTheStep) {
  cv::Mat h, riser;
  stepWithGap(&h, &riser);
  // Row 5 has no riser points: an ordinary hole, left to the hole filler. So does every column of the
  // gap (its runs along y are not between two known cells).
  for (int x = 10; x < 16; ++x) riser.at<cv::Vec2f>(5, x) = cv::Vec2f(0, 0);
  cv::Mat gap = h.clone(), scratch;
  EXPECT_EQ(fillStepGaps(&gap, riser, 8, 0.03f, 0.5f, &scratch), 9 * 6);
  const float expected[] = {0.0f, 0.0f, 0.025f, 0.075f, 0.1f, 0.1f};  // columns 10-15: a quarter and three
  for (int y = 0; y < 10; ++y)                                        // quarters either side of the split
    for (int x = 10; x < 16; ++x) {
      if (y == 5) {
        EXPECT_TRUE(std::isnan(gap.at<float>(y, x))) << "no riser seen: not a step gap";
      } else {
        EXPECT_NEAR(gap.at<float>(y, x), expected[x - 10], 1e-6) << "row " << y << ", column " << x;
      }
    }
  // The points' heights decide, not where they are: a riser whose points all lie low (a foot that
  // reaches to column 14) puts the split after them, next to the landing.
  for (int y = 0; y < 10; ++y)
    for (int k = 0; k < 4; ++k) riser.at<cv::Vec2f>(y, 11 + k) = cv::Vec2f(3 * 0.02f, 3.0f);
  gap = h.clone();
  fillStepGaps(&gap, riser, 8, 0.03f, 0.5f, &scratch);
  EXPECT_FLOAT_EQ(gap.at<float>(0, 14), 0.025f);
  EXPECT_FLOAT_EQ(gap.at<float>(0, 15), 0.075f);
  // Not a step gap: wider than max_gap, or two levels closer than min_step.
  gap = h.clone();
  EXPECT_EQ(fillStepGaps(&gap, riser, 5, 0.03f, 0.5f, &scratch), 0);
  cv::Mat low = h.clone();
  low(cv::Rect(16, 0, 14, 10)).setTo(0.02f);
  EXPECT_EQ(fillStepGaps(&low, riser, 8, 0.03f, 0.5f, &scratch), 0);
}

TEST(HeightFilters, WiderStepGapsOnlyAtTheFootOfARiserFacingTheSensorAlongTheRay) {
  // The same step (stepWithGap), its gap 6 cells wide (columns 10-15) and step_gap 5: too wide, unless
  // the riser faces the sensor along the line of sight (StepGapFacing up to 8).
  cv::Mat h, riser, scratch;
  stepWithGap(&h, &riser);
  auto filled = [&](const cv::Mat& heights_in, float sensor_x, float sensor_y, cv::Mat* out) {
    *out = heights_in.clone();
    const StepGapFacing facing{8, sensor_x, sensor_y};
    return fillStepGaps(out, riser, 5, 0.03f, 0.5f, &scratch, &facing);
  };
  cv::Mat gap;
  // The sensor on the ground's side, on the rows' line: the riser faces it. As wide as the narrow limit
  // allows, the split is the same as without the facing rule.
  EXPECT_EQ(filled(h, -20.0f, 5.0f, &gap), 10 * 6);
  EXPECT_NEAR(gap.at<float>(3, 12), 0.025f, 1e-6);
  EXPECT_NEAR(gap.at<float>(3, 13), 0.075f, 1e-6);
  // Up to 45 deg off the ray still faces it (the middle of row 0's run, (13, 0.5), from (-20, 33): 44.6 deg).
  EXPECT_EQ(filled(h, -20.0f, 33.0f, &gap), 10 * 6);
  // Past 45 deg, the rows' runs are across the line of sight: not filled.
  EXPECT_EQ(filled(h, 0.0f, 40.0f, &gap), 0);
  // The sensor beyond the landing: the riser faces away, the gap is the landing's shadow.
  EXPECT_EQ(filled(h, 50.0f, 5.0f, &gap), 0);
  // Without the facing rule the narrow limit holds.
  gap = h.clone();
  EXPECT_EQ(fillStepGaps(&gap, riser, 5, 0.03f, 0.5f, &scratch), 0);
  // The facing limit bounds the run too: 9 cells are more than 8.
  cv::Mat wide = h.clone();
  wide(cv::Rect(16, 0, 3, 10)).setTo(kNaN);
  EXPECT_EQ(filled(wide, -20.0f, 5.0f, &gap), 0);
}

TEST(HeightFilters, TheCellBelowAStepIsRaisedPartOfTheWayUpAndNothingElse) {
  // Ground (0) up to column 9, a 10 cm landing from 10, a 2 cm seam from 20 (below min_step), and a
  // hole at (5, 8) beside a raised cell.
  cv::Mat h(10, 30, CV_32FC1, cv::Scalar(0.0f));
  h(cv::Rect(10, 0, 10, 10)).setTo(0.10f);
  h(cv::Rect(20, 0, 10, 10)).setTo(0.12f);
  h.at<float>(5, 8) = kNaN;
  h.at<float>(0, 0) = kNaN;
  // Row 7 was held from an earlier update (not observed in this one): it is not raised again.
  cv::Mat observed = h.clone();
  observed.row(7).setTo(kNaN);
  EXPECT_EQ(raiseCellsBelowSteps(&h, observed, 0.4f, 0.03f), 9);
  EXPECT_FLOAT_EQ(h.at<float>(7, 9), 0.0f) << "held, not observed: not raised";
  for (int y = 0; y < 10; ++y) {
    if (y != 7) {
      EXPECT_NEAR(h.at<float>(y, 9), 0.04f, 1e-6) << "the cell below the step, 40 % of the way up";
    }
    EXPECT_FLOAT_EQ(h.at<float>(y, 10), 0.10f) << "the landing stays";
    EXPECT_FLOAT_EQ(h.at<float>(y, 19), 0.10f) << "a seam below min_step is not a step";
    if (y != 5) {
      EXPECT_FLOAT_EQ(h.at<float>(y, 8), 0.0f) << "no cascade from the raised cell";
    }
  }
  EXPECT_TRUE(std::isnan(h.at<float>(5, 8)) && std::isnan(h.at<float>(0, 0))) << "unknown cells stay unknown";
  cv::Mat off = h.clone();
  EXPECT_EQ(raiseCellsBelowSteps(&off, observed, 0.0f, 0.03f), 0);
}

TEST(HeightFilters, OcclusionRimsGoButTheFootOfAStepUpStays) {
  // Seen from x < 0 (the sensor left of the grid, row 20): ground up to column 19, a gap (the riser's foot,
  // hidden under its lip) at 20-21, a 12 cm landing 22-39, then the ground behind it, unseen, 40-49.
  cv::Mat h(40, 50, CV_32FC1, cv::Scalar(0.0f));
  h(cv::Rect(20, 0, 2, 40)).setTo(kNaN);
  h(cv::Rect(22, 0, 18, 40)).setTo(0.12f);
  h(cv::Rect(40, 0, 10, 40)).setTo(kNaN);
  cv::Mat mask;
  const int removed = erodeOcclusionRims(&h, Eigen::Vector2f(-30.0f, 20.5f), 2, 10, 0.02f, &mask);
  for (int y = 5; y < 35; ++y) {
    EXPECT_FALSE(std::isnan(h.at<float>(y, 19))) << "ground before a step up stays, row " << y;
    EXPECT_FALSE(std::isnan(h.at<float>(y, 37))) << "the landing away from its far rim stays";
    EXPECT_TRUE(std::isnan(h.at<float>(y, 38)) && std::isnan(h.at<float>(y, 39))) << "the far rim goes";
  }
  EXPECT_GE(removed, 2 * 30);
}

TEST(HeightFilters, SmoothingHalvesNoiseAndKeepsAStairEdgeSharp) {
  cv::Mat h(60, 60, CV_32FC1);
  std::mt19937 rng(9);
  std::normal_distribution<float> noise(0.0f, 0.002f);
  for (int y = 0; y < h.rows; ++y)
    for (int x = 0; x < h.cols; ++x) h.at<float>(y, x) = (x < 30 ? 0.0f : 0.12f) + noise(rng);
  h.at<float>(10, 10) = kNaN;
  cv::Mat s;
  smoothHeights(h, 2, 1.5, 0.01, &s);
  EXPECT_TRUE(std::isnan(s.at<float>(10, 10)));
  auto stddev = [](const cv::Mat& m, int x0, int x1, float mean) {
    double sum2 = 0.0;
    int n = 0;
    for (int y = 15; y < 45; ++y)
      for (int x = x0; x < x1; ++x) sum2 += (m.at<float>(y, x) - mean) * (m.at<float>(y, x) - mean), ++n;
    return std::sqrt(sum2 / n);
  };
  EXPECT_LT(stddev(s, 5, 25, 0.0f), 0.5 * stddev(h, 5, 25, 0.0f));
  // Next to the 12 cm step the cells keep their own side's height (within 1 mm on average).
  double lower = 0.0, upper = 0.0;
  for (int y = 15; y < 45; ++y) lower += s.at<float>(y, 29), upper += s.at<float>(y, 30);
  EXPECT_NEAR(lower / 30.0, 0.0, 0.001);
  EXPECT_NEAR(upper / 30.0, 0.12, 0.001);
}

}  // namespace
}  // namespace stm
