// A seeded fuzz of every nodelet's inputs in one manager (stereo, mapping, terrain, PTU, calibration): random
// and adversarial images, camera_infos, depth frames, IMU samples, clouds and PTU commands (sizes that wrap
// in 32 bits, unknown encodings, short steps and payloads, NaN/inf/zero intrinsics and quaternions, field
// layouts that do not fit, stamps that jump back and far ahead). Then: the manager lives (every stage still
// reports on /diagnostics), and a good synthetic bag played afterwards still gives height maps.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <boost/make_shared.hpp>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/JointState.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_srvs/Trigger.h>

#include "wait_for.h"

namespace {

using stm::test::waitFor;

class Fuzzer {
 public:
  explicit Fuzzer(unsigned seed) : rng_(seed) {}

  int uniform(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool chance(double p) { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < p; }
  template <class T>
  const T& pick(const std::vector<T>& v) { return v[static_cast<size_t>(uniform(0, static_cast<int>(v.size()) - 1))]; }

  // A number that breaks arithmetic more often than not.
  double badNumber() {
    static const std::vector<double> v = {0.0, -1.0, 1e-300, 1e300, -1e300, std::numeric_limits<double>::quiet_NaN(),
                                          std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                                          400.0, 319.5, 1e6};
    return pick(v);
  }
  // Dimensions: mostly plausible, sometimes zero, one or huge.
  uint32_t dimension() {
    static const std::vector<uint32_t> v = {0, 1, 2, 7, 160, 320, 321, 640, 65535, 65536, 1u << 20, 0xFFFFFFFFu};
    return chance(0.5) ? static_cast<uint32_t>(uniform(1, 400)) : pick(v);
  }
  ros::Time stamp() {
    // Mostly increasing, sometimes repeated, back, zero or far ahead.
    const int k = uniform(0, 9);
    if (k < 5) t_ += 0.02;
    else if (k == 5) t_ -= uniform(1, 100);
    else if (k == 6) return ros::Time(uniform(0, 2) * 1e9 + 1.0);
    else if (k == 7) return ros::Time(0, 1);
    if (t_ < 1.0) t_ = 1.0;
    return ros::Time(t_);
  }
  std::string frame() { return pick(std::vector<std::string>{"camera_left_optical_frame", "", "map", "no_such_frame", "base_link"}); }

  sensor_msgs::ImagePtr image() {
    static const std::vector<std::string> encodings = {"mono8", "bgr8", "rgb8", "rgba8", "32FC1", "16UC1", "mono16",
                                                       "bayer_rggb8", "64FC1", "8UC3", "", "garbage", "yuv422"};
    auto m = boost::make_shared<sensor_msgs::Image>();
    m->header.stamp = stamp();
    m->header.frame_id = frame();
    m->width = dimension();
    m->height = dimension();
    m->encoding = pick(encodings);
    m->is_bigendian = chance(0.1);
    const uint64_t row = static_cast<uint64_t>(m->width) * 4;
    const int step_kind = uniform(0, 4);
    m->step = step_kind == 0 ? 0 : step_kind == 1 ? 268435456u : step_kind == 2 ? static_cast<uint32_t>(row / 3)
                                                                                  : static_cast<uint32_t>(std::min<uint64_t>(row, 0xFFFFFFFFu));
    // The payload: what the sizes say (when small), or a random length.
    const uint64_t claimed = static_cast<uint64_t>(m->height) * m->step;
    const size_t bytes = (chance(0.6) && claimed <= (4u << 20)) ? static_cast<size_t>(claimed) : static_cast<size_t>(uniform(0, 4096));
    m->data.resize(bytes);
    for (auto& b : m->data) b = static_cast<uint8_t>(uniform(0, 255));
    return m;
  }

  sensor_msgs::CameraInfo cameraInfo(bool right) {
    sensor_msgs::CameraInfo c;
    c.header.stamp = stamp();
    c.header.frame_id = frame();
    c.width = chance(0.5) ? 320 : dimension();
    c.height = chance(0.5) ? 240 : dimension();
    c.distortion_model = pick(std::vector<std::string>{"plumb_bob", "rational_polynomial", "equidistant", "", "nonsense"});
    c.D.resize(static_cast<size_t>(uniform(0, 14)));
    for (auto& d : c.D) d = chance(0.7) ? 0.01 * uniform(-10, 10) : badNumber();
    const double f = chance(0.7) ? 262.5 : badNumber();
    c.K = {f, 0, 159.5, 0, f, 119.5, 0, 0, 1};
    c.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    c.P = {f, 0, 159.5, right ? -f * 0.12 : 0.0, 0, f, 119.5, 0, 0, 0, 1, 0};
    for (int i = 0; i < 3; ++i)
      if (chance(0.2)) c.K[static_cast<size_t>(uniform(0, 8))] = badNumber();
    for (int i = 0; i < 3; ++i)
      if (chance(0.2)) c.P[static_cast<size_t>(uniform(0, 11))] = badNumber();
    if (chance(0.1)) c.R[static_cast<size_t>(uniform(0, 8))] = badNumber();
    return c;
  }

  sensor_msgs::Imu imu() {
    sensor_msgs::Imu m;
    m.header.stamp = stamp();
    m.header.frame_id = pick(std::vector<std::string>{"base_link", "", "imu_link", "no_such_frame"});
    m.orientation.w = chance(0.5) ? 1.0 : badNumber();
    m.orientation.x = chance(0.5) ? 0.0 : badNumber();
    m.orientation.y = chance(0.7) ? 0.0 : badNumber();
    m.orientation.z = chance(0.7) ? 0.0 : badNumber();
    m.orientation_covariance[0] = chance(0.5) ? -1.0 : badNumber();
    m.angular_velocity.x = chance(0.7) ? 0.01 : badNumber();
    m.angular_velocity.y = chance(0.7) ? 0.0 : badNumber();
    m.angular_velocity.z = chance(0.7) ? 0.0 : badNumber();
    m.linear_acceleration.z = chance(0.6) ? 9.81 : badNumber();
    m.linear_acceleration.x = chance(0.8) ? 0.0 : badNumber();
    return m;
  }

  sensor_msgs::PointCloud2Ptr cloud() {
    auto c = boost::make_shared<sensor_msgs::PointCloud2>();
    c->header.stamp = stamp();
    c->header.frame_id = pick(std::vector<std::string>{"map", "camera_left_optical_frame", "", "no_such_frame"});
    c->width = dimension();
    c->height = chance(0.5) ? 1 : dimension();
    c->point_step = pick(std::vector<uint32_t>{0, 1, 12, 16, 24, 65536});
    c->row_step = chance(0.5) ? c->width * c->point_step : pick(std::vector<uint32_t>{0, 1048576, 0xFFFFFFF0u});
    c->is_bigendian = chance(0.1);
    c->is_dense = chance(0.5);
    const std::vector<std::string> names = {"x", "y", "z", "normal_x", "rgb", "", "x"};
    const int fields = uniform(0, 6);
    for (int i = 0; i < fields; ++i) {
      sensor_msgs::PointField f;
      f.name = i < 3 && chance(0.7) ? std::string(1, "xyz"[i]) : pick(names);
      f.offset = chance(0.7) ? static_cast<uint32_t>(4 * i) : static_cast<uint32_t>(uniform(0, 70000));
      f.datatype = chance(0.7) ? static_cast<uint8_t>(sensor_msgs::PointField::FLOAT32) : static_cast<uint8_t>(uniform(0, 9));
      f.count = chance(0.8) ? 1 : static_cast<uint32_t>(uniform(0, 5));
      c->fields.push_back(f);
    }
    c->data.resize(static_cast<size_t>(uniform(0, 1) ? uniform(0, 1 << 20) : uniform(0, 64)));
    for (size_t i = 0; i < c->data.size(); i += 4) {
      float v = chance(0.8) ? static_cast<float>(uniform(-300, 300)) * 0.01f : static_cast<float>(badNumber());
      std::copy(reinterpret_cast<uint8_t*>(&v), reinterpret_cast<uint8_t*>(&v) + std::min<size_t>(4, c->data.size() - i),
                c->data.begin() + static_cast<long>(i));
    }
    return c;
  }

  sensor_msgs::JointState ptuCommand() {
    sensor_msgs::JointState j;
    j.header.stamp = stamp();
    const int n = uniform(0, 3);
    for (int i = 0; i < n; ++i) j.name.push_back(pick(std::vector<std::string>{"ptu_pan", "ptu_tilt", "", "elbow"}));
    const int m = uniform(0, 3);
    for (int i = 0; i < m; ++i) j.position.push_back(chance(0.6) ? 0.01 * uniform(-300, 300) : badNumber());
    if (chance(0.3)) j.velocity.assign(static_cast<size_t>(uniform(0, 3)), badNumber());
    return j;
  }

 private:
  std::mt19937 rng_;
  double t_ = 100.0;
};

TEST(FuzzInputs, TheManagerLivesAndAGoodBagAfterwardsStillGivesHeightMaps) {
  ros::NodeHandle nh, pnh("~");
  int seed = 1, messages = 3000;
  pnh.param("seed", seed, 1);
  pnh.param("messages", messages, 3000);
  ros::AsyncSpinner spinner(2);
  spinner.start();

  std::mutex mutex;
  std::map<std::string, ros::WallTime> last_report;  // stage -> when its diagnostics last arrived
  auto sub_diag = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50, [&](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& s : m->status) last_report[s.name.substr(0, s.name.find(':'))] = ros::WallTime::now();
  });
  int height_maps_after = 0;
  ros::Time good_from;
  auto sub_height = nh.subscribe<sensor_msgs::Image>("terrain/height_map", 10, [&](const sensor_msgs::ImageConstPtr& m) {
    std::lock_guard<std::mutex> lock(mutex);
    if (!good_from.isZero() && m->header.stamp >= good_from) ++height_maps_after;
  });

