// stereo_terrain_mapping/terrain: the fused surface (or any cloud tf can place) to the robot-centric height
// map, its cost map and footholds, through the ROS-free TerrainMapper. Thin: converts messages, reads
// parameters, looks up tf, calls the core.
//
// Frames (REP-105). The grid lies in map_frame (gravity-aligned, z up: the mapping levels map with the IMU),
// centred on base_frame and a little ahead of it; Eq. 3 of the paper is tf's chain from the cloud's frame
// to map_frame (see terrain_mapper.h). The cloud is read where it lies in the message: no copy.
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>

#include <boost/make_shared.hpp>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/image_encodings.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "stereo_terrain_mapping/SaveTerrain.h"
#include "stereo_terrain_mapping/SelectFootholds.h"
#include "stereo_terrain_mapping/TerrainConfig.h"
#include "stereo_terrain_mapping/core/common/latest_worker.h"
#include "stereo_terrain_mapping/core/common/stamp_order.h"
#include "stereo_terrain_mapping/core/common/output_path.h"
#include "stereo_terrain_mapping/core/terrain/terrain_files.h"
#include "stereo_terrain_mapping/core/terrain/terrain_mapper.h"
#include "stereo_terrain_mapping/ros/cloud_layout.h"
#include "stereo_terrain_mapping/ros/conversions.h"
#include "stereo_terrain_mapping/ros/guarded_callback.h"
#include "stereo_terrain_mapping/ros/hand_over_diagnostics.h"
#include "stereo_terrain_mapping/ros/point_clouds.h"
#include "stereo_terrain_mapping/ros/stage_diagnostics.h"
#include "stereo_terrain_mapping/ros/tf_lookup.h"
#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

namespace stm {

using sensor_msgs::PointCloud2;
using sensor_msgs::PointCloud2ConstPtr;

class TerrainNodelet : public nodelet::Nodelet {
 public:
  ~TerrainNodelet() override { worker_.stop(); }

 private:
  void onInit() override;
  // Hands the cloud to the worker (latest wins: a cloud still waiting when a newer one comes is dropped).
  void cloudCb(const PointCloud2ConstPtr& cloud);
  void processCloud(const PointCloud2ConstPtr& cloud);
  void reconfigureCb(stereo_terrain_mapping::TerrainConfig& config, uint32_t level);
  bool selectSrv(stereo_terrain_mapping::SelectFootholds::Request& req,
                 stereo_terrain_mapping::SelectFootholds::Response& res);
  bool saveSrv(stereo_terrain_mapping::SaveTerrain::Request& req, stereo_terrain_mapping::SaveTerrain::Response& res);
  bool resetSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res);
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat);

  bool lookup(const std::string& target, const std::string& source, const ros::Time& stamp, Eigen::Isometry3d* T,
              std::string* why);
  void publish(const ros::Time& stamp);
  // The map messages of the current state (under mutex_).
  nav_msgs::MapMetaData mapInfo(const ros::Time& stamp) const;
  sensor_msgs::ImagePtr heightImage(const ros::Time& stamp) const;
  sensor_msgs::ImagePtr costImage(const ros::Time& stamp) const;
  nav_msgs::OccupancyGridPtr costGrid(const ros::Time& stamp) const;
  // A subscriber joining between updates gets the current map at once (the publishers in onInit).
  template <typename MessagePtr>
  void sendCurrent(const ros::SingleSubscriberPublisher& to, MessagePtr (TerrainNodelet::*make)(const ros::Time&) const);
  void fillFootholdMarkers(const std::array<Foothold, 4>& footholds, const ros::Time& stamp,
                           visualization_msgs::MarkerArray* markers) const;

  std::mutex mutex_;  // the core and everything below: cloud callback, services, reconfigure
  TerrainMapper mapper_;
  TerrainConfig config_;
  double step_length_m_ = 0.1;
  bool use_normals_ = true;
  std::string map_frame_, base_frame_, sensor_frame_, output_dir_;
  double tf_timeout_ = 0.05;
  ros::Time last_stamp_;
  ros::Time last_map_stamp_;  // of the maps last published (zero: none yet)
  std::atomic<uint64_t> connect_errors_{0};
  ros::WallTime last_update_wall_;

  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Subscriber sub_cloud_;
  ros::Publisher pub_height_, pub_height_info_, pub_cost_grid_, pub_cost_image_, pub_footholds_, pub_height_cloud_;
  ros::ServiceServer srv_select_, srv_save_, srv_reset_;
  std::unique_ptr<dynamic_reconfigure::Server<stereo_terrain_mapping::TerrainConfig>> reconfigure_;
  std::unique_ptr<StageDiagnostics> diagnostics_;  // published on a wall-clock timer

  // Counters for diagnostics.
  uint64_t clouds_ = 0, updates_ = 0, zero_copy_clouds_ = 0, empty_ = 0, bad_layout_ = 0, missing_tf_ = 0;
  uint64_t decimated_ = 0, time_jumps_ = 0, stale_stamps_ = 0, no_sensor_tf_ = 0;
  TerrainUpdateStats last_;
  double last_total_ms_ = 0.0, latency_ms_ = 0.0;
  std::string last_problem_;

  // Last member: stopped (joined) first, before anything its work uses is destroyed.
  LatestWorker<PointCloud2ConstPtr> worker_;
};

void TerrainNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  pnh.param<std::string>("map_frame", map_frame_, "map");
  pnh.param<std::string>("base_frame", base_frame_, "base_link");
  pnh.param<std::string>("sensor_frame", sensor_frame_, "camera_left_optical_frame");
  pnh.param<std::string>("output_dir", output_dir_, "/tmp/stereo_terrain_mapping");
  pnh.param("tf_timeout", tf_timeout_, 0.05);
  // Hip positions in base_link, metres: [x, y] per leg, LF RF LH RH (HyQ's by default).
  std::vector<double> hips;
  if (pnh.getParam("hips", hips)) {
    if (hips.size() == 8) {
      for (int leg = 0; leg < 4; ++leg) config_.legs.hips_base[leg] = Eigen::Vector2d(hips[2 * leg], hips[2 * leg + 1]);
    } else {
      NODELET_ERROR("terrain: ~hips needs 8 numbers (x y of LF RF LH RH, metres), got %zu; keeping HyQ's", hips.size());
    }
  }
  pnh.param("hip_height", config_.legs.hip_height_m, 0.0);

  tf_buffer_ = std::make_unique<tf2_ros::Buffer>(ros::Duration(30.0));
  tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_, nh);

  reconfigure_ = std::make_unique<dynamic_reconfigure::Server<stereo_terrain_mapping::TerrainConfig>>(pnh);
  reconfigure_->setCallback([this](stereo_terrain_mapping::TerrainConfig& c, uint32_t level) { reconfigureCb(c, level); });

  diagnostics_ = std::make_unique<StageDiagnostics>(nh, pnh, getName(), "terrain", &mutex_);
  diagnostics_->add("terrain", this, &TerrainNodelet::diagnose);

  // The maps go to a subscriber that joins between updates at once (rviz opened late, a planner restarted,
  // the demo's evaluator, which wants only the last map), as a latched topic would, but without latching's
  // serialisation of every 2.5 MB update whether anyone listens or not.
  pub_height_ = nh.advertise<sensor_msgs::Image>(
      "terrain/height_map", 2, [this](const ros::SingleSubscriberPublisher& to) { sendCurrent(to, &TerrainNodelet::heightImage); });
  pub_height_info_ = nh.advertise<nav_msgs::MapMetaData>("terrain/height_map_info", 2, true);
  pub_cost_grid_ = nh.advertise<nav_msgs::OccupancyGrid>(
      "terrain/cost_map", 2, [this](const ros::SingleSubscriberPublisher& to) { sendCurrent(to, &TerrainNodelet::costGrid); });
  pub_cost_image_ = nh.advertise<sensor_msgs::Image>(
      "terrain/cost_image", 2, [this](const ros::SingleSubscriberPublisher& to) { sendCurrent(to, &TerrainNodelet::costImage); });
  pub_footholds_ = nh.advertise<visualization_msgs::MarkerArray>("terrain/footholds", 2);
  pub_height_cloud_ = nh.advertise<PointCloud2>("terrain/height_cloud", 2);  // for rviz: one point a known cell
  srv_select_ = pnh.advertiseService("select_footholds", &TerrainNodelet::selectSrv, this);
  srv_save_ = pnh.advertiseService("save", &TerrainNodelet::saveSrv, this);
  srv_reset_ = pnh.advertiseService("reset", &TerrainNodelet::resetSrv, this);
  // The input: the mapping's surface by default; remap `input` to any cloud tf can place.
  worker_.start([this](PointCloud2ConstPtr& cloud) { processCloud(cloud); },
                [this](const std::string& what) {
                  NODELET_ERROR_THROTTLE(5.0, "terrain: cloud processing failed: %s; the cloud is dropped", what.c_str());
                });
  sub_cloud_ = nh.subscribe<PointCloud2>("input", 2, &TerrainNodelet::cloudCb, this);
  NODELET_INFO("terrain: %s -> %dx%d cells of %.1f mm in %s around %s", sub_cloud_.getTopic().c_str(),
               config_.map.cells_x, config_.map.cells_y, 1000 * config_.map.resolution_m, map_frame_.c_str(),
               base_frame_.c_str());
}

