// stm_evaluate: a ROS node for the demo and replays with ground truth. It compares what the pipeline
// publishes with the synthetic bag's ground truth, frame by frame, collects the nodelets' timings from
// /diagnostics, and on shutdown writes OUT/metrics.csv and OUT/summary.md.
//
//   rosrun stereo_terrain_mapping stm_evaluate _out:=DIR
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include "stereo_terrain_mapping/core/common/trajectory_io.h"
#include "stereo_terrain_mapping/ros/conversions.h"

namespace {

struct FrameMetrics {
  double t = 0.0;
  double median_rel_depth_err = NAN;  // at 1-2 m
  double median_abs_depth_err_m = NAN;
  double density = 0.0;               // share of GT pixels at 1-2 m with a depth
};

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

class Evaluator {
 public:
  explicit Evaluator(ros::NodeHandle& nh, const std::string& out) : out_(out) {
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
          if (kv.key == "last frame ms") timings_[s.name].push_back(std::atof(kv.value.c_str()));
    });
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
    md << "\nPer-frame figures: metrics.csv\n";
  }

 private:
  void match(const ros::Time& t) {
    const auto e = est_.find(t), g = gt_.find(t);
    if (e == est_.end() || g == gt_.end()) return;
    const cv::Mat z = cv_bridge::toCvShare(e->second)->image, zt = cv_bridge::toCvShare(g->second)->image;
    FrameMetrics f;
    f.t = t.toSec();
    std::vector<double> rel, abs_err;
    int gt = 0;
    for (int v = 0; v < zt.rows; ++v)
      for (int u = 0; u < zt.cols; ++u) {
        const float zg = zt.at<float>(v, u);
        if (!(zg >= 1.0f && zg <= 2.0f)) continue;
        ++gt;
        const float ze = z.at<float>(v, u);
        if (!std::isfinite(ze)) continue;
        rel.push_back(std::abs(ze - zg) / zg);
        abs_err.push_back(std::abs(ze - zg));
      }
    f.median_rel_depth_err = median(rel);
    f.median_abs_depth_err_m = median(abs_err);
    f.density = gt > 0 ? static_cast<double>(rel.size()) / gt : 0.0;
    frames_.push_back(f);
    est_.erase(e);
    gt_.erase(g);
    if (frames_.size() % 30 == 0)
      ROS_INFO("stm_evaluate: %zu frames, last median depth error %.2f %%", frames_.size(), 100.0 * f.median_rel_depth_err);
  }

  std::string out_;
  ros::Subscriber gt_sub_, depth_sub_, diag_sub_, pose_sub_, gt_pose_sub_, odom_sub_;
  std::vector<stm::StampedPose> est_poses_, gt_poses_;
  int mapped_frames_ = 0, tracked_frames_ = 0;
  std::map<ros::Time, sensor_msgs::ImageConstPtr> gt_, est_;
  std::vector<FrameMetrics> frames_;
  std::vector<double> arrivals_;
  std::map<std::string, std::vector<double>> timings_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "stm_evaluate");
  ros::NodeHandle nh, pnh("~");
  std::string out;
  pnh.param<std::string>("out", out, ".");
  Evaluator evaluator(nh, out);
  ros::spin();  // until roslaunch ends the replay (SIGINT)
  evaluator.write();
  std::printf("stm_evaluate: wrote %s/summary.md\n", out.c_str());
  return 0;
}
