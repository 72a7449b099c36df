// PointCloud2 messages built straight from core buffers (one pass, no intermediate PCL cloud).
#pragma once

#include <functional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <sensor_msgs/PointCloud2.h>

namespace stm {

// A vertex map (CV_32FC3, NaN = none) with its normals (same size, or empty) as an organised cloud of
// every stride-th row and column (NaN points kept, is_dense false), fields x y z [normal_x normal_y normal_z].
sensor_msgs::PointCloud2Ptr surfaceCloud(const cv::Mat& vertices, const cv::Mat& normals, int stride);

// An unorganised xyz cloud of the points a visitor produces: for_each calls add(point) for each point.
sensor_msgs::PointCloud2Ptr pointCloud(size_t expected_points,
                                       const std::function<void(const std::function<void(const Eigen::Vector3f&)>&)>& for_each);

// A height map (CV_32FC1 metres, NaN = unknown; row y, column x) as an unorganised xyz cloud of its known
// cells, each at its cell's centre: (origin.x + (x + 0.5) cell_m, origin.y + (y + 0.5) cell_m, height).
sensor_msgs::PointCloud2Ptr heightMapCloud(const cv::Mat& heights, const Eigen::Vector2d& origin, double cell_m);

}  // namespace stm