void TerrainNodelet::reconfigureCb(stereo_terrain_mapping::TerrainConfig& c, uint32_t /*level*/) {
  TerrainConfig t = config_;
  t.map.resolution_m = c.resolution;
  t.map.cells_x = static_cast<int>(std::lround(c.size_x / c.resolution));
  t.map.cells_y = static_cast<int>(std::lround(c.size_y / c.resolution));
  t.map.sigma0_m = c.sigma0;
  t.map.sigma_per_m = c.sigma_per_m;
  t.map.gate_sigmas = c.gate_sigmas;
  t.map.max_rejections = c.max_rejections;
  t.ahead_m = c.ahead;
  t.max_points = static_cast<size_t>(c.max_points);
  t.max_normal_tilt_deg = c.max_normal_tilt;
  t.lip_margin_px = c.lip_margin;
  t.step_gap_cells = c.step_gap;
  t.step_gap_facing_cells = c.step_gap_facing;
  t.step_gap_min_step_m = c.step_gap_min_step;
  t.step_gap_split = c.step_gap_split;
  t.edge_raise = c.edge_raise;
  t.holes_from_previous = c.holes_from_previous;
  t.hole_min_neighbours = c.hole_min_neighbours;
  t.speckle_max_size = c.speckle_max_size;
  t.speckle_max_diff_m = c.speckle_max_diff;
  t.rim_erosion_cells = c.rim_erosion;
  t.smooth_radius_cells = c.smooth_radius;
  t.smooth_sigma_space_cells = c.smooth_sigma_space;
  t.smooth_sigma_height_m = c.smooth_sigma_height;
  t.stance_height_m = c.stance_height;
  t.cost.free_slope = c.free_slope;
  t.cost.max_slope = c.max_slope;
  t.cost.gradient_step_m = c.gradient_step;
  t.cost.along_weight = c.along_weight;
  t.cost.across_weight = c.across_weight;
  t.cost.foot_radius_m = c.foot_radius;
  t.cost.falloff_sigma_m = c.falloff_sigma;
  t.cost.edge_weight = c.edge_weight;
  t.cost.height_weight = c.height_weight;
  t.cost.frontier_cost = c.frontier_cost;
  t.legs.nominal_leg_m = c.nominal_leg;
  t.legs.max_extension_m = c.max_extension;
  t.legs.max_retraction_m = c.max_retraction;
  t.legs.search_radius_m = c.search_radius;
  t.legs.distance_weight = c.distance_weight;
  // Repaired, not refused: and the server shows what is in use.
  t = repairTerrainConfig(t);
  if (t.cost.max_slope != c.max_slope && c.max_slope <= c.free_slope)
    NODELET_WARN("terrain: max_slope %.3f must exceed free_slope %.3f; using %.3f", c.max_slope, c.free_slope,
                 t.cost.max_slope);
  c.max_slope = t.cost.max_slope;
  c.max_retraction = t.legs.max_retraction_m;
  std::lock_guard<std::mutex> lock(mutex_);
  config_ = t;
  step_length_m_ = c.step_length;
  use_normals_ = c.use_normals;
  if (mapper_.setConfig(config_)) NODELET_INFO("terrain: grid now %dx%d cells of %.1f mm (restarted empty)", config_.map.cells_x,
                            config_.map.cells_y, 1000 * config_.map.resolution_m);
  else if (!mapper_.empty()) mapper_.recompute(mapper_.T_grid_base());
}

