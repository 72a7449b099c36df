// The cost map, foothold selection, Eq. 3 and the terrain mapper's handling of its input, against values
// derived by hand.
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/terrain/cost_map.h"
#include "stereo_terrain_mapping/core/terrain/foothold_selection.h"
#include "stereo_terrain_mapping/core/terrain/terrain_mapper.h"

namespace stm {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();
const double kRes = 0.005;

// 200 x 120 cells, 0 for x < 100 cells, `rise` beyond: a riser across x.
cv::Mat stepMap(float rise) {
  cv::Mat h(120, 200, CV_32FC1, cv::Scalar(0.0f));
  h(cv::Rect(100, 0, 100, 120)).setTo(rise);
  return h;
}

CostMapConfig edgesOnly() {
  CostMapConfig c;
  c.height_weight = 0.0;
  return c;
}

TEST(CostMap, AStepCostsTheMostWithinAFootsRadiusAndFallsOffBeyond) {
  const CostMapConfig c = edgesOnly();
  CostMapBuffers b;
  cv::Mat cost;
  computeCostMap(stepMap(0.12f), kRes, 0.0, 0.0, c, &b, &cost);
  const int radius = static_cast<int>(std::lround(c.foot_radius_m / kRes));  // 6 cells
  const int sigma = static_cast<int>(std::lround(c.falloff_sigma_m / kRes)); // 4 cells
  // The differences span +-k cells, so the cells within k - 1 of the riser (cells 99 | 100) see it.
  const int k = static_cast<int>(std::lround(c.gradient_step_m / kRes));  // 2 cells
  for (int x = 100 - k - radius; x < 100 + k + radius; ++x) EXPECT_GE(cost.at<float>(60, x), 99.0f) << x;
  EXPECT_LT(cost.at<float>(60, 100 + k + radius), 99.0f) << "the fall-off starts beyond the foot's radius";
  // Beyond the radius the cost decays with distance: Gaussian tail of the dilated band.
  for (int d = radius + 1; d < 40; ++d) EXPECT_LE(cost.at<float>(60, 100 + d), cost.at<float>(60, 100 + d - 1) + 1e-4f);
  EXPECT_LT(cost.at<float>(60, 100 + k + radius + 2 * sigma), 5.0f);
  EXPECT_LT(cost.at<float>(60, 99 - k - radius - 2 * sigma), 5.0f);
  EXPECT_LT(cost.at<float>(60, 20), 1e-3f);
  EXPECT_LT(cost.at<float>(60, 180), 1e-3f);
}

TEST(CostMap, SlopesBelowTheFreeSlopeCostNothingAndTheEdgeCostIsLinearAbove) {
  const CostMapConfig c = edgesOnly();
  for (const double slope : {0.2, 0.675, 1.5}) {
    cv::Mat h(40, 40, CV_32FC1);
    for (int y = 0; y < h.rows; ++y)
      for (int x = 0; x < h.cols; ++x) h.at<float>(y, x) = static_cast<float>(slope * x * kRes);
    cv::Mat edge;
    edgeCost(h, kRes, 0.0, c, &edge);
    const double expected = slope < c.free_slope ? 0.0 : std::min(100.0, 100.0 * (slope - c.free_slope) / (c.max_slope - c.free_slope));
    EXPECT_NEAR(edge.at<float>(20, 20), expected, 0.01) << "slope " << slope;
  }
}

TEST(CostMap, TheGradientsDirectionIsWeightedAgainstTheHeading) {
  CostMapConfig c = edgesOnly();
  c.across_weight = 0.0;
  cv::Mat edge;
  // The riser across x: along the heading when the robot faces +x, across it when it faces +y.
  edgeCost(stepMap(0.12f), kRes, 0.0, c, &edge);
  EXPECT_FLOAT_EQ(edge.at<float>(60, 100), 100.0f);
  edgeCost(stepMap(0.12f), kRes, M_PI / 2, c, &edge);
  EXPECT_NEAR(edge.at<float>(60, 100), 0.0f, 1e-3f);
  // At 45 degrees the along component is the gradient times cos 45.
  cv::Mat ramp(40, 40, CV_32FC1);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x) ramp.at<float>(y, x) = static_cast<float>(1.0 * x * kRes);
  edgeCost(ramp, kRes, M_PI / 4, c, &edge);
  EXPECT_NEAR(edge.at<float>(20, 20), 100.0 * (std::sqrt(0.5) - c.free_slope) / (c.max_slope - c.free_slope), 0.01);
}