  auto pub_li = nh.advertise<sensor_msgs::Image>("stereo/left/image_raw", 10);
  auto pub_ri = nh.advertise<sensor_msgs::Image>("stereo/right/image_raw", 10);
  auto pub_lc = nh.advertise<sensor_msgs::CameraInfo>("stereo/left/camera_info", 10);
  auto pub_rc = nh.advertise<sensor_msgs::CameraInfo>("stereo/right/camera_info", 10);
  auto pub_depth = nh.advertise<sensor_msgs::Image>("stereo/depth", 10);
  auto pub_imu = nh.advertise<sensor_msgs::Imu>("imu/data", 50);
  auto pub_cloud = nh.advertise<sensor_msgs::PointCloud2>("mapping/surface", 10);
  auto pub_cmd = nh.advertise<sensor_msgs::JointState>("ptu/cmd", 10);
  ASSERT_TRUE(waitFor([&] {
    return pub_li.getNumSubscribers() > 0 && pub_depth.getNumSubscribers() > 0 && pub_imu.getNumSubscribers() > 0 &&
           pub_cloud.getNumSubscribers() > 0 && pub_cmd.getNumSubscribers() > 0;
  }, 60.0)) << "the nodelets never subscribed: left image " << pub_li.getNumSubscribers() << ", depth "
             << pub_depth.getNumSubscribers() << ", imu " << pub_imu.getNumSubscribers() << ", cloud "
             << pub_cloud.getNumSubscribers() << ", ptu/cmd " << pub_cmd.getNumSubscribers();
  // The calibration nodelet takes images only while collecting.
  ros::ServiceClient start = nh.serviceClient<std_srvs::Trigger>("calibration/start");
  ASSERT_TRUE(start.waitForExistence(ros::Duration(30.0)));
  std_srvs::Trigger trigger;
  ASSERT_TRUE(start.call(trigger));

