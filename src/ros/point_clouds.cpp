#include "stereo_terrain_mapping/ros/point_clouds.h"

#include <cmath>
#include <cstring>

#include <boost/make_shared.hpp>
#include <sensor_msgs/point_cloud2_iterator.h>

namespace stm {

sensor_msgs::PointCloud2Ptr surfaceCloud(const cv::Mat& vertices, const cv::Mat& normals, int stride) {
  stride = std::max(1, stride);
  const bool with_normals = !normals.empty() && normals.size() == vertices.size();
  size_t n = 0;
  for (int v = 0; v < vertices.rows; v += stride) {
    const cv::Vec3f* p = vertices.ptr<cv::Vec3f>(v);
    for (int u = 0; u < vertices.cols; u += stride) n += !std::isnan(p[u][0]);
  }
  auto cloud = boost::make_shared<sensor_msgs::PointCloud2>();
  sensor_msgs::PointCloud2Modifier mod(*cloud);
  if (with_normals) {
    mod.setPointCloud2Fields(6, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32,
                             "z", 1, sensor_msgs::PointField::FLOAT32, "normal_x", 1, sensor_msgs::PointField::FLOAT32,
                             "normal_y", 1, sensor_msgs::PointField::FLOAT32, "normal_z", 1,
                             sensor_msgs::PointField::FLOAT32);
  } else {
    mod.setPointCloud2FieldsByString(1, "xyz");
  }
  mod.resize(n);
  cloud->height = 1;
  cloud->width = static_cast<uint32_t>(n);
  cloud->is_dense = true;
  float* out = reinterpret_cast<float*>(cloud->data.data());
  const int floats = static_cast<int>(cloud->point_step / sizeof(float));
  for (int v = 0; v < vertices.rows; v += stride) {
    const cv::Vec3f* p = vertices.ptr<cv::Vec3f>(v);
    const cv::Vec3f* nn = with_normals ? normals.ptr<cv::Vec3f>(v) : nullptr;
    for (int u = 0; u < vertices.cols; u += stride) {
      if (std::isnan(p[u][0])) continue;
      out[0] = p[u][0];
      out[1] = p[u][1];
      out[2] = p[u][2];
      if (nn) {
        // A vertex without a normal (at a depth edge) gets NaN normals: still a valid point.
        out[3] = nn[u][0];
        out[4] = nn[u][1];
        out[5] = nn[u][2];
      }
      out += floats;
    }
  }
  return cloud;
}

sensor_msgs::PointCloud2Ptr pointCloud(
    size_t expected_points, const std::function<void(const std::function<void(const Eigen::Vector3f&)>&)>& for_each) {
  std::vector<float> xyz;
  xyz.reserve(3 * expected_points);
  for_each([&xyz](const Eigen::Vector3f& p) { xyz.insert(xyz.end(), {p.x(), p.y(), p.z()}); });
  auto cloud = boost::make_shared<sensor_msgs::PointCloud2>();
  sensor_msgs::PointCloud2Modifier mod(*cloud);
  mod.setPointCloud2FieldsByString(1, "xyz");
  mod.resize(xyz.size() / 3);
  cloud->height = 1;
  cloud->width = static_cast<uint32_t>(xyz.size() / 3);
  cloud->is_dense = true;
  // xyz fields with no padding: point_step is 16 bytes (PCL's layout), so copy point by point.
  for (size_t i = 0; i < xyz.size() / 3; ++i)
    std::memcpy(&cloud->data[i * cloud->point_step], &xyz[3 * i], 3 * sizeof(float));
  return cloud;
}

}  // namespace stm
