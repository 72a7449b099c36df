#include "stereo_terrain_mapping/core/terrain/terrain_files.h"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/common/pfm_io.h"

namespace stm {

namespace {

cv::Mat colourScaled(const cv::Mat& values, double lo, double hi, const cv::Vec3b& unknown) {
  cv::Mat grey(values.size(), CV_8UC1), colour;
  const double scale = hi > lo ? 255.0 / (hi - lo) : 0.0;
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x) {
      const float v = values.at<float>(y, x);
      grey.at<uint8_t>(y, x) = std::isnan(v) ? 0 : cv::saturate_cast<uint8_t>((v - lo) * scale);
    }
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x)
      if (std::isnan(values.at<float>(y, x))) colour.at<cv::Vec3b>(y, x) = unknown;
  cv::Mat flipped;
  cv::flip(colour, flipped, 0);
  return flipped;
}

}  // namespace

cv::Mat colourHeights(const cv::Mat& heights) {
  double lo = 0.0, hi = 0.0;
  cv::Mat known = heights == heights;  // false at NaN
  if (cv::countNonZero(known) > 0) cv::minMaxLoc(heights, &lo, &hi, nullptr, nullptr, known);
  return colourScaled(heights, lo, hi, cv::Vec3b(0, 0, 0));
}

cv::Mat colourCosts(const cv::Mat& cost) { return colourScaled(cost, 0.0, 100.0, cv::Vec3b(0, 0, 0)); }

std::vector<std::string> saveTerrainMaps(const std::string& prefix, const cv::Mat& heights, const cv::Mat& cost,
                                         const TerrainMapInfo& info) {
  std::vector<std::string> files;
  auto png = [&files](const std::string& path, const cv::Mat& image) {
    if (!cv::imwrite(path, image)) throw std::runtime_error("cannot write " + path);
    files.push_back(path);
  };
  png(prefix + "_height.png", colourHeights(heights));
  png(prefix + "_cost.png", colourCosts(cost));
  writePfm(prefix + "_height.pfm", heights);
  files.push_back(prefix + "_height.pfm");
  writePfm(prefix + "_cost.pfm", cost);
  files.push_back(prefix + "_cost.pfm");
  const std::string yaml = prefix + ".yaml";
  std::ofstream out(yaml);
  out.precision(9);
  out << "# Terrain maps: cell (row r, column c) covers [origin + (c, r) * resolution, + resolution) in frame_id.\n"
      << "# PFMs (Middlebury convention, unknown = inf): image row r read back is grid row r.\n"
      << "# The PNGs are flipped so that +y is up: their top row is the last row.\n"
      << "frame_id: " << info.frame_id << "\n"
      << "stamp: " << info.stamp_s << "\n"
      << "resolution: " << info.resolution_m << "   # metres per cell\n"
      << "origin: [" << info.origin.x() << ", " << info.origin.y() << "]   # metres\n"
      << "cells: [" << heights.cols << ", " << heights.rows << "]   # along x, along y\n"
      << "ground_level: " << info.ground_level_m << "   # metres: the robot's stance height\n"
      << "height_file: " << prefix.substr(prefix.find_last_of('/') + 1) << "_height.pfm   # metres\n"
      << "cost_file: " << prefix.substr(prefix.find_last_of('/') + 1) << "_cost.pfm   # 0-100\n";
  if (!out) throw std::runtime_error("cannot write " + yaml);
  files.push_back(yaml);
  return files;
}

}  // namespace stm
