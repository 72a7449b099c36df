// Bad input to the terrain nodelet, one case at a time, each followed by a good cloud that must still
// update the map: no height map yet, a missing transform (and recovery when it appears), an empty cloud,
// a wrong point layout, NaN points, a cloud of two million points (decimated), and the save path guard.
// The nodelet runs alone; this test broadcasts map -> base_link itself.
#include <sys/stat.h>

#include <cmath>
#include <functional>
#include <map>
#include <string>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include "wait_for.h"
#include "stereo_terrain_mapping/SaveTerrain.h"
#include "stereo_terrain_mapping/SelectFootholds.h"
#include "stereo_terrain_mapping/ros/point_clouds.h"

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

class TerrainBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    pub_cloud_ = nh_.advertise<sensor_msgs::PointCloud2>("terrain_test/cloud", 5);
    sub_height_ = nh_.subscribe<sensor_msgs::Image>("terrain/height_map", 5, [this](const sensor_msgs::ImageConstPtr& m) {
      height_ = m;
      ++height_msgs_;
    });
    sub_info_ = nh_.subscribe<nav_msgs::MapMetaData>("terrain/height_map_info", 5,
                                                     [this](const nav_msgs::MapMetaDataConstPtr& m) { info_ = m; });
    sub_grid_ = nh_.subscribe<nav_msgs::OccupancyGrid>("terrain/cost_map", 5,
                                                       [this](const nav_msgs::OccupancyGridConstPtr& m) { grid_ = m; });
    sub_diag_ = nh_.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 20,
                                                                [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
      for (const auto& s : m->status)
        if (s.name.find("terrain") != std::string::npos)
          for (const auto& kv : s.values) counters_[kv.key] = kv.value;
    });
    // The robot stands at the origin of map, base_link 0.55 m above the ground at z = 0.
    sendRaised("base_link", 0.55);
    ASSERT_TRUE(waitFor([this] {
      return pub_cloud_.getNumSubscribers() > 0 && sub_height_.getNumPublishers() > 0 && sub_grid_.getNumPublishers() > 0;
    })) << "the terrain nodelet and this test never connected";
  }

  // A static transform map -> child: child's origin dz above map's, axes aligned.
  void sendRaised(const std::string& child, double dz) {
    geometry_msgs::TransformStamped t;
    t.header.frame_id = "map";
    t.child_frame_id = child;
    t.transform.translation.z = dz;
    t.transform.rotation.w = 1.0;
    static_tf_.sendTransform(t);
  }

  bool waitFor(const std::function<bool()>& done, double timeout_s = 20.0) { return stm::test::waitFor(done, timeout_s); }
  long counter(const std::string& key) { return counters_.count(key) ? std::stol(counters_[key]) : 0; }
  bool waitCounter(const std::string& key, long at_least) {
    return waitFor([&] { return counter(key) >= at_least; });
  }

  // A flat patch at height z, 2.5 mm spacing, over x in [0.2, 0.8), y in [-0.3, 0.3); every nan_every-th
  // point NaN (0: none); `extra` repeats of the patch (a huge cloud).
  sensor_msgs::PointCloud2Ptr patch(float z, const std::string& frame, int nan_every = 0, int repeats = 1) {
    sensor_msgs::PointCloud2Ptr c = stm::pointCloud(0, [&](const std::function<void(const Eigen::Vector3f&)>& add) {
      int k = 0;
      for (int r = 0; r < repeats; ++r)
        for (int j = 0; j < 240; ++j)
          for (int i = 0; i < 240; ++i, ++k) {
            const bool nan = nan_every > 0 && k % nan_every == 0;
            add(nan ? Eigen::Vector3f(kNaN, kNaN, kNaN) : Eigen::Vector3f(0.2f + 0.0025f * (i + 0.5f), -0.3f + 0.0025f * (j + 0.5f), z));
          }
    });
    c->header.frame_id = frame;
    c->header.stamp = ros::Time::now();
    return c;
  }

  // Publishes and waits until the nodelet has handled it (its cloud counter moves).
  void send(const sensor_msgs::PointCloud2Ptr& c) {
    const long before = counter("clouds");
    pub_cloud_.publish(c);
    ASSERT_TRUE(waitCounter("clouds", before + 1)) << "the nodelet did not take the cloud";
  }

  // The published height at a map point.
  float heightAt(double x, double y) {
    const int ix = static_cast<int>(std::floor((x - info_->origin.position.x) / info_->resolution));
    const int iy = static_cast<int>(std::floor((y - info_->origin.position.y) / info_->resolution));
    EXPECT_TRUE(ix >= 0 && iy >= 0 && ix < static_cast<int>(height_->width) && iy < static_cast<int>(height_->height));
    return reinterpret_cast<const float*>(height_->data.data())[iy * height_->width + ix];
  }

  // A good cloud after a bad one updates the map. A surface lower than the map's takes max_rejections
  // clouds (3): until then the cells drop its points as seen under an edge.
  void expectGoodUpdate(float z) {
    for (int k = 0; k < 3; ++k) {
      const long updates = counter("updates");
      const int msgs = height_msgs_;
      send(patch(z, "map"));
      ASSERT_TRUE(waitCounter("updates", updates + 1));
      ASSERT_TRUE(waitFor([&] { return height_msgs_ > msgs && info_; }));
    }
    EXPECT_NEAR(heightAt(0.5, 0.0), z, 1e-4) << "the good cloud after the bad one";
  }

  ros::NodeHandle nh_;
  ros::Publisher pub_cloud_;
  ros::Subscriber sub_height_, sub_info_, sub_grid_, sub_diag_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
  sensor_msgs::ImageConstPtr height_;
  nav_msgs::MapMetaDataConstPtr info_;
  nav_msgs::OccupancyGridConstPtr grid_;
  int height_msgs_ = 0;
  std::map<std::string, std::string> counters_;
};