TEST(CostMap, HeightAboveTheGroundIsCostedLinearlyAndUnknownCellsAndTheirFrontierTheMost) {
  CostMapConfig c;
  cv::Mat h(60, 60, CV_32FC1, cv::Scalar(0.25f));
  h.at<float>(30, 30) = kNaN;
  CostMapBuffers b;
  cv::Mat cost;
  computeCostMap(h, kRes, 0.0, 0.0, c, &b, &cost);
  EXPECT_NEAR(cost.at<float>(5, 5), c.height_weight * 0.25, 1e-3) << "linear in |h - ground|";
  EXPECT_FLOAT_EQ(cost.at<float>(30, 30), 100.0f);
  EXPECT_FLOAT_EQ(cost.at<float>(30, 34), 100.0f) << "within a foot's radius of an unknown cell";
  c.frontier_cost = 0.0;
  computeCostMap(h, kRes, 0.0, 0.0, c, &b, &cost);
  EXPECT_NEAR(cost.at<float>(30, 34), c.height_weight * 0.25, 1e-3);
  EXPECT_FLOAT_EQ(cost.at<float>(30, 30), 100.0f);
  computeCostMap(h, kRes, 0.0, 0.25, c, &b, &cost);
  EXPECT_NEAR(cost.at<float>(5, 5), 0.0, 1e-4) << "standing on that level: no height cost";
}

TEST(CostMap, TheOccupancyGridMarksUnknownCellsMinusOneAndRoundsAndClampsTheRest) {
  cv::Mat h(2, 3, CV_32FC1, cv::Scalar(0.0f)), cost(2, 3, CV_32FC1, cv::Scalar(0.0f));
  h.at<float>(0, 1) = kNaN;
  cost.at<float>(0, 1) = 100.0f;  // the planner's unknown cost: still -1 in the grid
  cost.at<float>(0, 2) = 42.4f;
  cost.at<float>(1, 0) = 250.0f;
  cost.at<float>(1, 1) = -3.0f;
  cost.at<float>(1, 2) = 99.6f;
  std::vector<int8_t> grid;
  occupancyFromCost(cost, h, &grid);
  EXPECT_EQ(grid, (std::vector<int8_t>{0, -1, 42, 100, 0, 100}));
}

// A flat, known map 2 m x 2 m around a robot standing at the origin, 0.55 m above the ground at 0.
struct FlatWorld {
  cv::Mat heights = cv::Mat(400, 400, CV_32FC1, cv::Scalar(0.0f));
  cv::Mat cost = cv::Mat(400, 400, CV_32FC1, cv::Scalar(0.0f));
  Eigen::Vector2d origin{-1.0, -1.0};
  Eigen::Isometry3d T_grid_base = Eigen::Isometry3d::Identity();
  FlatWorld() { T_grid_base.translation() = Eigen::Vector3d(0.0, 0.0, 0.55); }
  cv::Point cell(const Eigen::Vector2d& p) const {
    return cv::Point(static_cast<int>(std::floor((p.x() - origin.x()) / kRes)), static_cast<int>(std::floor((p.y() - origin.y()) / kRes)));
  }
};

