// An Image message's sizes checked in 64-bit arithmetic before anything views its pixels. cv_bridge checks
// height * step == data.size() and step >= width * pixel size in 32 bits: a crafted 65536 x 65536 image with
// an empty payload passes (the product wraps to 0) and a view then reads 4 GB past the end. Every nodelet
// that takes images calls this first (the sibling of cloud_layout.h for PointCloud2).
#pragma once

#include <cstddef>
#include <string>

#include <sensor_msgs/Image.h>

namespace stm {

struct ImageLayout {
  size_t bytes_per_pixel = 0;  // from the encoding (bit depth x channels / 8)
  size_t row_bytes = 0;        // width * bytes_per_pixel, at most step
  size_t bytes = 0;            // height * step, at most data.size()
};

// The largest image accepted, in pixels (a 16k x 16k sensor): beyond it a message is refused as absurd,
// so that no later product can overflow even in 64 bits.
constexpr size_t kMaxImagePixels = size_t{1} << 28;

// True when the encoding is known, width and height are positive and the image is no larger than
// kMaxImagePixels, step holds a row (width * pixel size), and data holds height * step bytes (more is
// allowed: padding); the big-endian flag is refused for multi-byte pixels (nothing here swaps). Else false
// with the reason in *why.
bool parseImageLayout(const sensor_msgs::Image& image, ImageLayout* layout, std::string* why);

}  // namespace stm