bool TerrainNodelet::lookup(const std::string& target, const std::string& source, const ros::Time& stamp,
                            Eigen::Isometry3d* T, std::string* why) {
  return lookupTransformWall(*tf_buffer_, target, source, stamp, tf_timeout_, T, why);
}

void TerrainNodelet::cloudCb(const PointCloud2ConstPtr& cloud) { worker_.put(cloud); }

void TerrainNodelet::processCloud(const PointCloud2ConstPtr& cloud) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++clouds_;
  if (wasPublishedInThisProcess(cloud.get(), cloud->header.stamp)) ++zero_copy_clouds_;
  const ros::Time stamp = cloud->header.stamp;
  CloudLayout layout;
  std::string why;
  if (!parseCloudLayout(*cloud, &layout, &why)) {
    ++bad_layout_;
    last_problem_ = "cloud dropped: " + why;
    NODELET_ERROR_THROTTLE(5.0, "terrain: cloud on %s dropped: %s", sub_cloud_.getTopic().c_str(), why.c_str());
    return;
  }
  const size_t n = layout.points;
  if (n == 0) {
    ++empty_;
    last_problem_ = "empty cloud";
    NODELET_WARN_THROTTLE(5.0, "terrain: empty cloud at %.3f s; the map is kept as it is", stamp.toSec());
    return;
  }
  const StampOrder order = classifyStamp(last_stamp_.toSec(), stamp.toSec());
  if (order == StampOrder::kRepeated || order == StampOrder::kOutOfOrder) {
    ++stale_stamps_;
    NODELET_WARN_THROTTLE(5.0, "terrain: cloud %s (%.3f s after %.3f s): dropped", toString(order), stamp.toSec(),
                          last_stamp_.toSec());
    return;
  }
  if (order == StampOrder::kWentBack) {
    // Time went backwards (a bag looped, the clock was reset): what the map holds belongs to another run.
    ++time_jumps_;
    NODELET_WARN("terrain: time jumped back %.3f s -> %.3f s; the height map restarts", last_stamp_.toSec(),
                 stamp.toSec());
    mapper_.clear();
    tf_buffer_->clear();
    last_stamp_ = stamp;
    return;
  }
  Eigen::Isometry3d T_map_cloud, T_map_base, T_map_sensor;
  if (!lookup(map_frame_, cloud->header.frame_id, stamp, &T_map_cloud, &why) ||
      !lookup(map_frame_, base_frame_, stamp, &T_map_base, &why)) {
    ++missing_tf_;
    last_problem_ = "no transform: " + why;
    NODELET_WARN_THROTTLE(5.0, "terrain: no tf to %s for the cloud at %.3f s (%s); map not updated, waiting",
                          map_frame_.c_str(), stamp.toSec(), why.c_str());
    return;
  }
  Eigen::Vector3d sensor = T_map_cloud.translation();
  if (!sensor_frame_.empty()) {
    if (lookup(map_frame_, sensor_frame_, stamp, &T_map_sensor, &why)) {
      sensor = T_map_sensor.translation();
    } else {
      ++no_sensor_tf_;
      NODELET_WARN_THROTTLE(10.0, "terrain: no tf %s -> %s (%s); ranges measured from the cloud's origin",
                            map_frame_.c_str(), sensor_frame_.c_str(), why.c_str());
    }
  }
  const ros::WallTime t0 = ros::WallTime::now();
  const bool normals = use_normals_ && layout.has_normals;
  last_ = mapper_.update(cloud->data.data() + layout.xyz_offset, n, cloud->point_step, T_map_cloud, sensor, T_map_base,
                         normals ? cloud->data.data() + layout.normal_offset : nullptr,
                         cloud->height > 1 ? static_cast<int>(cloud->width) : 0);
  last_total_ms_ = (ros::WallTime::now() - t0).toSec() * 1000.0;
  if (last_.decimation > 1) {
    ++decimated_;
    NODELET_WARN_THROTTLE(10.0, "terrain: %zu points, more than max_points %zu: every %d-th used", n,
                          config_.max_points, last_.decimation);
  }
  if (last_.fused == 0)
    NODELET_WARN_THROTTLE(5.0, "terrain: none of %zu points fell in the grid (NaN, or outside %dx%d cells around %s)",
                          n, config_.map.cells_x, config_.map.cells_y, base_frame_.c_str());
  ++updates_;
  last_update_wall_ = ros::WallTime::now();
  last_stamp_ = stamp;
  last_problem_.clear();
  publish(stamp);
  // The cloud keeps the stereo image's stamp: now minus it is the latency from capture to the maps (in ROS
  // time: on a replay at a reduced rate, scaled by that rate).
  latency_ms_ = 1e3 * (ros::Time::now() - stamp).toSec();
}