TEST(Footholds, OnFlatGroundEachLegStepsOntoItsNominalFoothold) {
  FlatWorld w;
  const LegConfig legs;
  const auto f = selectFootholds(w.heights, w.cost, w.origin, kRes, w.T_grid_base, 0.1, legs);
  for (int leg = 0; leg < 4; ++leg) {
    ASSERT_TRUE(f[leg].found) << legName(leg);
    EXPECT_NEAR(f[leg].nominal.x(), legs.hips_base[leg].x() + 0.1, 1e-9);
    EXPECT_LT((f[leg].position.head<2>() - f[leg].nominal).norm(), kRes) << legName(leg);
    EXPECT_FLOAT_EQ(f[leg].position.z(), 0.0);
  }
  // Turned by 90 degrees, the step goes along +y.
  w.T_grid_base.linear() = rotationFromRpy(0.0, 0.0, M_PI / 2);
  const auto g = selectFootholds(w.heights, w.cost, w.origin, kRes, w.T_grid_base, 0.1, legs);
  EXPECT_NEAR(g[0].nominal.x(), -legs.hips_base[0].y(), 1e-9);
  EXPECT_NEAR(g[0].nominal.y(), legs.hips_base[0].x() + 0.1, 1e-9);
}

TEST(Footholds, AvoidCostlyCellsAndNeverPickUnknownOrUnreachableOnes) {
  FlatWorld w;
  const LegConfig legs;
  const Eigen::Vector2d lf(legs.hips_base[0].x() + 0.1, legs.hips_base[0].y());
  cv::circle(w.cost, w.cell(lf), 10, cv::Scalar(100.0f), -1);  // 5 cm of edge cost around LF's nominal
  const Eigen::Vector2d rf(legs.hips_base[1].x() + 0.1, legs.hips_base[1].y());
  cv::circle(w.heights, w.cell(rf), 60, cv::Scalar(-0.5f), -1);  // a pit: 1.05 m below the hip, out of reach
  const Eigen::Vector2d lh(legs.hips_base[2].x() + 0.1, legs.hips_base[2].y());
  cv::circle(w.heights, w.cell(lh), 60, cv::Scalar(kNaN), -1);  // never seen
  const auto f = selectFootholds(w.heights, w.cost, w.origin, kRes, w.T_grid_base, 0.1, legs);
  ASSERT_TRUE(f[0].found);
  EXPECT_LT(f[0].cost, 1.0);
  EXPECT_GT((f[0].position.head<2>() - lf).norm(), 0.045) << "outside the costly disc";
  EXPECT_LT((f[0].position.head<2>() - lf).norm(), 0.06) << "the nearest cheap cell";
  EXPECT_FALSE(f[1].found) << "a pit deeper than the leg's extension";
  EXPECT_FALSE(f[2].found) << "only unknown cells near LH's nominal foothold";
  EXPECT_TRUE(f[3].found);
  // A step up within the retraction: 0.3 m high ground under RH is reachable (leg 0.25 + ... from the hip).
  cv::circle(w.heights, w.cell(Eigen::Vector2d(legs.hips_base[3].x() + 0.1, legs.hips_base[3].y())), 60,
             cv::Scalar(0.25f), -1);
  const auto g = selectFootholds(w.heights, w.cost, w.origin, kRes, w.T_grid_base, 0.1, legs);
  ASSERT_TRUE(g[3].found) << "0.30 m below the hip: within the 0.20 m retraction";
  cv::circle(w.heights, w.cell(Eigen::Vector2d(legs.hips_base[3].x() + 0.1, legs.hips_base[3].y())), 60,
             cv::Scalar(0.40f), -1);
  const auto h = selectFootholds(w.heights, w.cost, w.origin, kRes, w.T_grid_base, 0.1, legs);
  EXPECT_FALSE(h[3].found) << "0.15 m below the hip: shorter than the leg can retract";
}

