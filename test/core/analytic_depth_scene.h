// Exact depth maps of a few primitives, for the fusion tests: planes and spheres, intersected per pixel.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"

namespace stm {
namespace test {

struct Plane {
  Eigen::Vector3d normal;  // unit
  double offset;           // points p with normal . p = offset
};
struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

struct AnalyticScene {
  std::vector<Plane> planes;
  std::vector<Sphere> spheres;

  // Distance along a unit ray to the first surface, or +inf.
  double intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Plane& p : planes) {
      const double den = p.normal.dot(d);
      if (std::fabs(den) < 1e-12) continue;
      const double t = (p.offset - p.normal.dot(o)) / den;
      if (t > 1e-6 && t < best) best = t;
    }
    for (const Sphere& s : spheres) {
      const Eigen::Vector3d oc = o - s.centre;
      const double b = oc.dot(d), c = oc.squaredNorm() - s.radius * s.radius;
      const double disc = b * b - c;
      if (disc < 0.0) continue;
      const double t = -b - std::sqrt(disc);
      if (t > 1e-6 && t < best) best = t;
    }
    return best;
  }

  // Signed distance of a point to the nearest surface, positive in front (outside spheres, on the side of
  // each plane the camera sees: the planes' normals point towards the camera).
  double signedDistance(const Eigen::Vector3d& p) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Plane& pl : planes) {
      const double d = pl.normal.dot(p) - pl.offset;
      if (std::fabs(d) < std::fabs(best)) best = d;
    }
    for (const Sphere& s : spheres) {
      const double d = (p - s.centre).norm() - s.radius;
      if (std::fabs(d) < std::fabs(best)) best = d;
    }
    return best;
  }

  // Optical-z depth (CV_32FC1, 0 where nothing is hit or beyond max_depth_m) seen from T_world_camera.
  cv::Mat render(const PinholeCamera& cam, const Eigen::Isometry3d& T_world_camera, double max_depth_m = 10.0) const {
    cv::Mat depth(cam.height, cam.width, CV_32FC1, cv::Scalar(0.0f));
    const Eigen::Vector3d o = T_world_camera.translation();
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u) {
        const Eigen::Vector3d ray = cam.ray(u, v);
        const double t = intersect(o, T_world_camera.linear() * ray.normalized());
        const double z = t / ray.norm();
        if (std::isfinite(t) && z <= max_depth_m) depth.at<float>(v, u) = static_cast<float>(z);
      }
    return depth;
  }
};

// A corner of a room with a ball in it, seen by a camera at the origin looking along +z (y down): a floor,
// a back wall and a side wall constrain all six degrees of freedom.
inline AnalyticScene roomCornerScene() {
  AnalyticScene s;
  s.planes.push_back({Eigen::Vector3d(0, -1, 0), -0.9});          // floor y = 0.9
  s.planes.push_back({Eigen::Vector3d(0, 0, -1), -2.6});          // back wall z = 2.6
  s.planes.push_back({Eigen::Vector3d(1, 0, 0), -1.1});           // left wall x = -1.1
  s.spheres.push_back({Eigen::Vector3d(0.35, 0.3, 1.9), 0.3});
  return s;
}

}  // namespace test
}  // namespace stm