nav_msgs::MapMetaData TerrainNodelet::mapInfo(const ros::Time& stamp) const {
  nav_msgs::MapMetaData info;
  info.map_load_time = stamp;
  info.resolution = static_cast<float>(mapper_.resolutionM());
  info.width = mapper_.heights().cols;
  info.height = mapper_.heights().rows;
  info.origin.position.x = mapper_.origin().x();
  info.origin.position.y = mapper_.origin().y();
  info.origin.orientation.w = 1.0;
  return info;
}

void TerrainNodelet::publish(const ros::Time& stamp) {
  const cv::Mat& heights = mapper_.heights();
  const Eigen::Vector2d origin = mapper_.origin();
  const double res = mapper_.resolutionM();
  pub_height_info_.publish(mapInfo(stamp));
  last_map_stamp_ = stamp;
  if (pub_height_.getNumSubscribers() > 0) pub_height_.publish(heightImage(stamp));
  if (pub_cost_image_.getNumSubscribers() > 0) pub_cost_image_.publish(costImage(stamp));
  if (pub_cost_grid_.getNumSubscribers() > 0) pub_cost_grid_.publish(costGrid(stamp));
  if (pub_footholds_.getNumSubscribers() > 0) {
    auto markers = boost::make_shared<visualization_msgs::MarkerArray>();
    fillFootholdMarkers(mapper_.footholds(step_length_m_), stamp, markers.get());
    pub_footholds_.publish(markers);
  }
  if (pub_height_cloud_.getNumSubscribers() > 0) {
    sensor_msgs::PointCloud2Ptr cloud = heightMapCloud(heights, origin, res);
    cloud->header.stamp = stamp;
    cloud->header.frame_id = map_frame_;
    pub_height_cloud_.publish(cloud);
  }
}

sensor_msgs::ImagePtr TerrainNodelet::heightImage(const ros::Time& stamp) const {
  sensor_msgs::ImagePtr image = toImageMsg(mapper_.heights(), sensor_msgs::image_encodings::TYPE_32FC1, map_frame_, stamp);
  noteZeroCopyPublished(image.get(), stamp);
  return image;
}

