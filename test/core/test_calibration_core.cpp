// Calibration core against ground truth: the solver on the synthetic foot sweep (pose within 2 mm and
// 0.2 deg, reprojection under 0.5 px, within the iteration and time budgets), the degenerate sample sets it
// must refuse, and the marker tracker on rendered images (within 1 px; loss reported when it leaves).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "stereo_terrain_mapping/core/calibration/calibration_scene.h"
#include "stereo_terrain_mapping/core/calibration/marker_tracker.h"

namespace stm {
namespace {

constexpr double kDeg = M_PI / 180.0;

void expectPoseNear(const CameraModel& got, const CameraModel& truth, double tol_m, double tol_rad) {
  const Eigen::Isometry3d a = got.T_ref_camera(), b = truth.T_ref_camera();
  EXPECT_LT((a.translation() - b.translation()).norm(), tol_m)
      << "position error " << 1e3 * (a.translation() - b.translation()).norm() << " mm";
  EXPECT_LT(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle(), tol_rad)
      << "rotation error " << Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() / kDeg << " deg";
}

TEST(CameraModel, VectorRoundTripAndPlumbBob) {
  CameraModel m;
  m.setPose(Eigen::Translation3d(0.1, -0.2, 0.3) * Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  m.distortion[0] = -0.1;
  const CameraModel r = CameraModel::fromVector(m.toVector());
  EXPECT_TRUE(r.T_ref_camera().isApprox(m.T_ref_camera(), 1e-12));
  EXPECT_TRUE(m.isPlumbBob());
  m.distortion[8] = 1e-4;  // thin prism: not plumb_bob
  EXPECT_FALSE(m.isPlumbBob());
}

TEST(CalibrationSolver, DirectLinearTransformRecoversAPinhole) {
  CalibrationSceneConfig c;
  c.pixel_noise = 0.0;
  CalibrationScene scene = makeCalibrationScene(c);
  // Without distortion the DLT alone is exact.
  CameraModel truth = scene.left;
  truth.distortion.fill(0.0);
  std::vector<Eigen::Vector3d> pts;
  std::vector<Eigen::Vector2d> px;
  for (const auto& s : scene.samples) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(truth.project(s.p_ref, &uv));
    pts.push_back(s.p_ref);
    px.push_back(uv);
  }
  CameraModel dlt;
  std::string why;
  ASSERT_TRUE(directLinearTransform(pts, px, &dlt, &why)) << why;
  expectPoseNear(dlt, truth, 1e-6, 1e-6);
  EXPECT_NEAR(dlt.fx, truth.fx, 1e-4);
  EXPECT_NEAR(dlt.y0, truth.y0, 1e-4);
}

// The target: 0.3 px noise, pose within 2 mm and 0.2 deg, RMS under 0.5 px, < 1000 iterations, < 2 s,
// from no initial guess at all (the direct linear transform starts it).
TEST(CalibrationSolver, SyntheticFootSweepFromScratch) {
  const CalibrationScene scene = makeCalibrationScene(CalibrationSceneConfig());
  ASSERT_GT(scene.samples.size(), 700u) << "the sweep must stay in view";
  const StereoSolution sol = solveStereo(scene.samples, CameraModel(), CameraModel(), false, SolverOptions());
  for (const CameraSolution* s : {&sol.left, &sol.right}) {
    ASSERT_TRUE(s->ok) << s->error;
    EXPECT_LT(s->rms_px, 0.5);
    EXPECT_LT(s->iterations, 1000);
    EXPECT_LT(s->seconds, 2.0);
    std::printf("camera: rms %.3f px, %d iterations, %.1f ms, sigma x %.2f mm, yaw %.3f deg, fx %.2f px\n", s->rms_px,
                s->iterations, 1e3 * s->seconds, 1e3 * s->stddev[cam_param::kX], s->stddev[cam_param::kYaw] / kDeg,
                s->stddev[cam_param::kFx]);
  }
  expectPoseNear(sol.left.model, scene.left, 0.002, 0.2 * kDeg);
  expectPoseNear(sol.right.model, scene.right, 0.002, 0.2 * kDeg);
  EXPECT_NEAR(sol.left.model.fx, scene.left.fx, 2.0);
  EXPECT_NEAR(sol.left.model.distortion[0], scene.left.distortion[0], 0.01);
  // The reported uncertainty is honest: the actual error within 4 sigma.
  const double ex = std::abs(sol.left.model.position.x() - scene.left.position.x());
  EXPECT_LT(ex, 4.0 * sol.left.stddev[cam_param::kX] + 1e-5);
}

TEST(CalibrationSolver, HuberLossShrugsOffOutliers) {
  CalibrationScene scene = makeCalibrationScene(CalibrationSceneConfig());
  // One sample in ten mistracked by 10-30 px in a random direction (the tracker locked on something else).
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), size(10.0, 30.0);
  for (std::size_t i = 0; i < scene.samples.size(); i += 10) {
    const double a = angle(rng), r = size(rng);
    scene.samples[i].uv_left += Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
  }
  SolverOptions robust;
  robust.huber_px = 1.0;
  const CameraSolution plain = solveStereo(scene.samples, CameraModel(), CameraModel(), false, SolverOptions()).left;
  const CameraSolution huber = solveStereo(scene.samples, CameraModel(), CameraModel(), false, robust).left;
  ASSERT_TRUE(huber.ok) << huber.error;
  expectPoseNear(huber.model, scene.left, 0.004, 0.3 * kDeg);
  const double plain_err = (plain.model.position - scene.left.position).norm();
  const double huber_err = (huber.model.position - scene.left.position).norm();
  EXPECT_LT(huber_err, 0.5 * plain_err);
}

TEST(CalibrationSolver, DegenerateSampleSetsAreRefusedWithTheReason) {
  const CalibrationScene scene = makeCalibrationScene(CalibrationSceneConfig());
  const CameraModel truth = scene.left;
  auto project = [&](const std::vector<Eigen::Vector3d>& pts) {
    std::vector<Eigen::Vector2d> px;
    for (const auto& p : pts) {
      Eigen::Vector2d uv;
      truth.project(p, &uv);
      px.push_back(uv);
    }
    return px;
  };
  const Eigen::Isometry3d T_ref_base = scene.T_base_ref.inverse();
  // Too few.
  std::vector<Eigen::Vector3d> few(scene.samples.size() > 10 ? 10 : 0);
  for (std::size_t i = 0; i < few.size(); ++i) few[i] = scene.samples[i].p_ref;
  CameraSolution s = solveCamera(few, project(few), CameraModel(), false, SolverOptions());
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.error.find("too few"), std::string::npos) << s.error;
  // On a line (the foot moved straight ahead only).
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 100; ++i) line.push_back(T_ref_base * Eigen::Vector3d(0.8 + 0.003 * i, 0.0, -0.35));
  s = solveCamera(line, project(line), truth, true, SolverOptions());
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.error.find("line"), std::string::npos) << s.error;
  // On a plane (the foot slid over flat ground) with intrinsics free.
  std::vector<Eigen::Vector3d> plane;
  for (int i = 0; i < 100; ++i)
    plane.push_back(T_ref_base * Eigen::Vector3d(0.8 + 0.03 * (i % 10), -0.15 + 0.03 * (i / 10), -0.5));
  s = solveCamera(plane, project(plane), truth, true, SolverOptions());
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.error.find("plane"), std::string::npos) << s.error;
  // ... which is fine for the pose alone, with the intrinsics given.
  CameraModel guess = truth;
  guess.position += Eigen::Vector3d(0.02, -0.01, 0.015);
  guess.rpy += Eigen::Vector3d(0.02, -0.01, 0.03);
  SolverOptions pose_only;
  pose_only.free = SolverOptions::poseOnly();
  s = solveCamera(plane, project(plane), guess, true, pose_only);
  ASSERT_TRUE(s.ok) << s.error;
  expectPoseNear(s.model, truth, 1e-5, 1e-5);
  // A volume, but too small in the image for the lens centre and higher-order terms freed on top.
  std::vector<Eigen::Vector3d> blob;
  for (int i = 0; i < 200; ++i) {
    const double a = 0.1 * i;
    blob.push_back(T_ref_base * Eigen::Vector3d(0.95 + 0.02 * std::sin(3 * a), 0.02 * std::sin(5 * a), -0.35 + 0.02 * std::sin(7 * a)));
  }
  SolverOptions everything;
  everything.free.fill(true);
  s = solveCamera(blob, project(blob), truth, true, everything);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.error.find("do not constrain"), std::string::npos) << s.error;
}