TEST(Eq3, MovesTheInitialCameraFrameIntoTheCurrentRobotFrame) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto randomPose = [&]() {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = rotationFromRpy(u(rng), u(rng), 3 * u(rng));
    T.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
    return T;
  };
  for (int i = 0; i < 20; ++i) {
    const Eigen::Isometry3d T_map_base0 = randomPose(), T_map_base = randomPose();
    const Eigen::Isometry3d C0 = randomPose(), C_now = randomPose();  // camera in the robot frame (PTU moved)
    const Eigen::Isometry3d P = (T_map_base0 * C0).inverse() * (T_map_base * C_now);  // the mapping's estimate
    const Eigen::Vector3d X_i(u(rng), u(rng), 2.0 + u(rng));
    const Eigen::Vector3d expected = T_map_base.inverse() * (T_map_base0 * C0 * X_i);
    EXPECT_LT((robotFromInitialCamera(C_now, P) * X_i - expected).norm(), 1e-9);
    // The paper's form with a fixed head: P expressed in the robot frame, X_f = P_r^-1 C X_i.
    const Eigen::Isometry3d Pf = (T_map_base0 * C0).inverse() * (T_map_base * C0);
    const Eigen::Isometry3d P_robot = C0 * Pf * C0.inverse();
    EXPECT_LT(((P_robot.inverse() * C0) * X_i - robotFromInitialCamera(C0, Pf) * X_i).norm(), 1e-9);
  }
}

// Points of a flat patch at height z over [x0, x1) x [y0, y1), one per 2.5 mm square (at its centre, so
// four per 5 mm cell and none on a cell border).
std::vector<Eigen::Vector3f> patch(double x0, double x1, double y0, double y1, float z) {
  std::vector<Eigen::Vector3f> p;
  const int nx = static_cast<int>(std::lround((x1 - x0) / 0.0025)), ny = static_cast<int>(std::lround((y1 - y0) / 0.0025));
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) p.emplace_back(x0 + (i + 0.5) * 0.0025, y0 + (j + 0.5) * 0.0025, z);
  return p;
}

TerrainUpdateStats feed(TerrainMapper* m, const std::vector<Eigen::Vector3f>& p, const Eigen::Isometry3d& T_grid_base) {
  return m->update(reinterpret_cast<const uint8_t*>(p.data()), p.size(), sizeof(Eigen::Vector3f), Eigen::Isometry3d::Identity(),
                   Eigen::Vector3d(0.0, 0.0, 1.0), T_grid_base);
}

Eigen::Isometry3d standingAt(double x, double y) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, 0.55);
  return T;
}

TEST(TerrainMapper, SkipsNonFinitePointsAndCopesWithAnEmptyCloud) {
  TerrainMapper m;
  std::vector<Eigen::Vector3f> p = patch(0.0, 0.5, -0.2, 0.2, 0.0f);
  const size_t good = p.size();
  p.emplace_back(kNaN, 0.1f, 0.0f);
  p.emplace_back(0.1f, std::numeric_limits<float>::infinity(), 0.0f);
  p.emplace_back(0.1f, 0.1f, kNaN);
  const TerrainUpdateStats s = feed(&m, p, standingAt(0.0, 0.0));
  EXPECT_EQ(s.points_in, good + 3);
  EXPECT_EQ(s.fused, good);
  for (int y = 0; y < m.heights().rows; ++y)
    for (int x = 0; x < m.heights().cols; ++x) {
      const float h = m.heights().at<float>(y, x);
      ASSERT_TRUE(std::isnan(h) || std::fabs(h) < 1e-6f);
    }
  TerrainMapper empty;
  const TerrainUpdateStats e = feed(&empty, {}, standingAt(0.0, 0.0));
  EXPECT_EQ(e.fused, 0u);
  EXPECT_EQ(cv::countNonZero(empty.cost() == 100.0f), empty.cost().rows * empty.cost().cols) << "all unknown";
  for (const Foothold& f : empty.footholds(0.1)) EXPECT_FALSE(f.found);
}

