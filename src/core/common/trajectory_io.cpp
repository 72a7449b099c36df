#include "stereo_terrain_mapping/core/common/trajectory_io.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace stm {

void writeTumTrajectory(const std::string& path, const std::vector<StampedPose>& poses) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write trajectory " + path);
  out << "# t tx ty tz qx qy qz qw\n" << std::fixed;
  for (const StampedPose& p : poses) {
    const Eigen::Quaterniond q(p.pose.linear());
    const Eigen::Vector3d t = p.pose.translation();
    out << std::setprecision(6) << p.t << std::setprecision(9) << ' ' << t.x() << ' ' << t.y() << ' ' << t.z()
        << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
}

std::vector<StampedPose> readTumTrajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read trajectory " + path);
  std::vector<StampedPose> poses;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(ss >> t >> x >> y >> z >> qx >> qy >> qz >> qw))
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected 't tx ty tz qx qy qz qw'");
    StampedPose p;
    p.t = t;
    p.pose.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    p.pose.translation() = Eigen::Vector3d(x, y, z);
    poses.push_back(p);
  }
  return poses;
}

double trajectoryRmseFirstAligned(const std::vector<StampedPose>& estimate,
                                  const std::vector<StampedPose>& truth) {
  const size_t n = std::min(estimate.size(), truth.size());
  if (n == 0) return std::numeric_limits<double>::quiet_NaN();
  // T_align maps the estimate's frame into the truth's frame so that both start at the same pose.
  const Eigen::Isometry3d T_align = truth[0].pose * estimate[0].pose.inverse();
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d e = (T_align * estimate[i].pose).translation() - truth[i].pose.translation();
    sum += e.squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(n));
}

void matchByStamp(const std::vector<StampedPose>& estimate, const std::vector<StampedPose>& truth, double tolerance_s,
                  std::vector<StampedPose>* matched_estimate, std::vector<StampedPose>* matched_truth) {
  matched_estimate->clear();
  matched_truth->clear();
  size_t j = 0;
  for (const StampedPose& e : estimate) {
    while (j + 1 < truth.size() && std::fabs(truth[j + 1].t - e.t) <= std::fabs(truth[j].t - e.t)) ++j;
    if (j < truth.size() && std::fabs(truth[j].t - e.t) <= tolerance_s) {
      matched_estimate->push_back(e);
      matched_truth->push_back(truth[j]);
    }
  }
}

bool interpolatePose(const std::vector<StampedPose>& trajectory, double t, double max_gap_s, Eigen::Isometry3d* out) {
  if (trajectory.empty() || !std::isfinite(t) || t < trajectory.front().t || t > trajectory.back().t) return false;
  const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), t,
                                      [](const StampedPose& p, double time) { return p.t < time; });
  if (after->t == t) {
    *out = after->pose;
    return true;
  }
  const StampedPose& b = *after;
  const StampedPose& a = *(after - 1);  // t > front().t, so after is not the first sample
  if (b.t - a.t > max_gap_s) return false;
  const double s = (t - a.t) / (b.t - a.t);
  const Eigen::Quaterniond qa(a.pose.linear()), qb(b.pose.linear());
  out->linear() = qa.slerp(s, qb).normalized().toRotationMatrix();
  out->translation() = (1.0 - s) * a.pose.translation() + s * b.pose.translation();
  out->makeAffine();
  return true;
}

}  // namespace stm