  Fuzzer fuzz(static_cast<unsigned>(seed));
  std::map<std::string, int> sent;
  ros::WallRate rate(400.0);
  for (int i = 0; i < messages && ros::ok(); ++i) {
    switch (fuzz.uniform(0, 5)) {
      case 0: {  // a stereo pair and its infos, often with one shared stamp so that they synchronise
        sensor_msgs::ImagePtr l = fuzz.image(), r = fuzz.chance(0.5) ? boost::make_shared<sensor_msgs::Image>(*l) : fuzz.image();
        sensor_msgs::CameraInfo lc = fuzz.cameraInfo(false), rc = fuzz.cameraInfo(true);
        if (fuzz.chance(0.7)) r->header.stamp = lc.header.stamp = rc.header.stamp = l->header.stamp;
        pub_lc.publish(lc);
        pub_rc.publish(rc);
        pub_li.publish(l);
        pub_ri.publish(r);
        sent["stereo pairs"] += 1;
        break;
      }
      case 1: {  // depth with its info
        sensor_msgs::ImagePtr d = fuzz.image();
        sensor_msgs::CameraInfo c = fuzz.cameraInfo(false);
        if (fuzz.chance(0.7)) c.header.stamp = d->header.stamp;
        pub_lc.publish(c);
        pub_depth.publish(d);
        sent["depth frames"] += 1;
        break;
      }
      case 2:
      case 3:
        pub_imu.publish(fuzz.imu());
        sent["IMU samples"] += 1;
        break;
      case 4:
        pub_cloud.publish(fuzz.cloud());
        sent["clouds"] += 1;
        break;
      default:
        pub_cmd.publish(fuzz.ptuCommand());
        sent["PTU commands"] += 1;
        break;
    }
    rate.sleep();
  }
  std::string summary;
  for (const auto& s : sent) summary += s.first + " " + std::to_string(s.second) + ", ";
  std::printf("fuzz (seed %d): %d messages: %s\n", seed, messages, summary.c_str());
  RecordProperty("messages", messages);

  // The manager lives: every stage reports again after the fuzz.
  const ros::WallTime fuzz_end = ros::WallTime::now();
  const std::vector<std::string> stages = {"stereo", "kinfu", "terrain", "ptu", "calibration"};
  EXPECT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& s : stages) {
      bool seen = false;
      for (const auto& r : last_report)
        if (r.first.find(s) != std::string::npos && r.second > fuzz_end) seen = true;
      if (!seen) return false;
    }
    return true;
  }, 10.0)) << "a stage stopped reporting after the fuzz: the manager died or a stage hangs";

  // A good bag afterwards still gives height maps (its stamps start at 1000 s: behind the fuzz's far-ahead
  // ones, so every stage restarts on it first).
  {
    std::lock_guard<std::mutex> lock(mutex);
    good_from = ros::Time(1000.0);
  }
  ASSERT_EQ(std::system("rosrun stereo_terrain_mapping play_synthetic_bag.sh stairs 30 --rate=0.33 > /dev/null 2>&1"), 0);
  EXPECT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return height_maps_after >= 5;
  }, 20.0)) << height_maps_after << " height maps from the good bag";
  std::printf("good bag after the fuzz: %d height maps\n", height_maps_after);
  spinner.stop();
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "fuzz_inputs");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