TEST(TerrainMapper, ANewGateAndNoiseModelReachTheMapWithoutClearingIt) {
  TerrainMapper m;
  feed(&m, patch(0.0, 0.5, -0.2, 0.2, 0.0f), standingAt(0.0, 0.0));
  int ix, iy;
  ASSERT_TRUE(m.map().cellOf(0.3, 0.0, &ix, &iy));
  ASSERT_NEAR(m.map().height(ix, iy), 0.0f, 1e-6f);
  // 3 cm above a cell that fused four points (2.5 mm apart): the default model gives about 3 mm a point at
  // this range, so the 4-sigma gate is about 13 mm and the cell would restart at 3 cm; the 20-sigma gate
  // (about 65 mm) averages the new points in instead.
  TerrainConfig c = m.config();
  c.map.gate_sigmas = 20.0;
  c.map.max_rejections = 7;
  EXPECT_FALSE(m.setConfig(c)) << "same geometry: the map is kept";
  EXPECT_EQ(m.map().config().gate_sigmas, 20.0);
  EXPECT_EQ(m.map().config().max_rejections, 7);
  ASSERT_NEAR(m.map().height(ix, iy), 0.0f, 1e-6f) << "the cells are kept";
  feed(&m, patch(0.29, 0.31, -0.01, 0.01, 0.03f), standingAt(0.0, 0.0));
  const float h = m.map().height(ix, iy);
  EXPECT_GT(h, 0.003f);
  EXPECT_LT(h, 0.027f) << "fused with the earlier height, not restarted at the new one";
}

TEST(TerrainMapper, DecimatesAHugeCloudToItsPointBudget) {
  TerrainConfig c;
  c.max_points = 200000;
  TerrainMapper m(c);
  const std::vector<Eigen::Vector3f> p = patch(-0.4, 1.4, -0.9, 0.9, 0.05f);  // 518k points
  const TerrainUpdateStats s = feed(&m, p, standingAt(0.0, 0.0));
  EXPECT_GE(s.decimation, 3);
  EXPECT_LE(s.points_used, c.max_points + 1);
  EXPECT_GT(s.points_used, c.max_points * 8 / 10);
  EXPECT_EQ(s.fused, s.points_used) << "all of the used points are finite and inside the grid";
  int ix, iy;
  ASSERT_TRUE(m.map().cellOf(0.5, 0.0, &ix, &iy));
  EXPECT_NEAR(m.heights().at<float>(iy, ix), 0.05f, 1e-5f);
}

TEST(TerrainMapper, StridedPointsWithNormalsInARotatedFrameLandWhereTheyShould) {
  // PointCloud2's usual layout (x y z pad, normal_x normal_y normal_z pad: 32 bytes a point), in a frame
  // turned 30 deg about z and lifted 0.4 m, a count that is no multiple of any vector width (the vector
  // kernel's tail), and every kind of point it must drop: not finite, off the grid, too steep.
  struct Point {
    float x, y, z, pad0, nx, ny, nz, pad1;
  };
  Eigen::Isometry3d T_grid_points = Eigen::Isometry3d::Identity();
  T_grid_points.linear() = Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_grid_points.translation() = Eigen::Vector3d(0.0, 0.0, 0.4);
  const Eigen::Isometry3d T_points_grid = T_grid_points.inverse();
  TerrainConfig config;
  config.hole_min_neighbours = 8;  // no median fill, so only fused cells are known
  config.speckle_max_size = 0;
  config.rim_erosion_cells = 0;
  config.smooth_radius_cells = 0;
  TerrainMapper m(config);
  std::vector<Point> cloud;
  std::vector<Eigen::Vector3d> expected;  // grid points that must be fused, one per cell
  size_t steep = 0, dropped = 0;
  for (int i = 0; i < 1003; ++i) {
    // Cell centres on a 5 mm grid ahead of the robot: (0.3 + 0.01 (i % 40), -0.2 + 0.01 (i / 40)).
    const Eigen::Vector3d g(0.3025 + 0.01 * (i % 40), -0.1975 + 0.01 * (i / 40), 0.001 * (i % 17));
    const Eigen::Vector3d q = T_points_grid * g;
    Eigen::Vector3d n = T_points_grid.linear() * Eigen::Vector3d(0.0, 0.0, i % 2 ? 1.0 : -1.0);  // either way up
    Point p{static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()), 0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    if (i % 11 == 3) {
      n = T_points_grid.linear() * Eigen::Vector3d(1.0, 0.0, 0.2).normalized();  // a riser: too steep
      ++steep;
    } else if (i % 13 == 5) {
      p.y = std::numeric_limits<float>::quiet_NaN();
      ++dropped;
    } else if (i % 17 == 7) {
      p.x += 5.0f;  // far off the grid
      ++dropped;
    } else {
      expected.push_back(g);
    }
    p.nx = static_cast<float>(n.x());
    p.ny = static_cast<float>(n.y());
    p.nz = static_cast<float>(n.z());
    cloud.push_back(p);
  }
  const uint8_t* bytes = reinterpret_cast<const uint8_t*>(cloud.data());
  const TerrainUpdateStats s = m.update(bytes, cloud.size(), sizeof(Point), T_grid_points, Eigen::Vector3d(0.0, 0.0, 1.0),
                                        standingAt(0.0, 0.0), bytes + offsetof(Point, nx));
  EXPECT_EQ(s.steep, steep);
  EXPECT_EQ(s.fused, expected.size());
  EXPECT_EQ(s.fused + s.steep + dropped, cloud.size());
  int ix, iy;
  for (const Eigen::Vector3d& g : expected) {
    ASSERT_TRUE(m.map().cellOf(g.x(), g.y(), &ix, &iy));
    ASSERT_NEAR(m.rawHeights().at<float>(iy, ix), g.z(), 1e-5) << g.transpose();
  }
  EXPECT_EQ(cv::countNonZero(m.rawHeights() == m.rawHeights()), static_cast<int>(expected.size()));
}

