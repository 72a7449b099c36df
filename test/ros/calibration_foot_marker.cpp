// The calibration nodelet end to end: rendered colour stereo images of the green foot marker on its sweep,
// the marker's pose on tf (base_link -> foot_marker; the head's chain from static_tf and the PTU joints at
// their nominal angles from this test), ~start, ~stop, ~solve. Checks the solved camera against the
// renderer's ground truth and the written calibration yaml; and the bad input on the way: mono images, a
// missing marker transform, solving with too few samples.
#include <sys/stat.h>

#include <map>
#include <string>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include "stereo_terrain_mapping/SolveCalibration.h"
#include "stereo_terrain_mapping/core/calibration/calibration_scene.h"
#include "stereo_terrain_mapping/core/head/camera_head.h"
#include "stereo_terrain_mapping/ros/calibration_yaml.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "wait_for.h"

namespace {

using stm::test::waitFor;
constexpr double kDeg = M_PI / 180.0;

class CalibrationFootMarker : public ::testing::Test {
 protected:
  void SetUp() override {
    pub_left_ = nh_.advertise<sensor_msgs::Image>("stereo/left/image_raw", 5);
    pub_right_ = nh_.advertise<sensor_msgs::Image>("stereo/right/image_raw", 5);
    sub_diag_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 20,
                                                                [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
      for (const auto& s : m->status) {
        if (s.name.find("calibration") == std::string::npos) continue;
        level_ = s.level;
        for (const auto& kv : s.values) diag_[kv.key] = kv.value;
        ++diag_msgs_;
      }
    });
    // The PTU at its nominal joints (the scene's), as the PTU nodelet would publish them.
    const stm::CameraHead head;
    const ros::Time t0 = ros::Time::now();
    static_tf_.sendTransform(
        {stm::toTransformStamped(head.T_ptu_base_ptu_pan(0.0), "ptu_base_link", "ptu_pan_link", t0),
         stm::toTransformStamped(head.T_ptu_pan_ptu_tilt(25.0 * kDeg), "ptu_pan_link", "ptu_tilt_link", t0)});
    ASSERT_TRUE(ros::service::waitForService("calibration/solve", 20000));
  }
  double diagNumber(const std::string& key) {
    auto it = diag_.find(key);
    return it == diag_.end() ? -1.0 : std::stod(it->second);
  }
  bool call(const std::string& name) {
    std_srvs::Trigger t;
    return ros::service::call("calibration/" + name, t) && t.response.success;
  }
  // One stereo pair with the marker at the given pixels, and the marker's tf at the same stamp.
  void publishPair(const Eigen::Vector2d& left_px, const Eigen::Vector2d& right_px, const Eigen::Vector3d* marker_base,
                   const std::string& encoding = "bgr8") {
    const ros::Time t = ros::Time::now();
    if (marker_base) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = *marker_base;
      tf_.sendTransform(stm::toTransformStamped(T, "base_link", "foot_marker", t));
    }
    cv::Mat l, r;
    stm::renderMarker(left_px, 8.0, 640, 480, 11, &l);
    stm::renderMarker(right_px, 8.0, 640, 480, 12, &r);
    for (auto [img, pub] : {std::make_pair(&l, &pub_left_), std::make_pair(&r, &pub_right_)}) {
      cv_bridge::CvImage out;
      out.header.stamp = t;
      out.header.frame_id = "camera_left_optical_frame";
      if (encoding == "mono8") {
        cv::cvtColor(*img, out.image, cv::COLOR_BGR2GRAY);
      } else {
        out.image = *img;
      }
      out.encoding = encoding;
      pub->publish(out.toImageMsg());
    }
  }

  ros::NodeHandle nh_;
  ros::Publisher pub_left_, pub_right_;
  ros::Subscriber sub_diag_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  tf2_ros::TransformBroadcaster tf_;
  std::map<std::string, std::string> diag_;
  int diag_msgs_ = 0, level_ = -1;
};

