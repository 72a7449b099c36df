// The capture nodelet's acquisition follows its subscribers (lazy), and a Bayer camera is published as
// bgr8 when debayering is on, counted as copied bytes; both cameras are Aravis' in-process fakes.
#include <map>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "wait_for.h"

namespace {

using stm::test::waitFor;

TEST(CaptureLazyBayer, AcquiresOnlyWhileSubscribedAndDebayers) {
  ros::NodeHandle nh;
  std::map<std::string, std::map<std::string, std::string>> diag;
  auto sub_diag = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    for (const auto& st : m->status) {
      if (st.name.find("capture") == std::string::npos) continue;
      const std::string which = st.name.find("left") != std::string::npos ? "left" : st.name.find("right") != std::string::npos ? "right" : "pair";
      for (const auto& kv : st.values) diag[which][kv.key] = kv.value;
    }
  });
  auto number = [&](const std::string& which, const std::string& key) {
    auto it = diag[which].find(key);
    return it == diag[which].end() ? -1.0 : std::stod(it->second);
  };
  // Nobody subscribes yet: idle, nothing acquired.
  ASSERT_TRUE(waitFor([&] { return diag["left"]["state"] == "idle: no subscribers"; }, 20.0)) << diag["left"]["state"];
  EXPECT_LE(number("left", "frames"), 0.0);

  int frames = 0;
  std::string encoding;
  {
    auto sub = nh.subscribe<sensor_msgs::Image>("stereo/left/image_raw", 5, [&](const sensor_msgs::ImageConstPtr& m) {
      ++frames;
      encoding = m->encoding;
      EXPECT_EQ(m->step, m->width * 3);
      EXPECT_EQ(m->data.size(), static_cast<std::size_t>(m->step) * m->height);
    });
    ASSERT_TRUE(waitFor([&] { return frames >= 10; }, 20.0));
    EXPECT_EQ(encoding, "bgr8");
    ASSERT_TRUE(waitFor([&] { return number("pair", "bytes copied per frame") > 0.0; }, 5.0));
    EXPECT_NEAR(number("pair", "bytes copied per frame"), 640.0 * 480.0 * 3.0, 1.0);
  }
  // The subscriber left: acquisition stops.
  ASSERT_TRUE(waitFor([&] { return diag["left"]["state"] == "idle: no subscribers"; }, 10.0)) << diag["left"]["state"];
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "capture_lazy_bayer");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