// A 10 cm step up at x = 0.6025 m (the middle of a cell) as a ray cast of the fused model shows it: an
// organised cloud, one row per 2.5 mm in y, each row the profile sampled every 2.5 mm along its length:
// ground, a concave fillet (1 cm radius) into the riser, the riser, a convex lip (1 cm radius), the top.
struct ProfileSample {
  Eigen::Vector3f p, n;
};
std::vector<ProfileSample> roundedStepProfile(double x0, double rise, double r) {
  std::vector<ProfileSample> out;
  const double ds = 0.0025;
  auto add = [&](double x, double z, double nx, double nz) {
    out.push_back({Eigen::Vector3f(x, 0, z), Eigen::Vector3f(nx, 0, nz).normalized()});
  };
  for (double x = 0.45; x < x0 - r; x += ds) add(x, 0, 0, 1);
  for (double t = -M_PI / 2; t < 0; t += ds / r) add(x0 - r + r * std::cos(t), r + r * std::sin(t), -std::cos(t), -std::sin(t));
  for (double z = r; z < rise - r; z += ds) add(x0, z, -1, 0);
  for (double t = M_PI; t > M_PI / 2; t -= ds / r) add(x0 + r + r * std::cos(t), rise - r + r * std::sin(t), std::cos(t), std::sin(t));
  for (double x = x0 + r; x < 0.75; x += ds) add(x, rise, 0, 1);
  return out;
}

