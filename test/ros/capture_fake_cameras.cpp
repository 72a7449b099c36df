// The capture nodelet against real Aravis stacks: the left camera is arv-fake-gv-camera (GigE Vision over
// loopback, a separate process this test starts, kills and restarts), the right one Aravis' in-process fake
// (Fake_1); both software-triggered at 20 Hz. Checks: a missing camera is reported with what is available;
// frames arrive at the configured rate, paired with one stamp; pointer sinks in the same manager receive
// the published objects with their pixels in the driver's own buffers (no copy); drop counts and copied
// bytes are in the diagnostics; after the GigE camera is killed and started again the nodelet reconnects
// and resumes.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <map>
#include <string>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Int32MultiArray.h>

#include "wait_for.h"
#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

extern char** environ;

namespace {

using stm::test::waitFor;

class CaptureFakeCameras : public ::testing::Test {
 protected:
  void SetUp() override {
    sub_left_ = nh_.subscribe<sensor_msgs::Image>("stereo/left/image_raw", 20, [this](const sensor_msgs::ImageConstPtr& m) {
      left_stamps_.push_back(m->header.stamp);
      left_wall_.push_back(ros::WallTime::now());
      wrong_data_size_ += m->data.size() != static_cast<size_t>(m->step) * m->height;
    });
    sub_right_ = nh_.subscribe<sensor_msgs::Image>("stereo/right/image_raw", 20, [this](const sensor_msgs::ImageConstPtr& m) {
      right_stamps_.push_back(m->header.stamp);
      wrong_data_size_ += m->data.size() != static_cast<size_t>(m->step) * m->height;
    });
    for (const char* side : {"left", "right"}) {
      const std::string s = side;
      sub_reports_.push_back(nh_.subscribe<std_msgs::Int32MultiArray>(
          "/" + s + "_probe/zero_copy/report", 5, [this, s](const std_msgs::Int32MultiArrayConstPtr& m) { reports_[s] = m->data; }));
    }
    sub_diag_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50,
                                                                [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
      for (const auto& st : m->status) {
        if (st.name.find("capture") == std::string::npos) continue;
        const std::string which = st.name.find("left") != std::string::npos ? "left"
                                  : st.name.find("right") != std::string::npos ? "right" : "pair";
        level_[which] = st.level;
        message_[which] = st.message;
        for (const auto& kv : st.values) diag_[which][kv.key] = kv.value;
      }
    });
  }
  void TearDown() override { stopGv(); }
  void startGv() {
    const char* argv[] = {"arv-fake-gv-camera-0.8", "-i", "127.0.0.1", "-s", "LEFT01", nullptr};
    // Its output goes to a file: a pipe nobody reads would fill and stall the camera.
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/tmp/stm_capture_test_gv.log", O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    const int rc = posix_spawnp(&gv_pid_, argv[0], &actions, nullptr, const_cast<char**>(argv), environ);
    posix_spawn_file_actions_destroy(&actions);
    ASSERT_EQ(rc, 0) << "arv-fake-gv-camera-0.8 (aravis-tools) not found";
  }
  void stopGv() {
    if (gv_pid_ <= 0) return;
    kill(gv_pid_, SIGKILL);
    waitpid(gv_pid_, nullptr, 0);
    gv_pid_ = -1;
  }
  double diagNumber(const std::string& which, const std::string& key) {
    auto it = diag_[which].find(key);
    return it == diag_[which].end() ? -1.0 : std::stod(it->second);
  }

  ros::NodeHandle nh_;
  ros::Subscriber sub_left_, sub_right_, sub_diag_;
  std::vector<ros::Subscriber> sub_reports_;
  std::vector<ros::Time> left_stamps_, right_stamps_;
  int wrong_data_size_ = 0;  // images whose data is not exactly step * height bytes
  std::vector<ros::WallTime> left_wall_;
  std::map<std::string, std::vector<int>> reports_;
  std::map<std::string, std::map<std::string, std::string>> diag_;
  std::map<std::string, int> level_;
  std::map<std::string, std::string> message_;
  pid_t gv_pid_ = -1;
};

