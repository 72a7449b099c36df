#include "stereo_terrain_mapping/ros/cloud_layout.h"

#include <cstdint>

namespace stm {

namespace {

// Three consecutive float32 fields named prefix + x, y, z inside the point, or false.
bool tripleAt(const sensor_msgs::PointCloud2& cloud, const std::string& prefix, size_t* offset) {
  const sensor_msgs::PointField *x = nullptr, *y = nullptr, *z = nullptr;
  for (const sensor_msgs::PointField& f : cloud.fields) {
    if (f.name == prefix + "x") x = &f;
    if (f.name == prefix + "y") y = &f;
    if (f.name == prefix + "z") z = &f;
  }
  if (!x || !y || !z) return false;
  const uint64_t ox = x->offset, oy = y->offset, oz = z->offset;
  if (x->datatype != sensor_msgs::PointField::FLOAT32 || y->datatype != sensor_msgs::PointField::FLOAT32 ||
      z->datatype != sensor_msgs::PointField::FLOAT32 || oy != ox + 4 || oz != ox + 8 ||
      static_cast<uint64_t>(cloud.point_step) < ox + 12)
    return false;
  *offset = static_cast<size_t>(ox);
  return true;
}

}  // namespace

bool parseCloudLayout(const sensor_msgs::PointCloud2& cloud, CloudLayout* layout, std::string* why) {
  size_t xyz = 0;
  if (!tripleAt(cloud, "", &xyz)) {
    *why = "no x, y and z as consecutive float32 fields inside the point";
    return false;
  }
  if (cloud.is_bigendian) {
    *why = "big-endian data";
    return false;
  }
  const uint64_t n = static_cast<uint64_t>(cloud.width) * cloud.height;
  const uint64_t row_bytes = static_cast<uint64_t>(cloud.width) * cloud.point_step;
  const uint64_t needed = (cloud.height ? static_cast<uint64_t>(cloud.height - 1) * cloud.row_step : 0) + row_bytes;
  if (cloud.row_step < row_bytes || cloud.data.size() < needed ||
      (cloud.height > 1 && cloud.row_step != row_bytes && n > 0)) {
    *why = "point_step, row_step and the data size disagree (or rows are padded): " + std::to_string(cloud.width) +
           " x " + std::to_string(cloud.height) + " points of " + std::to_string(cloud.point_step) +
           " bytes, row_step " + std::to_string(cloud.row_step) + ", " + std::to_string(cloud.data.size()) +
           " bytes of data";
    return false;
  }
  layout->points = static_cast<size_t>(n);
  layout->xyz_offset = xyz;
  layout->has_normals = tripleAt(cloud, "normal_", &layout->normal_offset);
  return true;
}

}  // namespace stm