TEST(CalibrationSolver, SamplesFileRoundTripAndErrors) {
  const CalibrationScene scene = makeCalibrationScene(CalibrationSceneConfig());
  const std::string path = ::testing::TempDir() + "/stm_samples.txt";
  writeSamplesFile(path, scene.samples);
  const auto back = readSamplesFile(path);
  ASSERT_EQ(back.size(), scene.samples.size());
  EXPECT_NEAR(back[7].uv_left.x(), scene.samples[7].uv_left.x(), 1e-6);
  EXPECT_NEAR(back[7].p_ref.z(), scene.samples[7].p_ref.z(), 1e-9);
  {
    FILE* f = std::fopen(path.c_str(), "w");
    std::fputs("# header\n1 2 3 4 5 6 7\n1 2 3 4 5 6\n", f);
    std::fclose(f);
  }
  try {
    readSamplesFile(path);
    ADD_FAILURE() << "a short line must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
  }
}

TEST(MarkerTracker, FollowsTheMarkerWithinAPixelAndReportsLoss) {
  MarkerTracker tracker;
  cv::Mat img;
  double worst = 0.0;
  int frames = 0;
  for (int k = 0; k < 80; ++k) {  // a swing across the image, up to 9 px per frame
    const Eigen::Vector2d c(100.0 + 5.3 * k, 300.0 - 120.0 * std::sin(0.06 * k) + 0.37 * k);
    renderMarker(c, 9.0 + 0.05 * k, 640, 480, 3, &img);
    const MarkerObservation o = tracker.track(img);
    ASSERT_TRUE(o.found) << "frame " << k;
    worst = std::max(worst, (o.centre - c).norm());
    ++frames;
    EXPECT_GT(o.confidence, 0.5);
  }
  EXPECT_LT(worst, 1.0);
  RecordProperty("worst_error_px", std::to_string(worst));
  std::printf("tracker: worst error %.3f px over %d frames\n", worst, frames);
  // The marker leaves the view: lost within a frame of its last pixel going.
  int lost_at = -1;
  for (int k = 0; k < 10; ++k) {
    const Eigen::Vector2d c(640.0 + 4.0 * k, 200.0);
    renderMarker(c, 9.0, 640, 480, 3, &img);
    if (!tracker.track(img).found) {
      lost_at = k;
      break;
    }
  }
  EXPECT_GE(lost_at, 0) << "never reported lost";
  EXPECT_LE(lost_at, 3);
  EXPECT_FALSE(tracker.tracking());
  // And found again when it comes back, by the whole-image search.
  renderMarker({320.0, 240.0}, 9.0, 640, 480, 3, &img);
  const MarkerObservation back = tracker.track(img);
  EXPECT_TRUE(back.found);
  EXPECT_TRUE(back.reacquired);
  EXPECT_LT((back.centre - Eigen::Vector2d(320.0, 240.0)).norm(), 1.0);
  EXPECT_THROW(tracker.track(cv::Mat(10, 10, CV_8U)), std::invalid_argument);
}

}  // namespace
}  // namespace stm