TEST_F(CaptureFakeCameras, PairedZeroCopyFramesAndAReconnect) {
  // No GigE camera yet: the left side reports what it asked for and what exists.
  ASSERT_TRUE(waitFor([this] { return level_.count("left") && level_["left"] == diagnostic_msgs::DiagnosticStatus::ERROR; }, 20.0));
  EXPECT_NE(message_["left"].find("Aravis-Fake-LEFT01"), std::string::npos) << message_["left"];
  EXPECT_NE(message_["left"].find("available"), std::string::npos) << message_["left"];
  EXPECT_TRUE(left_stamps_.empty());

  startGv();
  ASSERT_TRUE(waitFor([this] { return left_stamps_.size() >= 60; }, 30.0)) << left_stamps_.size() << " left frames";
  // Rate: 20 Hz configured, measured on the stamps of the last 50 frames.
  const std::size_t n = left_stamps_.size();
  const double span = (left_stamps_[n - 1] - left_stamps_[n - 51]).toSec();
  EXPECT_NEAR(50.0 / span, 20.0, 3.0) << "span " << span << " s";
  EXPECT_EQ(wrong_data_size_, 0) << "data must be step * height bytes, not the whole payload";
  // Paired: every left stamp has a right frame with the same stamp.
  ASSERT_TRUE(waitFor([this] { return right_stamps_.size() >= left_stamps_.size() - 2; }, 5.0));
  int matched = 0;
  for (std::size_t i = 10; i < 50; ++i)
    matched += std::find(right_stamps_.begin(), right_stamps_.end(), left_stamps_[i]) != right_stamps_.end() ? 1 : 0;
  EXPECT_EQ(matched, 40);

  // Zero copy inside the manager: the sinks got the published objects, pixels in the driver's buffers
  // (the sinks can tell only with the audit compiled in: stm::kZeroCopyAudit, scripts/run_tests.sh).
  ASSERT_TRUE(waitFor([this] { return reports_["left"].size() == 3 && reports_["left"][0] >= 20 && reports_["right"].size() == 3 && reports_["right"][0] >= 20; }, 10.0));
  for (const char* side : {"left", "right"}) {
    const auto& r = reports_[side];
    if (!stm::kZeroCopyAudit) break;
    EXPECT_EQ(r[1], r[0]) << side << ": received " << r[0] << ", shared " << r[1];
    EXPECT_EQ(r[2], r[0]) << side << ": received " << r[0] << ", in driver memory " << r[2];
  }
  ASSERT_TRUE(waitFor([this] { return diagNumber("pair", "pairs") >= 50.0; }, 5.0));
  EXPECT_EQ(diagNumber("pair", "bytes copied per frame"), 0.0);
  EXPECT_GE(diagNumber("pair", "dropped left (unpaired)"), 0.0);
  EXPECT_GE(diagNumber("left", "incomplete buffers"), 0.0);
  EXPECT_EQ(level_["left"], diagnostic_msgs::DiagnosticStatus::OK) << message_["left"];

  // The GigE camera dies: the left side goes to error, frames stop.
  stopGv();
  ASSERT_TRUE(waitFor([this] { return level_["left"] == diagnostic_msgs::DiagnosticStatus::ERROR; }, 15.0));
  const std::size_t at_loss = left_stamps_.size();
  // It comes back: the nodelet reconnects and frames resume.
  startGv();
  ASSERT_TRUE(waitFor([&] { return left_stamps_.size() >= at_loss + 40; }, 30.0)) << message_["left"];
  ASSERT_TRUE(waitFor([this] { return diagNumber("left", "reconnects") >= 1.0; }, 5.0));
  EXPECT_EQ(level_["left"], diagnostic_msgs::DiagnosticStatus::OK) << message_["left"];
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "capture_fake_cameras");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
