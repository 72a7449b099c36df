// Edge-preserving smoothing of a float image with missing pixels (depth maps, height maps).
#pragma once

#include <opencv2/core.hpp>

namespace stm {

// Bilateral filter of a CV_32FC1 image in which `missing` (0 for depth, NaN for heights) marks pixels with
// no value: they stay missing and do not pull their neighbours towards anything. Weights: Gaussian in
// pixel distance (sigma_space_px, window of 2 * radius_px + 1), and Tukey's biweight
// (1 - d^2 / (3 sigma_range)^2)^2 in value difference, zero beyond three sigmas: close to a Gaussian of
// sigma_range there, and unlike exp() or a table lookup it vectorises. dst must not alias src.
void bilateralFilterMissing(const cv::Mat& src, float missing, int radius_px, double sigma_space_px,
                            double sigma_range, cv::Mat* dst);

}  // namespace stm
