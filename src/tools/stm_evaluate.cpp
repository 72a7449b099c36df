// stm_evaluate: a ROS node for the demo and replays with ground truth. It compares what the pipeline
// publishes with the synthetic bag's ground truth, frame by frame, collects the nodelets' timings from
// /diagnostics, and on shutdown writes OUT/metrics.csv and OUT/summary.md, with the last height map and cost
// map scored against the scene and written as OUT/terrain_height.png and OUT/terrain_cost.png.
//
//   rosrun stereo_terrain_mapping stm_evaluate _out:=DIR _scene:=stairs _seed:=1
//
// A scene that is not one of the renderer's (_scene:=none, for a dataset's bag) leaves the terrain unscored.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Image.h>

#include "stereo_terrain_mapping/core/common/pfm_io.h"
#include "stereo_terrain_mapping/core/common/trajectory_io.h"
#include "stereo_terrain_mapping/core/synthetic/terrain_scene.h"
#include "stereo_terrain_mapping/core/terrain/terrain_files.h"
#include "stereo_terrain_mapping/core/terrain/terrain_metrics.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace {

struct FrameMetrics {
  double t = 0.0;
  double median_rel_depth_err = NAN;  // at 1-2 m
  double median_abs_depth_err_m = NAN;
  double density = 0.0;               // share of GT pixels at 1-2 m with a depth
};

