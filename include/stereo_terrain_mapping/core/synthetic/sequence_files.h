// The synthetic sequence's files on disk ("stm" layout), written by stm_synth and read by the dataset tools:
//   left/NNNNNN.png, right/NNNNNN.png     rectified 8-bit images
//   depth/NNNNNN.pfm                      ground-truth depth of the left camera, metres, +inf unknown
//   disparity/NNNNNN.pfm                  ground-truth disparity, pixels (x_right = x_left - d)
//   camera_poses.txt                      TUM lines, T_map_left (camera_left_optical_frame in map)
//   camera.yaml                           intrinsics and baseline
//   height_map.pfm, height_map.yaml       terrain height in map at 5 mm, origin and resolution
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"

namespace stm {

std::string frameFileName(const std::string& dir, const std::string& sub, int k, const std::string& ext);

// Creates dir and its per-frame subfolders; throws std::runtime_error when it cannot.
void prepareSequenceDir(const std::string& dir);

void writeCameraYaml(const std::string& path, const StereoCamera& camera, double rate_hz, int num_frames);
// Reads what writeCameraYaml wrote (flat "key: value" lines). Throws std::runtime_error when incomplete.
StereoCamera readCameraYaml(const std::string& path, double* rate_hz = nullptr, int* num_frames = nullptr);

struct GridGeometry {
  double origin_x_m = 0.0;  // map coordinates of the grid's corner (cell (0,0)'s outer corner)
  double origin_y_m = 0.0;
  double resolution_m = 0.005;
  int cols = 0;  // along x
  int rows = 0;  // along y
};
void writeGridYaml(const std::string& path, const GridGeometry& grid, const std::string& frame_id);
GridGeometry readGridYaml(const std::string& path);

}  // namespace stm