sensor_msgs::ImagePtr TerrainNodelet::costImage(const ros::Time& stamp) const {
  sensor_msgs::ImagePtr image = toImageMsg(mapper_.cost(), sensor_msgs::image_encodings::TYPE_32FC1, map_frame_, stamp);
  noteZeroCopyPublished(image.get(), stamp);
  return image;
}

nav_msgs::OccupancyGridPtr TerrainNodelet::costGrid(const ros::Time& stamp) const {
  auto grid = boost::make_shared<nav_msgs::OccupancyGrid>();
  grid->header.stamp = stamp;
  grid->header.frame_id = map_frame_;
  grid->info = mapInfo(stamp);
  // Planar: the grid at the ground level, so rviz draws it under the robot's feet.
  grid->info.origin.position.z = mapper_.groundLevelM();
  occupancyFromCost(mapper_.cost(), mapper_.heights(), &grid->data);
  return grid;
}

template <typename MessagePtr>
void TerrainNodelet::sendCurrent(const ros::SingleSubscriberPublisher& to,
                                 MessagePtr (TerrainNodelet::*make)(const ros::Time&) const) {
  runGuarded("terrain: sending the current map to a new subscriber", &connect_errors_, [&] {
    std::lock_guard<std::mutex> lock(mutex_);
    if (last_map_stamp_.isZero()) return;  // no map yet (or reset): the next update reaches it
    to.publish((this->*make)(last_map_stamp_));
  });
}

void TerrainNodelet::fillFootholdMarkers(const std::array<Foothold, 4>& footholds, const ros::Time& stamp,
                                         visualization_msgs::MarkerArray* markers) const {
  for (int leg = 0; leg < 4; ++leg) {
    const Foothold& f = footholds[leg];
    visualization_msgs::Marker m;
    m.header.stamp = stamp;
    m.header.frame_id = map_frame_;
    m.ns = "footholds";
    m.id = leg;
    m.type = visualization_msgs::Marker::SPHERE;
    m.action = f.found ? visualization_msgs::Marker::ADD : visualization_msgs::Marker::DELETE;
    m.pose.position.x = f.position.x();
    m.pose.position.y = f.position.y();
    m.pose.position.z = f.position.z();
    m.pose.orientation.w = 1.0;
    m.scale.x = m.scale.y = m.scale.z = 2.0 * config_.cost.foot_radius_m;
    // Green (cheap) to red (costly).
    m.color.r = static_cast<float>(f.cost / 100.0);
    m.color.g = static_cast<float>(1.0 - f.cost / 100.0);
    m.color.b = 0.1f;
    m.color.a = 1.0f;
    m.text = legName(leg);
    markers->markers.push_back(m);
    visualization_msgs::Marker label = m;
    label.ns = "foothold_labels";
    label.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    label.pose.position.z += 0.05;
    label.scale.x = label.scale.y = label.scale.z = 0.04;
    label.color.r = label.color.g = label.color.b = 1.0f;
    markers->markers.push_back(label);
  }
}

bool TerrainNodelet::selectSrv(stereo_terrain_mapping::SelectFootholds::Request& req,
                               stereo_terrain_mapping::SelectFootholds::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (mapper_.empty()) {
    res.success = false;
    res.message = "no height map yet (no cloud fused; see diagnostics)";
    return true;
  }
  if (!std::isfinite(req.step_length)) {
    res.success = false;
    res.message = "step_length is not finite";
    return true;
  }
  const std::array<Foothold, 4> f = mapper_.footholds(req.step_length);
  res.header.stamp = last_stamp_;
  res.header.frame_id = map_frame_;
  int found = 0;
  for (int leg = 0; leg < 4; ++leg) {
    res.legs.push_back(legName(leg));
    res.found.push_back(f[leg].found);
    geometry_msgs::Point p;
    p.x = f[leg].position.x();
    p.y = f[leg].position.y();
    p.z = f[leg].position.z();
    res.positions.push_back(p);
    res.costs.push_back(f[leg].found ? f[leg].cost : 100.0);
    res.heights.push_back(f[leg].found ? f[leg].position.z() : std::numeric_limits<double>::quiet_NaN());
    found += f[leg].found;
  }
  res.success = true;
  res.message = std::to_string(found) + " of 4 legs have a foothold";
  if (pub_footholds_.getNumSubscribers() > 0) {
    auto markers = boost::make_shared<visualization_msgs::MarkerArray>();
    fillFootholdMarkers(f, last_stamp_, markers.get());
    pub_footholds_.publish(markers);
  }
  return true;
}

