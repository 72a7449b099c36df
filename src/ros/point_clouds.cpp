#include "stereo_terrain_mapping/ros/point_clouds.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <boost/make_shared.hpp>
#include <sensor_msgs/point_cloud2_iterator.h>

namespace stm {

sensor_msgs::PointCloud2Ptr surfaceCloud(const cv::Mat& vertices, const cv::Mat& normals, int stride) {
  stride = std::max(1, stride);
  const bool with_normals = !normals.empty() && normals.size() == vertices.size();
  const int rows = (vertices.rows + stride - 1) / stride, cols = (vertices.cols + stride - 1) / stride;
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
  // Organised (one point per sampled pixel, NaN where the ray missed): the terrain stage reads which
  // points neighbour which in the image.
  mod.resize(static_cast<size_t>(rows) * cols);
  cloud->height = static_cast<uint32_t>(rows);
  cloud->width = static_cast<uint32_t>(cols);
  cloud->row_step = static_cast<uint32_t>(static_cast<uint64_t>(cloud->width) * cloud->point_step);  // our own sizes: fits
  cloud->is_dense = false;
  float* out = reinterpret_cast<float*>(cloud->data.data());
  const int floats = static_cast<int>(cloud->point_step / sizeof(float));
  for (int v = 0; v < vertices.rows; v += stride) {
    const cv::Vec3f* p = vertices.ptr<cv::Vec3f>(v);
    const cv::Vec3f* nn = with_normals ? normals.ptr<cv::Vec3f>(v) : nullptr;
    for (int u = 0; u < vertices.cols; u += stride) {
      // A vertex without a normal (at a depth edge) gets NaN normals: still a valid point.
      for (int k = 0; k < 3; ++k) out[k] = p[u][k];
      if (nn)
        for (int k = 0; k < 3; ++k) out[3 + k] = nn[u][k];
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

sensor_msgs::PointCloud2Ptr heightMapCloud(const cv::Mat& heights, const Eigen::Vector2d& origin, double cell_m) {
  CV_Assert(heights.empty() || heights.type() == CV_32FC1);
  return pointCloud(heights.total(), [&](const std::function<void(const Eigen::Vector3f&)>& add) {
    for (int y = 0; y < heights.rows; ++y) {
      const float* h = heights.ptr<float>(y);
      for (int x = 0; x < heights.cols; ++x)
        if (!std::isnan(h[x]))
          add(Eigen::Vector3f(static_cast<float>(origin.x() + (x + 0.5) * cell_m),
                              static_cast<float>(origin.y() + (y + 0.5) * cell_m), h[x]));
    }
  });
}

}  // namespace stm