TEST_F(TerrainBadInput, FootholdsBeforeAnyMapAreRefusedWithAReason) {
  ros::ServiceClient select = nh_.serviceClient<stereo_terrain_mapping::SelectFootholds>("terrain/select_footholds");
  ASSERT_TRUE(select.waitForExistence(ros::Duration(20.0)));
  stereo_terrain_mapping::SelectFootholds srv;
  srv.request.step_length = 0.1;
  ASSERT_TRUE(select.call(srv));
  EXPECT_FALSE(srv.response.success);
  EXPECT_NE(srv.response.message.find("no height map"), std::string::npos) << srv.response.message;
}

TEST_F(TerrainBadInput, AMissingTransformDropsTheCloudUntilTheTransformAppears) {
  const int msgs = height_msgs_;
  const long missing = counter("dropped: no transform");
  send(patch(0.05f, "survey_frame"));
  ASSERT_TRUE(waitCounter("dropped: no transform", missing + 1));
  EXPECT_EQ(height_msgs_, msgs) << "no map from a cloud tf cannot place";
  // The transform appears: survey_frame is 0.1 m above map. The same cloud now lands at 0.15 m.
  sendRaised("survey_frame", 0.1);
  const long updates = counter("updates");
  ASSERT_TRUE(waitFor([&] {
    send(patch(0.05f, "survey_frame"));
    return counter("updates") > updates;
  }, 20.0));
  ASSERT_TRUE(waitFor([&] { return height_msgs_ > msgs && info_; }));
  EXPECT_NEAR(heightAt(0.5, 0.0), 0.15f, 1e-4);
}

TEST_F(TerrainBadInput, ALateSubscriberGetsTheCurrentMapsAtOnce) {
  // One good cloud makes a map; then no cloud comes, so any map a new subscriber gets is the one the
  // nodelet sends on its connection (rviz opened late, a planner restarted), not a later update.
  const int msgs = height_msgs_;
  send(patch(0.07f, "map"));
  ASSERT_TRUE(waitFor([&] { return height_msgs_ > msgs && info_ && height_->header.stamp == info_->map_load_time; }));
  const ros::Time current = info_->map_load_time;
  // roscpp joins a node's subscribers of one topic on one connection: drop the fixture's own, so that the
  // ones below open new connections, as a new node's would.
  sub_height_.shutdown();
  sub_grid_.shutdown();
  nav_msgs::OccupancyGridConstPtr grid;
  sensor_msgs::ImageConstPtr height, cost;
  ros::Subscriber g = nh_.subscribe<nav_msgs::OccupancyGrid>("terrain/cost_map", 1,
                                                             [&](const nav_msgs::OccupancyGridConstPtr& m) { grid = m; });
  ros::Subscriber h = nh_.subscribe<sensor_msgs::Image>("terrain/height_map", 1,
                                                        [&](const sensor_msgs::ImageConstPtr& m) { height = m; });
  ros::Subscriber c = nh_.subscribe<sensor_msgs::Image>("terrain/cost_image", 1,
                                                        [&](const sensor_msgs::ImageConstPtr& m) { cost = m; });
  ASSERT_TRUE(waitFor([&] { return grid && height && cost; }, 10.0)) << "no map sent to a new subscriber";
  EXPECT_EQ(grid->header.stamp, current);
  EXPECT_EQ(height->header.stamp, current);
  EXPECT_EQ(cost->header.stamp, current);
  EXPECT_EQ(grid->info.width, info_->width);
  EXPECT_EQ(height->width, info_->width);
}