bool TerrainNodelet::saveSrv(stereo_terrain_mapping::SaveTerrain::Request& req,
                             stereo_terrain_mapping::SaveTerrain::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string path, why;
  if (!resolveOutputPath(output_dir_, req.prefix.empty() ? "terrain" : req.prefix, &path, &why)) {
    res.success = false;
    res.message = "refused: " + why;
    NODELET_WARN("terrain: ~save refused '%s': %s", req.prefix.c_str(), why.c_str());
    return true;
  }
  if (mapper_.empty()) {
    res.success = false;
    res.message = "no height map yet";
    return true;
  }
  TerrainMapInfo info;
  info.frame_id = map_frame_;
  info.origin = mapper_.origin();
  info.resolution_m = mapper_.resolutionM();
  info.stamp_s = last_stamp_.toSec();
  info.ground_level_m = mapper_.groundLevelM();
  try {
    res.files = saveTerrainMaps(path, mapper_.heights(), mapper_.cost(), info);
    res.success = true;
    res.message = "wrote " + std::to_string(res.files.size()) + " files";
    NODELET_INFO("terrain: saved %s_{height,cost}.{png,pfm} and %s.yaml", path.c_str(), path.c_str());
  } catch (const std::exception& e) {
    res.success = false;
    res.message = e.what();
  }
  return true;
}

bool TerrainNodelet::resetSrv(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  mapper_.clear();
  last_map_stamp_ = ros::Time();
  res.success = true;
  res.message = "height map cleared";
  return true;
}

void TerrainNodelet::diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const bool stale = updates_ == 0 || (ros::WallTime::now() - last_update_wall_).toSec() > 5.0;
  if (!last_problem_.empty())
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, last_problem_);
  else if (stale)
    stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, updates_ ? "no recent update" : "waiting for a cloud");
  else
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "mapping terrain");
  stat.add("clouds", clouds_);
  stat.add("updates", updates_);
  if (kZeroCopyAudit) stat.add("zero-copy clouds", zero_copy_clouds_);
  stat.add("last update ms", last_total_ms_);
  stat.add("latency from capture ms", latency_ms_);
  stat.add("last fuse ms", last_.fuse_ms);
  stat.add("last filter ms", last_.filter_ms);
  stat.add("last cost ms", last_.cost_ms);
  stat.add("last points", last_.points_in);
  stat.add("last points fused", last_.fused);
  stat.add("last points too steep or next to a riser", last_.steep);
  stat.add("last decimation", last_.decimation);
  stat.add("last step gap cells filled", last_.step_gaps_filled);
  stat.add("last holes filled", last_.holes_filled);
  stat.add("last speckle cells removed", last_.speckles_removed);
  stat.add("last rim cells removed", last_.rim_cells_removed);
  stat.add("last cells raised below steps", last_.cells_raised);
  stat.add("decimated clouds", decimated_);
  stat.add("dropped: empty", empty_);
  stat.add("dropped: layout", bad_layout_);
  stat.add("dropped: no transform", missing_tf_);
  stat.add("no sensor transform", no_sensor_tf_);
  stat.add("time jumps", time_jumps_);
  stat.add("repeated or out-of-order stamps dropped", stale_stamps_);
  addHandOverDiagnostics(worker_.stats(), worker_.errors(), stat);
  stat.add("errors sending the current map to a new subscriber", connect_errors_.load());
}

}  // namespace stm

PLUGINLIB_EXPORT_CLASS(stm::TerrainNodelet, nodelet::Nodelet)