TEST_F(CalibrationFootMarker, SolvesTheHeadFromTheTrackedFoot) {
  stm::CalibrationSceneConfig config;
  config.samples = 500;
  config.pixel_noise = 0.0;  // the tracker's own error is the noise here
  const stm::CalibrationScene scene = stm::makeCalibrationScene(config);
  ASSERT_GT(scene.samples.size(), 450u);

  // Bad input while collecting: mono images are refused with the reason; a pair without the marker's tf
  // is dropped; neither adds a sample.
  ASSERT_TRUE(call("start"));
  ASSERT_TRUE(waitFor([this] { return pub_left_.getNumSubscribers() > 0 && pub_right_.getNumSubscribers() > 0; }, 10.0));
  publishPair(scene.samples[0].uv_left, scene.samples[0].uv_right, &scene.marker_base[0], "mono8");
  ASSERT_TRUE(waitFor([this] { return diagNumber("bad images") >= 1.0; }, 10.0));
  EXPECT_EQ(level_, diagnostic_msgs::DiagnosticStatus::ERROR);
  EXPECT_NE(diag_["last problem"].find("colour"), std::string::npos) << diag_["last problem"];
  publishPair(scene.samples[1].uv_left, scene.samples[1].uv_right, nullptr);
  ASSERT_TRUE(waitFor([this] { return diagNumber("missing tf") >= 1.0; }, 10.0));
  EXPECT_EQ(diagNumber("samples"), 0.0);
  stereo_terrain_mapping::SolveCalibration solve;
  ASSERT_TRUE(ros::service::call("calibration/solve", solve));
  EXPECT_FALSE(solve.response.success);
  EXPECT_NE(solve.response.message.find("too few"), std::string::npos) << solve.response.message;

  // The sweep, at 30 Hz.
  ASSERT_TRUE(call("start"));
  ros::WallRate rate(30.0);
  for (std::size_t i = 0; i < scene.samples.size() && ros::ok(); ++i) {
    publishPair(scene.samples[i].uv_left, scene.samples[i].uv_right, &scene.marker_base[i]);
    ros::spinOnce();
    rate.sleep();
  }
  const double wanted = 0.9 * scene.samples.size();
  ASSERT_TRUE(waitFor([&] { return diagNumber("samples") >= wanted; }, 20.0))
      << diagNumber("samples") << " samples, lost " << diag_["marker lost left"] << "/" << diag_["marker lost right"]
      << ", missing tf " << diag_["missing tf"];
  ASSERT_TRUE(call("stop"));

  solve.request.write_files = true;
  ASSERT_TRUE(ros::service::call("calibration/solve", solve));
  ASSERT_TRUE(solve.response.success) << solve.response.message;
  EXPECT_LT(solve.response.rms_left_px, 0.5);
  EXPECT_LT(solve.response.rms_right_px, 0.5);
  // camera_link in ptu_tilt_link against the renderer's head.
  const stm::CameraHead truth;
  const auto& p = solve.response.camera_link;
  const Eigen::Vector3d t(p.position.x, p.position.y, p.position.z);
  const Eigen::Quaterniond q(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z);
  // The head's camera_link sits midway between the optical centres here (both at +-6 cm).
  EXPECT_LT((t - truth.config().T_ptu_tilt_camera.translation()).norm(), 0.003) << t.transpose();
  EXPECT_LT(Eigen::AngleAxisd(q.toRotationMatrix().transpose() * truth.config().T_ptu_tilt_camera.linear()).angle(),
            0.3 * kDeg);
  // The written head calibration, read as static_tf would read it.
  ASSERT_EQ(solve.response.files.size(), 5u);
  const stm::HeadCalibration written = stm::loadCalibrationYaml(solve.response.files[0]);
  const stm::CameraHeadConfig head = stm::cameraHeadFromCalibration(written);
  EXPECT_LT((head.T_ptu_tilt_camera.translation() - truth.config().T_ptu_tilt_camera.translation()).norm(), 0.003);
  EXPECT_TRUE(head.T_base_ptu_base.isApprox(truth.config().T_base_ptu_base, 1e-9)) << "the rest of the head is kept";
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "calibration_foot_marker");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
