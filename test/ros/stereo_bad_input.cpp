// Bad input to the stereo nodelet: each case gets no output for that frame and a counter in diagnostics,
// and the nodelet keeps working for the good frame that follows.
#include <functional>
#include <map>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>

#include "wait_for.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace {

class StereoBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    pub_li_ = nh_.advertise<sensor_msgs::Image>("stereo/left/image_raw", 5);
    pub_ri_ = nh_.advertise<sensor_msgs::Image>("stereo/right/image_raw", 5);
    pub_lc_ = nh_.advertise<sensor_msgs::CameraInfo>("stereo/left/camera_info", 5);
    pub_rc_ = nh_.advertise<sensor_msgs::CameraInfo>("stereo/right/camera_info", 5);
    sub_depth_ = nh_.subscribe<sensor_msgs::Image>("stereo/depth", 5, [this](const sensor_msgs::ImageConstPtr& m) {
      last_depth_stamp_ = m->header.stamp;
      ++depth_count_;
    });
    sub_diag_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 20,
                                                                [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
      for (const auto& s : m->status)
        if (s.name.find("stereo") != std::string::npos)
          for (const auto& kv : s.values) counters_[kv.key] = kv.value;
    });
    ASSERT_TRUE(waitFor([this] {
      return pub_li_.getNumSubscribers() > 0 && pub_ri_.getNumSubscribers() > 0 && pub_lc_.getNumSubscribers() > 0 &&
             pub_rc_.getNumSubscribers() > 0 && sub_depth_.getNumPublishers() > 0;
    })) << "the stereo nodelet and this test never connected";
    cv::Mat texture(240, 320 + 40, CV_8UC1);
    cv::RNG rng(7);
    rng.fill(texture, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.0);
    left_ = texture(cv::Rect(30, 0, 320, 240)).clone();  // right(x) = left(x + 30): disparity 30 px
    right_ = texture(cv::Rect(0, 0, 320, 240)).clone();
    camera_.left.width = 320;
    camera_.left.height = 240;
    camera_.left.fx = camera_.left.fy = 200.0;
    camera_.left.cx = 159.5;
    camera_.left.cy = 119.5;
    camera_.baseline_m = 0.12;
  }

  bool waitFor(const std::function<bool()>& done, double timeout_s = 15.0) { return stm::test::waitFor(done, timeout_s); }

  int counter(const std::string& key) { return counters_.count(key) ? std::stoi(counters_[key]) : 0; }

  void publish(const sensor_msgs::ImagePtr& l, const sensor_msgs::ImagePtr& r, sensor_msgs::CameraInfo lc,
               sensor_msgs::CameraInfo rc, const ros::Time& t_right) {
    lc.header.stamp = l->header.stamp;
    rc.header.stamp = t_right;
    r->header.stamp = t_right;
    pub_lc_.publish(lc);
    pub_rc_.publish(rc);
    pub_li_.publish(l);
    pub_ri_.publish(r);
  }

  ros::Time next() { return stamp_ = stamp_ + ros::Duration(0.05); }

  sensor_msgs::ImagePtr image(const cv::Mat& m, const std::string& enc, const ros::Time& t) {
    return stm::toImageMsg(m, enc, "camera_left_optical_frame", t);
  }

  // A good pair: depth must come out for exactly this stamp.
  void expectGoodPairWorks(const char* when) {
    const ros::Time t = next();
    publish(image(left_, "mono8", t), image(right_, "mono8", t), info(false), info(true), t);
    EXPECT_TRUE(waitFor([&] { return last_depth_stamp_ == t; })) << "no depth for a good pair " << when;
  }

  sensor_msgs::CameraInfo info(bool right) { return stm::toCameraInfo(camera_, right, "camera_left_optical_frame", ros::Time()); }

  // A bad pair: its diagnostics counter must rise and no depth may carry its stamp.
  void expectDropped(const std::string& key, const sensor_msgs::ImagePtr& l, const sensor_msgs::ImagePtr& r,
                     const sensor_msgs::CameraInfo& lc, const sensor_msgs::CameraInfo& rc) {
    const int before = counter(key);
    publish(l, r, lc, rc, l->header.stamp);
    EXPECT_TRUE(waitFor([&] { return counter(key) > before; })) << "diagnostics never counted '" << key << "'";
    EXPECT_NE(last_depth_stamp_, l->header.stamp) << "a dropped frame produced depth (" << key << ")";
  }

  ros::NodeHandle nh_;
  ros::Publisher pub_li_, pub_ri_, pub_lc_, pub_rc_;
  ros::Subscriber sub_depth_, sub_diag_;
  std::map<std::string, std::string> counters_;
  ros::Time last_depth_stamp_, stamp_{100.0};
  int depth_count_ = 0;
  cv::Mat left_, right_;
  stm::StereoCamera camera_;
};

TEST_F(StereoBadInput, EachFaultIsReportedDroppedAndSurvived) {
  expectGoodPairWorks("at start");

  ros::Time t = next();
  cv::Mat small;
  cv::resize(right_, small, cv::Size(160, 120));
  expectDropped("dropped: size mismatch", image(left_, "mono8", t), image(small, "mono8", t), info(false), info(true));

  // Sizes that wrap in 32 bits: 240 rows of 2^28 bytes make 15 x 2^32, which cv_bridge's 32-bit check
  // takes for the empty payload; a view would then read far past it.
  t = next();
  auto wrapped = [&] {
    sensor_msgs::ImagePtr m = image(left_, "mono8", t);
    m->step = 268435456u;
    m->data.clear();
    return m;
  };
  expectDropped("dropped: size mismatch", wrapped(), wrapped(), info(false), info(true));

  t = next();
  cv::Mat l16, r16;
  left_.convertTo(l16, CV_16UC1, 256);
  right_.convertTo(r16, CV_16UC1, 256);
  expectDropped("dropped: encoding", image(l16, "mono16", t), image(r16, "mono16", t), info(false), info(true));

  t = next();
  sensor_msgs::CameraInfo zero = info(false);
  std::fill(zero.K.begin(), zero.K.end(), 0.0);
  std::fill(zero.P.begin(), zero.P.end(), 0.0);
  expectDropped("dropped: camera_info", image(left_, "mono8", t), image(right_, "mono8", t), zero, info(true));

  // Pairs that never synchronise (right stamped 10 ms later): reported after the 2 s check.
  const int before = counter("sync failures");
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(15.0);
  while (ros::ok() && counter("sync failures") == before && ros::WallTime::now() < until) {
    t = next();
    publish(image(left_, "mono8", t), image(right_, "mono8", t), info(false), info(true), t + ros::Duration(0.01));
    waitFor([] { return false; }, 0.1);  // pace the stream at 10 Hz while waiting for the counter
  }
  EXPECT_GT(counter("sync failures"), before);

  // Colour is converted, not refused.
  t = next();
  cv::Mat lc, rc;
  cv::cvtColor(left_, lc, cv::COLOR_GRAY2BGR);
  cv::cvtColor(right_, rc, cv::COLOR_GRAY2BGR);
  publish(image(lc, "bgr8", t), image(rc, "bgr8", t), info(false), info(true), t);
  EXPECT_TRUE(waitFor([&] { return last_depth_stamp_ == t; })) << "bgr8 pair produced no depth";

  expectGoodPairWorks("after all faults");
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "stereo_bad_input");
  return RUN_ALL_TESTS();
}