template <typename T>
double medianInPlace(std::vector<T>& v) {  // reorders v
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double median(std::vector<double> v) { return medianInPlace(v); }

class Evaluator {
 public:
  // maps_from: the image stamp from which on the height and cost maps (2.5 MB each an update) are taken;
  // zero: from the start. The demo passes its bag's last half second: the evaluator scores only the last
  // map, and taking every map cost it 9 ms a frame, which it took from the pipeline it measures.
  Evaluator(ros::NodeHandle& nh, const std::string& out, const std::string& scene, int seed, const ros::Time& maps_from)
      : out_(out), scene_(scene), scene_type_(rendererScene(scene)), seed_(seed), nh_(nh), maps_from_(maps_from) {
    if (maps_from_.isZero()) subscribeMaps();
    // End-to-end latency: the wall time from a stereo image reaching the pipeline to the maps made from it
    // (the stamp travels along: depth, surface and maps keep the image's; height_map_info is the update's
    // first message, published whether or not anyone takes the maps).
    image_sub_ = nh.subscribe<sensor_msgs::Image>("stereo/left/image_raw", 20, [this](const sensor_msgs::ImageConstPtr& m) {
      image_wall_[m->header.stamp] = ros::WallTime::now().toSec();
      while (image_wall_.size() > 400) image_wall_.erase(image_wall_.begin());
      if (!maps_subscribed_ && m->header.stamp >= maps_from_) subscribeMaps();
    });
    info_sub_ = nh.subscribe<nav_msgs::MapMetaData>("terrain/height_map_info", 2, [this](const nav_msgs::MapMetaDataConstPtr& m) {
      const double now = ros::WallTime::now().toSec();
      map_arrivals_.push_back(now);
      const auto it = image_wall_.find(m->map_load_time);
      if (it != image_wall_.end()) latencies_ms_.push_back(1e3 * (now - it->second));
      ++terrain_updates_;
      info_ = m;
    });
    gt_sub_ = nh.subscribe<sensor_msgs::Image>("ground_truth/depth", 20, [this](const sensor_msgs::ImageConstPtr& m) {
      gt_[m->header.stamp] = m;
      match(m->header.stamp);
    });
    depth_sub_ = nh.subscribe<sensor_msgs::Image>("stereo/depth", 20, [this](const sensor_msgs::ImageConstPtr& m) {
      est_[m->header.stamp] = m;
      arrivals_.push_back(ros::WallTime::now().toSec());
      match(m->header.stamp);
    });
    pose_sub_ = nh.subscribe<geometry_msgs::PoseStamped>("mapping/pose", 50, [this](const geometry_msgs::PoseStampedConstPtr& m) {
      est_poses_.push_back({m->header.stamp.toSec(), stm::fromPoseMsg(m->pose)});
      pose_arrivals_.push_back(ros::WallTime::now().toSec());
    });
    gt_pose_sub_ = nh.subscribe<geometry_msgs::PoseStamped>("ground_truth/camera_pose", 50,
                                                            [this](const geometry_msgs::PoseStampedConstPtr& m) {
      gt_poses_.push_back({m->header.stamp.toSec(), stm::fromPoseMsg(m->pose)});
    });
    odom_sub_ = nh.subscribe<nav_msgs::Odometry>("mapping/odometry", 50, [this](const nav_msgs::OdometryConstPtr& m) {
      ++mapped_frames_;
      tracked_frames_ += m->pose.covariance[0] >= 0.0;
    });
    diag_sub_ = nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 50,
                                                               [this](const diagnostic_msgs::DiagnosticArrayConstPtr& m) {
      for (const auto& s : m->status)
        for (const auto& kv : s.values)
          if (kv.key == "last frame ms" || kv.key == "last update ms") {
            // 0 until a stage has done its first frame: at a fast replay the first diagnostics came
            // before the terrain's first map and pulled its median to 0 ms.
            const double ms = std::atof(kv.value.c_str());
            if (ms > 0.0) timings_[s.name].push_back(ms);
          }
    });
  }

  // The height and cost maps: the terrain nodelet sends its current ones to a new subscriber at once.
  void subscribeMaps() {
    maps_subscribed_ = true;
    height_sub_ = nh_.subscribe<sensor_msgs::Image>("terrain/height_map", 2, [this](const sensor_msgs::ImageConstPtr& m) {
      pending_height_ = m;
      takeMaps();
    });
    cost_sub_ = nh_.subscribe<sensor_msgs::Image>("terrain/cost_image", 2, [this](const sensor_msgs::ImageConstPtr& m) {
      pending_cost_ = m;
      takeMaps();
    });
  }

  // A height map and its costs of one update (same stamp), placed by the info of that update.
  void takeMaps() {
    if (pending_height_ && pending_cost_ && pending_height_->header.stamp == pending_cost_->header.stamp && info_ &&
        info_->map_load_time == pending_cost_->header.stamp) {
      height_ = pending_height_;
      cost_ = pending_cost_;
      terrain_info_ = *info_;
    }
  }

  void write() const {
    std::ofstream csv(out_ + "/metrics.csv");
    csv << "t,median_rel_depth_err_1_2m,median_abs_depth_err_m,density_1_2m\n";
    std::vector<double> rel, abs_err, dens;
    for (const FrameMetrics& f : frames_) {
      csv << f.t << ',' << f.median_rel_depth_err << ',' << f.median_abs_depth_err_m << ',' << f.density << '\n';
      if (std::isfinite(f.median_rel_depth_err)) rel.push_back(f.median_rel_depth_err);
      if (std::isfinite(f.median_abs_depth_err_m)) abs_err.push_back(f.median_abs_depth_err_m);
      dens.push_back(f.density);
    }
    double rate = NAN;
    if (arrivals_.size() > 2) rate = (arrivals_.size() - 1) / (arrivals_.back() - arrivals_.front());
    std::ofstream md(out_ + "/summary.md");
    md << "# stereo_terrain_mapping demo\n\n| what | value |\n|---|---|\n";
    md << "| depth frames evaluated | " << frames_.size() << " |\n";
    md << "| stereo/depth rate (wall clock) | " << rate << " Hz |\n";
    md << "| median relative depth error at 1-2 m | " << 100.0 * median(rel) << " % |\n";
    md << "| median absolute depth error at 1-2 m | " << 1000.0 * median(abs_err) << " mm |\n";
    md << "| depth density at 1-2 m | " << 100.0 * median(dens) << " % |\n";
    std::vector<stm::StampedPose> est_m, gt_m;
    stm::matchByStamp(est_poses_, gt_poses_, 1e-4, &est_m, &gt_m);
    md << "| mapping: frames taken, tracked | " << mapped_frames_ << ", " << tracked_frames_ << " |\n";
    md << "| mapping: camera ATE (first pose aligned) | "
       << (est_m.empty() ? NAN : 1000.0 * stm::trajectoryRmseFirstAligned(est_m, gt_m)) << " mm over "
       << est_m.size() << " poses |\n";
    for (const auto& t : timings_) md << "| " << t.first << ": median frame time | " << median(t.second) << " ms |\n";
    md << "| rates (wall clock): stereo/depth, mapping/pose, terrain maps | " << rate << ", " << wallRate(pose_arrivals_)
       << ", " << wallRate(map_arrivals_) << " Hz |\n";
    std::vector<double> lat = latencies_ms_;
    std::sort(lat.begin(), lat.end());
    md << "| end-to-end latency, image in to cost map out (median, 95 %) | "
       << (lat.empty() ? NAN : lat[lat.size() / 2]) << ", " << (lat.empty() ? NAN : lat[lat.size() * 95 / 100])
       << " ms over " << lat.size() << " maps (target: under 100 ms) |\n";
    writeTerrain(md, est_m, gt_m);
    writeTrajectoryCsv(est_m, gt_m);
    md << "| mapping: trajectory plot | trajectory.png (plot_report.py: top view, height and error over time, from trajectory.csv) |\n";
    md << "\nPer-frame figures: metrics.csv\n";
    md.close();
    writeReport();
  }

  // The renderer's scene of that name; none for any other (_scene:=none: a dataset's bag).
  static std::optional<stm::SceneType> rendererScene(const std::string& name) {
    try {
      return stm::sceneTypeFromString(name);
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }

  static double wallRate(const std::vector<double>& t) {
    return t.size() > 2 ? (t.size() - 1) / (t.back() - t.front()) : NAN;
  }

  // The estimated and true camera positions, first poses aligned, with their distance, for
  // plot_report.py (matplotlib) to draw: t_s, est_x/y/z, true_x/y/z, error (metres).
  void writeTrajectoryCsv(const std::vector<stm::StampedPose>& est_m, const std::vector<stm::StampedPose>& gt_m) const {
    if (est_m.size() < 2) return;
    const Eigen::Isometry3d align = gt_m.front().pose * est_m.front().pose.inverse();
    std::ofstream csv(out_ + "/trajectory.csv");
    csv << "t_s,est_x_m,est_y_m,est_z_m,true_x_m,true_y_m,true_z_m,error_m\n";
    csv.precision(9);
    for (std::size_t i = 0; i < est_m.size(); ++i) {
      const Eigen::Vector3d e = (align * est_m[i].pose).translation(), g = gt_m[i].pose.translation();
      csv << est_m[i].t - est_m.front().t << ',' << e.x() << ',' << e.y() << ',' << e.z() << ',' << g.x() << ','
          << g.y() << ',' << g.z() << ',' << (e - g).norm() << '\n';
    }
  }

  // report.md: the summary's table with the images inline, for a browser or any Markdown viewer.
  void writeReport() const {
    std::ifstream in(out_ + "/summary.md");
    std::ofstream md(out_ + "/report.md");
    md << "# stereo_terrain_mapping: demo report\n\n";
    if (scene_type_)
      md << "Synthetic " << scene_ << " sequence (seed " << seed_ << ") replayed through the pipeline's nodelets "
         << "(static_tf, stereo, kinfu, terrain) in one manager, scored against the renderer's ground truth.\n\n";
    else  // a dataset's bag (stm_dataset_to_bag): its camera poses, where it has them; no scene for the terrain
      md << "A recorded sequence replayed through the pipeline's nodelets in one manager; the camera's track scored "
         << "against the bag's ground_truth/camera_pose where it has one, the terrain not scored (scene '" << scene_
         << "').\n\n";
    md << "| height map | cost map | height error |\n|---|---|---|\n";
    md << "| ![height](terrain_height.png) | ![cost](terrain_cost.png) | ![error](terrain_error.png) |\n\n";
    md << "![trajectory](trajectory.png)\n\n";
    std::string line;
    bool first = true;
    while (std::getline(in, line)) {
      if (first && line.rfind("# ", 0) == 0) {  // the summary's own title
        first = false;
        md << "## Figures\n";
        continue;
      }
      md << line << '\n';
    }
  }

  // The last height map against the scene: map placed in the scene by the first pose pair (the mapping
  // starts from tf, so its first pose is exact), judged within 2 m of the camera.
  void writeTerrain(std::ofstream& md, const std::vector<stm::StampedPose>& est_m,
                    const std::vector<stm::StampedPose>& gt_m) const {
    md << "| terrain: map updates | " << terrain_updates_ << " |\n";
    if (!height_ || !cost_ || est_m.empty()) return;
    const cv::Mat h = cv_bridge::toCvShare(height_, "32FC1")->image, c = cv_bridge::toCvShare(cost_, "32FC1")->image;
    // The maps as data (PFM, NaN unknown) and their grid, for plot_report.py to draw with axes and colour bars.
    stm::writePfm(out_ + "/terrain_height.pfm", h);
    stm::writePfm(out_ + "/terrain_cost.pfm", c);
    std::ofstream(out_ + "/terrain_grid.csv") << "origin_x_m,origin_y_m,resolution_m\n" << terrain_info_.origin.position.x
                                              << ',' << terrain_info_.origin.position.y << ',' << terrain_info_.resolution << '\n';
    md << "| terrain: maps | terrain_height.png, terrain_cost.png (plot_report.py, from the PFM files) |\n";
    if (!scene_type_) return;
    stm::SceneConfig sc;
    sc.type = *scene_type_;
    sc.seed = static_cast<uint32_t>(seed_);
    const stm::TerrainScene scene(sc);
    const Eigen::Isometry3d T_world_map = gt_m.front().pose * est_m.front().pose.inverse();
    Eigen::Vector2d camera_xy = est_m.back().pose.translation().head<2>();
    for (const auto& e : est_m)
      if (std::fabs(e.t - height_->header.stamp.toSec()) < 1e-4) camera_xy = e.pose.translation().head<2>();
    const stm::TerrainMetrics m = stm::evaluateTerrain(
        [&scene](double x, double y) { return scene.height(x, y); }, T_world_map, h, h, c,
        Eigen::Vector2d(terrain_info_.origin.position.x, terrain_info_.origin.position.y), terrain_info_.resolution,
        camera_xy);
    // The signed error of every known cell (m, NaN unknown), for plot_report.py.
    cv::Mat err(h.size(), CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
    for (int iy = 0; iy < h.rows; ++iy)
      for (int ix = 0; ix < h.cols; ++ix) {
        const float z = h.at<float>(iy, ix);
        if (std::isnan(z)) continue;
        const Eigen::Vector3d p = T_world_map * Eigen::Vector3d(terrain_info_.origin.position.x + (ix + 0.5) * terrain_info_.resolution,
                                                                terrain_info_.origin.position.y + (iy + 0.5) * terrain_info_.resolution, z);
        err.at<float>(iy, ix) = static_cast<float>(p.z() - scene.height(p.x(), p.y()));
      }
    stm::writePfm(out_ + "/terrain_error.pfm", err);
    md << "| terrain: error map | terrain_error.png (plot_report.py, from terrain_error.pfm) |\n";
    md << "| terrain: height RMSE within 2 m (all cells; off the edges' 1 cm band) | " << 1000.0 * m.height_rmse_m
       << " mm; " << 1000.0 * m.height_rmse_off_edges_m << " mm over " << m.observed_cells << " cells |\n";
    md << "| terrain: height bias (mean error; the mapping's drift shows here) | " << 1000.0 * m.height_bias_m
       << " mm |\n";
    if (m.edge_samples > 0)
      md << "| terrain: step edges placed (mean, max) | " << 1000.0 * m.edge_mean_error_m << " mm, "
         << 1000.0 * m.edge_max_error_m << " mm over " << m.edge_samples << " crossings |\n";
    else  // zeros would read as perfect placement
      md << "| terrain: step edges placed | not measured: no step edge with flat ground on both sides in the final map |\n";
    md << "| terrain: edge cells costed >= 80 | " << 100.0 * m.edge_cost_fraction_80 << " % of " << m.edge_cells
       << " (lowest " << m.edge_min_cost << ") |\n";
    md << "| terrain: tread cells costed < 20 | " << 100.0 * m.tread_cost_fraction_20 << " % of " << m.tread_cells
       << " (highest " << m.tread_max_cost << ") |\n";
  }

 private:
  void match(const ros::Time& t) {
    const auto e = est_.find(t), g = gt_.find(t);
    if (e == est_.end() || g == gt_.end()) return;
    const cv::Mat z = cv_bridge::toCvShare(e->second)->image, zt = cv_bridge::toCvShare(g->second)->image;
    FrameMetrics f;
    f.t = t.toSec();
    if (z.size() != zt.size() || z.type() != CV_32FC1 || zt.type() != CV_32FC1) return;
    // Density over every pixel; the error medians over every second pixel and row (~55k pixels at 1-2 m:
    // their sampling error is far below the 0.01 % they are printed to, and the full sort took the
    // evaluator 8 ms a frame away from the pipeline it measures).
    std::vector<float>& rel = rel_scratch_;
    std::vector<float>& abs_err = abs_scratch_;
    rel.clear();
    abs_err.clear();
    int gt = 0, measured = 0;
    for (int v = 0; v < zt.rows; ++v) {
      const float* zg_row = zt.ptr<float>(v);
      const float* ze_row = z.ptr<float>(v);
      for (int u = 0; u < zt.cols; ++u) {
        const float zg = zg_row[u];
        if (!(zg >= 1.0f && zg <= 2.0f)) continue;
        ++gt;
        const float ze = ze_row[u];
        if (!std::isfinite(ze)) continue;
        ++measured;
        if ((u | v) & 1) continue;
        rel.push_back(std::abs(ze - zg) / zg);
        abs_err.push_back(std::abs(ze - zg));
      }
    }
    f.median_rel_depth_err = medianInPlace(rel);
    f.median_abs_depth_err_m = medianInPlace(abs_err);
    f.density = gt > 0 ? static_cast<double>(measured) / gt : 0.0;
    frames_.push_back(f);
    est_.erase(e);
    gt_.erase(g);
    if (frames_.size() % 30 == 0) {
      ROS_INFO("stm_evaluate: %zu frames, last median depth error %.2f %%", frames_.size(), 100.0 * f.median_rel_depth_err);
      // One line a progress file for the demo script to show while the replay runs.
      std::ofstream(out_ + "/progress.txt") << frames_.size() << " frames replayed, " << terrain_updates_
                                             << " terrain updates\n";
    }
  }

  std::string out_, scene_;
  std::optional<stm::SceneType> scene_type_;
  int seed_ = 1;
  ros::NodeHandle nh_;
  ros::Time maps_from_;
  bool maps_subscribed_ = false;
  ros::Subscriber height_sub_, cost_sub_, info_sub_, image_sub_;
  std::map<ros::Time, double> image_wall_;
  std::vector<double> latencies_ms_, map_arrivals_, pose_arrivals_;
  sensor_msgs::ImageConstPtr pending_height_, pending_cost_, height_, cost_;
  nav_msgs::MapMetaDataConstPtr info_;
  nav_msgs::MapMetaData terrain_info_;
  int terrain_updates_ = 0;
  ros::Subscriber gt_sub_, depth_sub_, diag_sub_, pose_sub_, gt_pose_sub_, odom_sub_;
  std::vector<stm::StampedPose> est_poses_, gt_poses_;
  int mapped_frames_ = 0, tracked_frames_ = 0;
  std::map<ros::Time, sensor_msgs::ImageConstPtr> gt_, est_;
  std::vector<FrameMetrics> frames_;
  std::vector<float> rel_scratch_, abs_scratch_;  // match()'s, kept: no page faults a frame
  std::vector<double> arrivals_;
  std::map<std::string, std::vector<double>> timings_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "stm_evaluate");
  ros::NodeHandle nh, pnh("~");
  std::string out, scene;
  pnh.param<std::string>("out", out, ".");
  pnh.param<std::string>("scene", scene, "stairs");
  int seed = 1;
  pnh.param("seed", seed, 1);
  // ~bag (optional): the replayed bag. Its last left image stamp less ~maps_tail (s) is where the evaluator
  // starts taking the height and cost maps; without it, from the start.
  std::string bag_path;
  pnh.param<std::string>("bag", bag_path, "");
  double tail_s = 0.5;
  pnh.param("maps_tail", tail_s, 0.5);
  ros::Time maps_from;
  if (!bag_path.empty()) {
    try {
      rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
      const std::vector<std::string> topics{"stereo/left/image_raw", "/stereo/left/image_raw"};
      rosbag::View all(bag, rosbag::TopicQuery(topics));
      if (all.size() > 0) {
        // The header stamps of the last second's images (bag time and stamps may differ).
        const ros::Time end = all.getEndTime();
        rosbag::View last(bag, rosbag::TopicQuery(topics), end - ros::Duration(std::min(1.0, end.toSec())), end);
        for (const rosbag::MessageInstance& mi : last)
          if (const sensor_msgs::ImageConstPtr m = mi.instantiate<sensor_msgs::Image>())
            maps_from = std::max(maps_from, m->header.stamp);
        if (!maps_from.isZero()) maps_from -= ros::Duration(std::min(tail_s, maps_from.toSec()));
      }
    } catch (const std::exception& e) {
      ROS_WARN("stm_evaluate: cannot read ~bag %s (%s): taking every map", bag_path.c_str(), e.what());
      maps_from = ros::Time();
    }
  }
  Evaluator evaluator(nh, out, scene, seed, maps_from);
  ros::spin();  // until roslaunch ends the replay (SIGINT)
  evaluator.write();
  std::printf("stm_evaluate: wrote %s/summary.md and report.md\n", out.c_str());
  return 0;
}
