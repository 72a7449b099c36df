// PointCloud2 layout parsing: the mapping's own surface cloud is read, and crafted sizes that wrap in 32-bit
// arithmetic (issue 20's 65536 x 4097 cloud with 1 MB of data), fields outside the point, other types and
// padded rows are refused with the reason.
#include <string>

#include <gtest/gtest.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include "stereo_terrain_mapping/ros/cloud_layout.h"

namespace stm {
namespace {

sensor_msgs::PointCloud2 xyzCloud(uint32_t width, uint32_t height) {
  sensor_msgs::PointCloud2 c;
  c.width = width;
  c.height = height;
  sensor_msgs::PointCloud2Modifier mod(c);
  mod.setPointCloud2FieldsByString(1, "xyz");
  mod.resize(static_cast<size_t>(width) * height);
  c.width = width;
  c.height = height;
  c.row_step = width * c.point_step;
  return c;
}

TEST(CloudLayout, ReadsXyzAndNormals) {
  sensor_msgs::PointCloud2 c = xyzCloud(4, 3);
  CloudLayout layout;
  std::string why;
  ASSERT_TRUE(parseCloudLayout(c, &layout, &why)) << why;
  EXPECT_EQ(layout.points, 12u);
  EXPECT_EQ(layout.xyz_offset, 0u);
  EXPECT_FALSE(layout.has_normals);
  sensor_msgs::PointCloud2 n;
  sensor_msgs::PointCloud2Modifier mod(n);
  mod.setPointCloud2Fields(6, "x", 1, sensor_msgs::PointField::FLOAT32, "y", 1, sensor_msgs::PointField::FLOAT32,
                           "z", 1, sensor_msgs::PointField::FLOAT32, "normal_x", 1, sensor_msgs::PointField::FLOAT32,
                           "normal_y", 1, sensor_msgs::PointField::FLOAT32, "normal_z", 1,
                           sensor_msgs::PointField::FLOAT32);
  mod.resize(10);
  ASSERT_TRUE(parseCloudLayout(n, &layout, &why)) << why;
  EXPECT_TRUE(layout.has_normals);
  EXPECT_EQ(layout.normal_offset, 12u);
}

TEST(CloudLayout, RefusesSizesThatWrapIn32Bits) {
  // The cloud: 65536 x 4097 points of 16 bytes, row_step 1 MiB, 1 MB of data. In 32 bits
  // (height - 1) * row_step is 4096 * 2^20 = 2^32 = 0, and the check passed.
  sensor_msgs::PointCloud2 c = xyzCloud(1, 1);
  c.width = 65536;
  c.height = 4097;
  c.point_step = 16;
  c.row_step = 1048576;
  c.data.assign(1000000, 0);
  CloudLayout layout;
  std::string why;
  EXPECT_FALSE(parseCloudLayout(c, &layout, &why));
  EXPECT_NE(why.find("data size"), std::string::npos) << why;
  // width * point_step wrapping to 0 on its own.
  c.width = 1u << 28;
  c.height = 1;
  c.row_step = 0;
  EXPECT_FALSE(parseCloudLayout(c, &layout, &why));
}

TEST(CloudLayout, RefusesFieldsOutsideThePointOtherTypesAndPaddedRows) {
  CloudLayout layout;
  std::string why;
  sensor_msgs::PointCloud2 c = xyzCloud(4, 2);
  c.fields[0].offset = 0xFFFFFFFC;  // x + 4 wraps to 0 in 32 bits
  c.fields[1].offset = 0;
  c.fields[2].offset = 4;
  EXPECT_FALSE(parseCloudLayout(c, &layout, &why));
  c = xyzCloud(4, 2);
  c.point_step = 8;  // z would lie outside the point
  EXPECT_FALSE(parseCloudLayout(c, &layout, &why));
  c = xyzCloud(4, 2);
  c.fields[1].datatype = sensor_msgs::PointField::FLOAT64;
  EXPECT_FALSE(parseCloudLayout(c, &layout, &why));
  c = xyzCloud(4, 2);
  c.row_step += 4;  // padded rows
  c.data.resize(c.row_step * 2);
  EXPECT_FALSE(parseCloudLayout(c, &layout, &why));
  c = xyzCloud(4, 2);
  c.is_bigendian = true;
  EXPECT_FALSE(parseCloudLayout(c, &layout, &why));
  c = xyzCloud(4, 2);
  c.data.resize(c.data.size() - 1);  // one byte short
  EXPECT_FALSE(parseCloudLayout(c, &layout, &why));
}

}  // namespace
}  // namespace stm