TEST(TerrainMapper, AnOrganisedCloudLeavesOutARisersLipAndFootAndTheStepGoesBackWhereTheRiserStands) {
  const double x0 = 0.6025, rise = 0.10;
  const std::vector<ProfileSample> profile = roundedStepProfile(x0, rise, 0.01);
  const int width = static_cast<int>(profile.size()), rows = 81;
  std::vector<Eigen::Vector3f> xyz, normals;
  for (int v = 0; v < rows; ++v)
    for (const ProfileSample& s : profile) {
      xyz.emplace_back(s.p.x(), -0.1f + 0.0025f * v, s.p.z());
      normals.push_back(s.n);
    }
  // One stray steep normal on the landing (noise in the model's normals): a lone pixel, not a riser.
  const int stray = 40 * width + width - 8;
  normals[stray] = Eigen::Vector3f(1, 0, 0);
  size_t steep_per_row = 0;  // samples steeper than max_normal_tilt (35 deg)
  for (const ProfileSample& s : profile) steep_per_row += std::fabs(s.n.z()) < std::cos(35.0 * M_PI / 180.0);
  auto run = [&](int lip_margin, TerrainUpdateStats* stats) {
    TerrainConfig config;
    config.lip_margin_px = lip_margin;
    config.rim_erosion_cells = 0;  // the cloud's far end is not what this test is about
    TerrainMapper m(config);
    *stats = m.update(reinterpret_cast<const uint8_t*>(xyz.data()), xyz.size(), sizeof(Eigen::Vector3f),
                      Eigen::Isometry3d::Identity(), Eigen::Vector3d(0.0, 0.0, 1.0), standingAt(0.0, 0.0),
                      reinterpret_cast<const uint8_t*>(normals.data()), width);
    return m;
  };
  TerrainUpdateStats with, without;
  const TerrainMapper m = run(3, &with);
  run(0, &without);
  // Left out: the steep samples and three more on either side of each row's riser, and the stray
  // sample alone (by its normal; the opening does not take it for a riser, so its neighbours stay).
  EXPECT_EQ(without.steep, rows * steep_per_row + 1);
  EXPECT_EQ(with.steep, rows * (steep_per_row + 6) + 1);
  // The step in the map: every cell more than a cell from the riser at its level within a millimetre,
  // the gap filled, and the height crossing half the step within 5 mm of the riser, on every row.
  int ix, iy;
  const double res = m.resolutionM();
  for (int v = 4; v < rows - 4; v += 4) {
    ASSERT_TRUE(m.map().cellOf(0.5, -0.1 + 0.0025 * v, &ix, &iy));
    const float* row = m.heights().ptr<float>(iy);
    double crossing = -1.0;
    for (int x = ix; x < ix + 40; ++x) {
      const double cx = m.origin().x() + (x + 0.5) * res;
      ASSERT_FALSE(std::isnan(row[x])) << "row " << v << ", x " << cx;
      if (std::fabs(cx - x0) > 1.5 * res) {
        EXPECT_NEAR(row[x], cx < x0 ? 0.0 : rise, 1e-3) << "row " << v << ", x " << cx;
      }
      if (crossing < 0 && row[x + 1] >= rise / 2 && row[x] < rise / 2)
        crossing = cx + res * (rise / 2 - row[x]) / (row[x + 1] - row[x]);
    }
    EXPECT_NEAR(crossing, x0, 0.005) << "row " << v;
  }
}

TEST(TerrainMapper, FilledCellsRollWithTheMapAndKeepTheirWorldPlace) {
  TerrainMapper m;
  std::vector<Eigen::Vector3f> p = patch(0.2, 0.6, -0.2, 0.2, 0.10f);
  // Leave out the points of one cell: the median fills it, and later frames take it from the previous map.
  const Eigen::Vector2f hole(0.4025f, 0.0025f);
  std::vector<Eigen::Vector3f> q;
  for (const auto& v : p)
    if (std::fabs(v.x() - hole.x()) > 0.0025f || std::fabs(v.y() - hole.y()) > 0.0025f)
      q.push_back(v);
  feed(&m, q, standingAt(0.0, 0.0));
  int ix, iy;
  ASSERT_TRUE(m.map().cellOf(hole.x(), hole.y(), &ix, &iy));
  EXPECT_TRUE(std::isnan(m.rawHeights().at<float>(iy, ix)));
  EXPECT_NEAR(m.heights().at<float>(iy, ix), 0.10f, 1e-5f);
  // The robot walks 7 cells forward and 3 sideways; an empty cloud: the filled cell is still there, from
  // the previous map rolled with the grid.
  feed(&m, {}, standingAt(0.035, 0.015));
  ASSERT_TRUE(m.map().cellOf(hole.x(), hole.y(), &ix, &iy));
  EXPECT_TRUE(std::isnan(m.rawHeights().at<float>(iy, ix)));
  EXPECT_NEAR(m.heights().at<float>(iy, ix), 0.10f, 1e-5f);
}

}  // namespace
}  // namespace stm
