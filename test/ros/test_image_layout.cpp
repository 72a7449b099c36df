// Image sizes checked in 64-bit arithmetic (ros/image_layout.h): the cases that wrap in 32 bits, and the
// ordinary faults, each refused with its reason; good images (padded rows included) accepted.
#include <gtest/gtest.h>
#include <sensor_msgs/image_encodings.h>

#include "stereo_terrain_mapping/ros/image_layout.h"

namespace stm {
namespace {

sensor_msgs::Image image(uint32_t w, uint32_t h, const std::string& encoding, uint32_t step, size_t data) {
  sensor_msgs::Image m;
  m.width = w;
  m.height = h;
  m.encoding = encoding;
  m.step = step;
  m.data.resize(data);
  return m;
}

TEST(ImageLayout, AcceptsGoodImagesAndPaddedRows) {
  ImageLayout l;
  std::string why;
  ASSERT_TRUE(parseImageLayout(image(640, 480, "mono8", 640, 640 * 480), &l, &why)) << why;
  EXPECT_EQ(l.bytes_per_pixel, 1u);
  ASSERT_TRUE(parseImageLayout(image(640, 480, "32FC1", 2576, 2576 * 480), &l, &why)) << why;  // padded rows
  EXPECT_EQ(l.row_bytes, 2560u);
  EXPECT_EQ(l.bytes, 2576u * 480u);
  EXPECT_TRUE(parseImageLayout(image(4, 2, "16UC1", 8, 100), &l, &why)) << "a longer payload (chunk data)";
}

TEST(ImageLayout, RefusesSizesThatWrapIn32Bits) {
  ImageLayout l;
  std::string why;
  // height x step = 2^32: 0 in 32 bits, equal to an empty payload.
  EXPECT_FALSE(parseImageLayout(image(16384, 65536, "mono8", 65536, 0), &l, &why));
  EXPECT_NE(why.find("more than"), std::string::npos) << why;
  // width x 4 bytes = 2^32 + 4: a step of 4 passes a 32-bit "step >= width x pixel size".
  EXPECT_FALSE(parseImageLayout(image(1073741825u, 1, "32FC1", 4, 4), &l, &why));
  // A plausible size whose height x step (2^32) wraps: refused on the payload, in 64 bits.
  EXPECT_FALSE(parseImageLayout(image(16, 65536, "mono8", 65536, 0), &l, &why));
  EXPECT_NE(why.find("less than height x step = 4294967296"), std::string::npos) << why;
}

TEST(ImageLayout, RefusesUnknownEncodingsEmptyShortAndBigEndian) {
  ImageLayout l;
  std::string why;
  EXPECT_FALSE(parseImageLayout(image(4, 4, "yuv-unknown", 4, 16), &l, &why));
  EXPECT_NE(why.find("unknown encoding"), std::string::npos) << why;
  EXPECT_FALSE(parseImageLayout(image(0, 4, "mono8", 0, 0), &l, &why));
  EXPECT_FALSE(parseImageLayout(image(4, 4, "rgb8", 4, 48), &l, &why)) << "step shorter than a row";
  EXPECT_FALSE(parseImageLayout(image(4, 4, "mono8", 4, 15), &l, &why)) << "a byte short";
  sensor_msgs::Image be = image(4, 4, "32FC1", 16, 64);
  be.is_bigendian = true;
  EXPECT_FALSE(parseImageLayout(be, &l, &why));
}

}  // namespace
}  // namespace stm
