// Float images as PFM files (Middlebury convention: little-endian, rows bottom-up, unknown = +inf).
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace stm {

// Writes a CV_32FC1 image; NaN (our "unknown") is written as +inf, as Middlebury expects.
// Throws std::runtime_error when the file cannot be written.
void writePfm(const std::string& path, const cv::Mat& image);

// Reads a single-channel PFM into CV_32FC1; +inf stays +inf. Throws std::runtime_error on failure.
cv::Mat readPfm(const std::string& path);

}  // namespace stm
