// The calibration's outputs, read back by what reads them in the package: the head calibration yaml through
// loadCalibrationYaml (what static_tf publishes) and the camera_info files through camera_calibration_parsers
// (what camera_info_manager loads); and stm_calibrate end to end on a samples file.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include <camera_calibration_parsers/parse.h>
#include <sensor_msgs/CameraInfo.h>

#include "stereo_terrain_mapping/core/calibration/calibration_scene.h"
#include "stereo_terrain_mapping/core/head/camera_head.h"
#include "stereo_terrain_mapping/ros/calibration_output.h"

namespace stm {
namespace {

std::string tempDir() {
  char tmpl[] = "/tmp/stm_calib_XXXXXX";
  return mkdtemp(tmpl) ? std::string(tmpl) : std::string("/tmp");
}

TEST(CalibrationOutput, HeadYamlAndCameraInfoRoundTrip) {
  const CalibrationScene scene = makeCalibrationScene(CalibrationSceneConfig());
  const StereoSolution sol = solveStereo(scene.samples, CameraModel(), CameraModel(), false, SolverOptions());
  ASSERT_TRUE(sol.ok()) << sol.left.error << sol.right.error;
  HeadCalibration cal = loadCalibrationYaml(std::string(STM_SOURCE_DIR) + "/config/calibration.yaml");
  applyStereoSolution(sol.left.model, sol.right.model, "ptu_tilt_link", &cal);
  const std::string dir = tempDir();
  saveCalibrationYaml(dir + "/calibration.yaml", cal, "test");
  const CameraHead back(cameraHeadFromCalibration(loadCalibrationYaml(dir + "/calibration.yaml")));
  const CameraHead truth;
  // The chain through the written file puts the left camera where it was (within the solve's accuracy).
  const Eigen::Isometry3d a = back.config().T_ptu_tilt_camera * back.config().T_camera_left_optical;
  const Eigen::Isometry3d b = truth.config().T_ptu_tilt_camera * truth.config().T_camera_left_optical;
  EXPECT_LT((a.translation() - b.translation()).norm(), 0.002);
  EXPECT_LT(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle(), 0.2 * M_PI / 180.0);
  EXPECT_NEAR(back.baselineM(), truth.baselineM(), 0.002);
  // The other transforms are kept.
  EXPECT_TRUE(back.config().T_base_ptu_base.isApprox(truth.config().T_base_ptu_base, 1e-9));

  std::string warning;
  saveCameraInfoYamls(dir + "/left.yaml", dir + "/right.yaml", sol.left.model, sol.right.model, 640, 480, &warning);
  EXPECT_TRUE(warning.empty()) << warning;
  sensor_msgs::CameraInfo left, right;
  std::string name;
  ASSERT_TRUE(camera_calibration_parsers::readCalibration(dir + "/left.yaml", name, left));
  ASSERT_TRUE(camera_calibration_parsers::readCalibration(dir + "/right.yaml", name, right));
  EXPECT_EQ(left.width, 640u);
  EXPECT_EQ(left.distortion_model, "plumb_bob");
  ASSERT_EQ(left.D.size(), 5u);
  EXPECT_NEAR(left.K[0], sol.left.model.fx, 1e-6);
  EXPECT_NEAR(left.D[0], sol.left.model.distortion[0], 1e-9);
  // Rectified pair: the right projection carries -f * baseline.
  EXPECT_NEAR(-right.P[3] / right.P[0], truth.baselineM(), 0.003);
  EXPECT_NEAR(left.P[3], 0.0, 1e-9);
  saveSolutionYaml(dir + "/model.yaml", sol, "ptu_tilt_link");
  EXPECT_EQ(::access((dir + "/model.yaml").c_str(), R_OK), 0);
}

TEST(CalibrationOutput, CommandLineToolSolvesASamplesFile) {
  const CalibrationScene scene = makeCalibrationScene(CalibrationSceneConfig());
  const std::string dir = tempDir();
  writeSamplesFile(dir + "/samples.txt", scene.samples);
  const std::string cmd = std::string(STM_CALIBRATE) + " --samples " + dir + "/samples.txt --out " + dir +
                          " --calibration " + STM_SOURCE_DIR + "/config/calibration.yaml > " + dir + "/log.txt 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const CameraHead back(cameraHeadFromCalibration(loadCalibrationYaml(dir + "/calibration.yaml")));
  const CameraHead truth;
  const Eigen::Isometry3d a = back.config().T_ptu_tilt_camera, b = truth.config().T_ptu_tilt_camera;
  EXPECT_LT((a.translation() - b.translation()).norm(), 0.002);
  EXPECT_LT(Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle(), 0.2 * M_PI / 180.0);
  // A degenerate file: the samples of one straight line. The tool fails and says why.
  std::vector<CalibrationSample> line;
  for (int i = 0; i < 60; ++i) {
    CalibrationSample s = scene.samples[0];
    s.p_ref += Eigen::Vector3d(0.005 * i, 0.0, 0.0);
    line.push_back(s);
  }
  writeSamplesFile(dir + "/line.txt", line);
  const std::string bad = std::string(STM_CALIBRATE) + " --samples " + dir + "/line.txt --out " + dir + "/bad > " + dir +
                          "/bad.txt 2>&1";
  EXPECT_NE(std::system(bad.c_str()), 0);
  FILE* f = std::fopen((dir + "/bad.txt").c_str(), "r");
  ASSERT_NE(f, nullptr);
  char buf[4096] = {0};
  const size_t n = std::fread(buf, 1, sizeof(buf) - 1, f);
  std::fclose(f);
  EXPECT_NE(std::string(buf, n).find("line"), std::string::npos) << std::string(buf, n);
}

}  // namespace
}  // namespace stm