TEST_F(TerrainBadInput, AnEmptyCloudAndAWrongLayoutAreDroppedWithAReason) {
  const long empty = counter("dropped: empty"), layout = counter("dropped: layout");
  sensor_msgs::PointCloud2Ptr none = patch(0.0f, "map");
  none->width = 0;
  none->row_step = 0;
  none->data.clear();
  send(none);
  ASSERT_TRUE(waitCounter("dropped: empty", empty + 1));
  sensor_msgs::PointCloud2Ptr doubles = patch(0.0f, "map");
  doubles->fields[0].datatype = sensor_msgs::PointField::FLOAT64;
  send(doubles);
  ASSERT_TRUE(waitCounter("dropped: layout", layout + 1));
  expectGoodUpdate(0.07f);
}

TEST_F(TerrainBadInput, NanPointsAreSkippedAndPoisonNothing) {
  expectGoodUpdate(0.03f);
  send(patch(0.03f, "map", 3));
  ASSERT_TRUE(waitFor([&] { return counter("last points") == 240 * 240; }));
  EXPECT_EQ(counter("last points fused"), 240 * 240 - (240 * 240 + 2) / 3) << "every finite point, no NaN";
  expectGoodUpdate(0.03f);
  for (double x = 0.25; x < 0.75; x += 0.05)
    for (double y = -0.25; y < 0.25; y += 0.05) EXPECT_NEAR(heightAt(x, y), 0.03f, 1e-4) << x << " " << y;
}

TEST_F(TerrainBadInput, AHugeCloudIsDecimatedToItsBudget) {
  const long decimated = counter("decimated clouds");
  send(patch(0.09f, "map", 0, 36));  // 2.07 million points
  ASSERT_TRUE(waitCounter("decimated clouds", decimated + 1));
  EXPECT_GE(counter("last decimation"), 5) << "2.07 M points against a budget of 400 k";
  EXPECT_GT(counter("last points fused"), 300000);
  expectGoodUpdate(0.09f);
}

TEST_F(TerrainBadInput, SaveWritesOnlyInsideTheOutputFolder) {
  expectGoodUpdate(0.04f);
  ros::ServiceClient save = nh_.serviceClient<stereo_terrain_mapping::SaveTerrain>("terrain/save");
  ASSERT_TRUE(save.waitForExistence(ros::Duration(20.0)));
  for (const char* bad : {"../escape", "/tmp/absolute", "a/../../escape"}) {
    stereo_terrain_mapping::SaveTerrain srv;
    srv.request.prefix = bad;
    ASSERT_TRUE(save.call(srv));
    EXPECT_FALSE(srv.response.success) << bad;
    EXPECT_NE(srv.response.message.find("refused"), std::string::npos) << srv.response.message;
  }
  std::string output_dir;
  ASSERT_TRUE(ros::param::get("terrain/output_dir", output_dir));
  stereo_terrain_mapping::SaveTerrain ok;
  ok.request.prefix = "runs/terrain";
  ASSERT_TRUE(save.call(ok));
  EXPECT_TRUE(ok.response.success) << ok.response.message;
  ASSERT_EQ(ok.response.files.size(), 5u);
  for (const std::string& f : ok.response.files) {
    struct stat st;
    EXPECT_EQ(stat(f.c_str(), &st), 0) << f;
    EXPECT_GT(st.st_size, 0) << f;
    EXPECT_EQ(f.rfind(output_dir, 0), 0u) << f << " outside " << output_dir;
  }
  // And the footholds of this flat patch: the front legs' nominal footholds (x 0.47, y +-0.21) are on it.
  ros::ServiceClient select = nh_.serviceClient<stereo_terrain_mapping::SelectFootholds>("terrain/select_footholds");
  stereo_terrain_mapping::SelectFootholds srv;
  srv.request.step_length = 0.1;
  ASSERT_TRUE(select.call(srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  ASSERT_EQ(srv.response.legs.size(), 4u);
  for (int leg = 0; leg < 2; ++leg) {
    ASSERT_TRUE(srv.response.found[leg]) << srv.response.legs[leg];
    EXPECT_NEAR(srv.response.heights[leg], 0.04, 1e-4);
    EXPECT_NEAR(srv.response.positions[leg].x, 0.4735, 0.01);
    EXPECT_LT(srv.response.costs[leg], 5.0);
  }
  EXPECT_FALSE(srv.response.found[2]) << "the hind legs' footholds were never seen";
  EXPECT_FALSE(srv.response.found[3]);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "terrain_bad_input");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
