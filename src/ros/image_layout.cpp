#include "stereo_terrain_mapping/ros/image_layout.h"

#include <cstdint>
#include <sstream>
#include <stdexcept>

#include <sensor_msgs/image_encodings.h>

namespace stm {

bool parseImageLayout(const sensor_msgs::Image& image, ImageLayout* layout, std::string* why) {
  namespace enc = sensor_msgs::image_encodings;
  int bits = 0, channels = 0;
  try {
    bits = enc::bitDepth(image.encoding);
    channels = enc::numChannels(image.encoding);
  } catch (const std::exception&) {
    bits = channels = 0;  // image_encodings throws on an unknown name
  }
  if (bits <= 0 || channels <= 0 || bits % 8 != 0) {
    *why = "unknown encoding '" + image.encoding + "'";
    return false;
  }
  const uint64_t width = image.width, height = image.height, step = image.step;
  const uint64_t bytes_per_pixel = static_cast<uint64_t>(bits / 8) * static_cast<uint64_t>(channels);
  std::ostringstream s;
  if (width == 0 || height == 0) {
    s << "empty image (" << width << "x" << height << ")";
  } else if (width * height > kMaxImagePixels) {
    s << width << "x" << height << " pixels, more than the " << kMaxImagePixels << " accepted";
  } else if (step < width * bytes_per_pixel) {
    s << "step " << step << " bytes is shorter than a row (" << width << " x " << bytes_per_pixel << " bytes)";
  } else if (height * step > image.data.size()) {
    s << "data holds " << image.data.size() << " bytes, less than height x step = " << height * step;
  } else if (image.is_bigendian && bits > 8) {
    s << "big-endian " << image.encoding << " (pixels would need swapping)";
  } else {
    layout->bytes_per_pixel = static_cast<size_t>(bytes_per_pixel);
    layout->row_bytes = static_cast<size_t>(width * bytes_per_pixel);
    layout->bytes = static_cast<size_t>(height * step);
    return true;
  }
  *why = s.str();
  return false;
}

}  // namespace stm
