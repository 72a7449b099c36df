// config/calibration.yaml: parsed, complete, and the head it describes looks 55 degrees down from ~1 m.
#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/head/camera_head.h"
#include "stereo_terrain_mapping/ros/calibration_yaml.h"

namespace stm {
namespace {

TEST(CalibrationYaml, ShippedFileDescribesTheDefaultHead) {
  const HeadCalibration c = loadCalibrationYaml(std::string(STM_SOURCE_DIR) + "/config/calibration.yaml");
  ASSERT_EQ(c.transforms.size(), 4u);
  const CameraHead from_file(cameraHeadFromCalibration(c)), defaults;
  const Eigen::Isometry3d a = from_file.T_base_left_optical(0.0, 0.436), b = defaults.T_base_left_optical(0.0, 0.436);
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-9) << "yaml and CameraHeadConfig defaults agree";
  EXPECT_NEAR(from_file.baselineM(), 0.12, 1e-12);
  // Optical frame convention (REP-103): z forward along camera_link x, x right (-y), y down (-z).
  const Eigen::Matrix3d R = c.transforms[2].T_parent_child.linear();
  EXPECT_LT((R.col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LT((R.col(0) + Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_LT((R.col(1) + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(CalibrationYaml, MissingFileAndMissingTransformGiveClearErrors) {
  EXPECT_THROW(loadCalibrationYaml("/nonexistent/calibration.yaml"), std::runtime_error);
  HeadCalibration partial;
  partial.transforms.push_back({"base_link", "ptu_base_link", Eigen::Isometry3d::Identity()});
  try {
    cameraHeadFromCalibration(partial);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ptu_tilt_link -> camera_link"), std::string::npos) << e.what();
  }
}

TEST(CalibrationYaml, WrongTypesInParametersNameTheKeyInsteadOfThrowingXmlRpc) {
  // static_transforms as the parameter server holds it, with a numeric parent: XmlRpcValue's string cast
  // would throw XmlRpcException (not a std::exception) out of every catch.
  XmlRpc::XmlRpcValue list;
  list.setSize(1);
  list[0]["parent"] = 1;
  list[0]["child"] = std::string("ptu_base_link");
  for (const char* key : {"xyz", "rpy"}) {
    list[0][key].setSize(3);
    for (int i = 0; i < 3; ++i) list[0][key][i] = 0.0;
  }
  try {
    staticTransformsFromXmlRpc(list);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("static_transforms[0].parent"), std::string::npos) << e.what();
  }
  list[0]["parent"] = std::string("base_link");
  list[0]["xyz"][1] = std::string("north");
  try {
    staticTransformsFromXmlRpc(list);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("static_transforms[0].xyz"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace stm
