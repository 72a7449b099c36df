// Where x y z (and optionally the normals) lie in a PointCloud2, checked against the message's sizes in
// 64-bit arithmetic: width * point_step and (height - 1) * row_step wrap in 32 bits for crafted clouds (a
// 65536 x 4097 cloud with a 1 MB payload passed a 32-bit check and sent a reader through 268 M points).
#pragma once

#include <cstddef>
#include <string>

#include <sensor_msgs/PointCloud2.h>

namespace stm {

struct CloudLayout {
  size_t points = 0;           // width * height
  size_t xyz_offset = 0;       // byte offset of x in a point; y and z follow as float32
  bool has_normals = false;
  size_t normal_offset = 0;    // of normal_x, normal_y and normal_z following, when has_normals
};

// Fills *layout for a little-endian cloud whose x, y, z are consecutive float32 fields (rows not padded
// when height > 1) and whose data holds every point; else false with the reason in *why.
bool parseCloudLayout(const sensor_msgs::PointCloud2& cloud, CloudLayout* layout, std::string* why);

}  // namespace stm
