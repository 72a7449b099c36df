// Ray casting the TSDF volume: the model's surface as seen from a pose, for the next frame's ICP and for
// the published surface.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"
#include "stereo_terrain_mapping/core/fusion/tsdf_volume.h"

namespace stm {

struct RaycastStats {
  int hits = 0;          // pixels with a surface
  int hinted = 0;        // of those, found inside the window around the hint
  int full_marches = 0;  // rays marched from the near limit (no hint, or the hint's window failed)
};

// Casts one ray per pixel and writes the first zero crossing from positive to negative (trilinear
// interpolation of the two samples around it) as world-frame vertices; normals from the vertex map, facing
// the camera. Empty space is crossed a brick at a time.
//
// depth_hint_m (CV_32FC1, optional): where a pixel has a depth (the frame just integrated), the ray first
// searches a few truncation distances around it; only when that fails does it march from min_depth_m. This
// cuts the samples per ray about tenfold. A pixel with no hint takes the row's last hint up to 8 px back.
// With skip_unhinted, a ray whose search around its hint fails (or that has none) is left empty instead of
// marched from min_depth_m.
RaycastStats raycastVolume(const TsdfVolume& volume, const PinholeCamera& camera,
                           const Eigen::Isometry3d& T_world_camera, const cv::Mat& depth_hint_m,
                           double min_depth_m, double max_depth_m, cv::Mat* vertices_world, cv::Mat* normals_world,
                           bool skip_unhinted = true);

}  // namespace stm
