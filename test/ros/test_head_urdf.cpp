// The head's URDF against the calibration it is generated from: parsed back with the urdf package (what
// robot_state_publisher and rviz read), every chain from base_link to an optical frame gives CameraHead's
// transform at any pan and tilt; the joints carry the PTU's limits; and urdf/head.urdf, the copy for robots
// that include the head in their own description, is what the generator makes of config/calibration.yaml.
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <urdf/model.h>

#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/head/camera_head.h"
#include "stereo_terrain_mapping/ros/head_urdf.h"

namespace stm {
namespace {

const std::string kCalibration = std::string(STM_SOURCE_DIR) + "/config/calibration.yaml";

Eigen::Isometry3d fromUrdfPose(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  return T;
}

// The link's pose in the root link as robot_state_publisher computes it: each joint's origin, then its motion.
Eigen::Isometry3d linkPose(const urdf::Model& model, const std::string& link, double pan, double tilt) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (urdf::LinkConstSharedPtr l = model.getLink(link); l && l->parent_joint; l = l->getParent()) {
    const urdf::Joint& j = *l->parent_joint;
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (j.type == urdf::Joint::REVOLUTE) {
      const double q = j.name == "ptu_pan" ? pan : tilt;
      motion.linear() = Eigen::AngleAxisd(q, Eigen::Vector3d(j.axis.x, j.axis.y, j.axis.z)).toRotationMatrix();
    }
    T = fromUrdfPose(j.parent_to_joint_origin_transform) * motion * T;
  }
  return T;
}

TEST(HeadUrdf, ItsChainsGiveTheCalibratedHeadAtAnyPanAndTilt) {
  const HeadCalibration calibration = loadCalibrationYaml(kCalibration);
  const CameraHead head(cameraHeadFromCalibration(calibration));
  urdf::Model model;
  ASSERT_TRUE(model.initString(headUrdf(calibration, paperPtuLimits())));
  EXPECT_EQ(model.getRoot()->name, "base_link");
  for (double pan : {-1.2, 0.0, 0.4})
    for (double tilt : {-0.3, 0.0, 0.436, 0.8}) {
      for (bool right : {false, true}) {
        const Eigen::Isometry3d expected =
            right ? head.T_base_right_optical(pan, tilt) : head.T_base_left_optical(pan, tilt);
        const Eigen::Isometry3d got =
            linkPose(model, right ? "camera_right_optical_frame" : "camera_left_optical_frame", pan, tilt);
        EXPECT_LT((got.translation() - expected.translation()).norm(), 1e-12) << "pan " << pan << " tilt " << tilt;
        EXPECT_LT(rotationAngleBetween(got.linear(), expected.linear()), 1e-9) << "pan " << pan << " tilt " << tilt;
      }
    }
}

TEST(HeadUrdf, JointsCarryThePtusLimitsWithTheTiltPositiveDown) {
  const PtuLimits limits = paperPtuLimits();
  urdf::Model model;
  ASSERT_TRUE(model.initString(headUrdf(loadCalibrationYaml(kCalibration), limits)));
  const auto pan = model.getJoint("ptu_pan"), tilt = model.getJoint("ptu_tilt");
  ASSERT_TRUE(pan && tilt);
  EXPECT_NEAR(pan->limits->lower, -159.0 * M_PI / 180.0, 1e-3);
  EXPECT_NEAR(pan->limits->upper, 159.0 * M_PI / 180.0, 1e-3);
  EXPECT_NEAR(tilt->limits->lower, -31.0 * M_PI / 180.0, 1e-3) << "the unit's +31 deg up";
  EXPECT_NEAR(tilt->limits->upper, 47.0 * M_PI / 180.0, 1e-3) << "the unit's -47 deg down";
  EXPECT_NEAR(pan->limits->velocity, limits.pan.maxSpeedRad(), 1e-12);
  EXPECT_EQ(model.getLink("camera_link")->visual != nullptr, true) << "rviz draws the camera bar";
}

TEST(HeadUrdf, ACalibrationThatIsNotOneTreeIsRefused) {
  HeadCalibration c = loadCalibrationYaml(kCalibration);
  c.transforms.push_back({"odom", "camera_link", Eigen::Isometry3d::Identity()});  // camera_link's second parent
  EXPECT_THROW(headUrdf(c, paperPtuLimits()), std::runtime_error);
  c = loadCalibrationYaml(kCalibration);
  c.transforms.push_back({"world", "gps_link", Eigen::Isometry3d::Identity()});  // a second root
  EXPECT_THROW(headUrdf(c, paperPtuLimits()), std::runtime_error);
}

TEST(HeadUrdf, TheCommittedCopyIsTheGeneratorsOutput) {
  std::ifstream in(std::string(STM_SOURCE_DIR) + "/urdf/head.urdf");
  ASSERT_TRUE(in.good());
  std::stringstream committed;
  committed << in.rdbuf();
  EXPECT_EQ(committed.str(), headUrdf(loadCalibrationYaml(kCalibration), paperPtuLimits()))
      << "regenerate: rosrun stereo_terrain_mapping stm_head_urdf --calibration config/calibration.yaml --out urdf/head.urdf";
}

TEST(Rpy, RoundTripsIncludingGimbalLock) {
  for (const Eigen::Vector3d& rpy : {Eigen::Vector3d(0.1, -0.4, 2.9), Eigen::Vector3d(-1.5707963267948966, 0, -1.5707963267948966),
                                    Eigen::Vector3d(0.0, M_PI / 2, 0.3), Eigen::Vector3d(0.0, -M_PI / 2, -0.3)}) {
    const Eigen::Matrix3d R = rotationFromRpy(rpy.x(), rpy.y(), rpy.z());
    const Eigen::Vector3d back = rpyFromRotation(R);
    EXPECT_LT(rotationAngleBetween(R, rotationFromRpy(back.x(), back.y(), back.z())), 1e-9);
  }
}

}  // namespace
}  // namespace stm
