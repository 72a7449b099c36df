// The clouds built straight from core buffers, read back with sensor_msgs' iterators as a subscriber would:
// the height map's known cells at their centres (unknown ones left out), the organised surface cloud with its
// NaN points kept.
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include "stereo_terrain_mapping/ros/point_clouds.h"

namespace stm {
namespace {

TEST(PointClouds, HeightMapCellsAtTheirCentres) {
  cv::Mat heights(3, 4, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  heights.at<float>(0, 0) = 0.10f;  // row y = 0, column x = 0
  heights.at<float>(2, 3) = -0.05f;
  heights.at<float>(1, 2) = 0.0f;
  const sensor_msgs::PointCloud2Ptr cloud = heightMapCloud(heights, Eigen::Vector2d(-1.0, 2.0), 0.005);
  ASSERT_EQ(cloud->height, 1u);
  ASSERT_EQ(cloud->width, 3u);
  EXPECT_TRUE(cloud->is_dense);
  EXPECT_EQ(cloud->data.size(), static_cast<size_t>(cloud->width) * cloud->point_step);
  std::vector<Eigen::Vector3f> got;
  for (sensor_msgs::PointCloud2ConstIterator<float> x(*cloud, "x"), y(*cloud, "y"), z(*cloud, "z"); x != x.end();
       ++x, ++y, ++z)
    got.emplace_back(*x, *y, *z);
  ASSERT_EQ(got.size(), 3u);
  // Row-major order: (x 0, y 0), (x 2, y 1), (x 3, y 2).
  EXPECT_NEAR(got[0].x(), -1.0 + 0.0025, 1e-6);
  EXPECT_NEAR(got[0].y(), 2.0 + 0.0025, 1e-6);
  EXPECT_FLOAT_EQ(got[0].z(), 0.10f);
  EXPECT_NEAR(got[1].x(), -1.0 + 2.5 * 0.005, 1e-6);
  EXPECT_NEAR(got[1].y(), 2.0 + 1.5 * 0.005, 1e-6);
  EXPECT_FLOAT_EQ(got[1].z(), 0.0f);
  EXPECT_NEAR(got[2].x(), -1.0 + 3.5 * 0.005, 1e-6);
  EXPECT_NEAR(got[2].y(), 2.0 + 2.5 * 0.005, 1e-6);
  EXPECT_FLOAT_EQ(got[2].z(), -0.05f);
}

TEST(PointClouds, EmptyAndAllUnknownHeightMapsGiveEmptyClouds) {
  EXPECT_EQ(heightMapCloud(cv::Mat(), Eigen::Vector2d::Zero(), 0.005)->width, 0u);
  const cv::Mat unknown(5, 5, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  const sensor_msgs::PointCloud2Ptr cloud = heightMapCloud(unknown, Eigen::Vector2d::Zero(), 0.005);
  EXPECT_EQ(cloud->width, 0u);
  EXPECT_TRUE(cloud->data.empty());
}

TEST(PointClouds, SurfaceCloudKeepsItsGridAndNaNPoints) {
  cv::Mat vertices(4, 6, CV_32FC3, cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()));
  vertices.at<cv::Vec3f>(2, 4) = cv::Vec3f(0.1f, 0.2f, 1.5f);
  const sensor_msgs::PointCloud2Ptr cloud = surfaceCloud(vertices, cv::Mat(), 2);
  ASSERT_EQ(cloud->height, 2u);
  ASSERT_EQ(cloud->width, 3u);
  EXPECT_FALSE(cloud->is_dense);
  sensor_msgs::PointCloud2ConstIterator<float> z(*cloud, "z");
  int finite = 0;
  for (int i = 0; z != z.end(); ++z, ++i)
    if (std::isfinite(*z)) {
      ++finite;
      EXPECT_EQ(i, 1 * 3 + 2) << "row 2 / stride 2, column 4 / stride 2";
      EXPECT_FLOAT_EQ(*z, 1.5f);
    }
  EXPECT_EQ(finite, 1);
}

}  // namespace
}  // namespace stm
