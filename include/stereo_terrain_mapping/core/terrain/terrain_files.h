// The terrain maps as files: colour PNGs for people, float PFMs for programs, and a yaml that places them.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace stm {

struct TerrainMapInfo {
  std::string frame_id;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // corner of cell (0, 0) in frame_id, metres
  double resolution_m = 0.005;
  double stamp_s = 0.0;
  double ground_level_m = 0.0;
};

// Colour images: heights by a perceptual colour scale over their known range (unknown black), costs by
// the same scale over 0-100. Row 0 is the grid's first row (y = origin.y): flipped vertically so that +y
// is up in the picture, as on a map.
cv::Mat colourHeights(const cv::Mat& heights);
cv::Mat colourCosts(const cv::Mat& cost);

// Writes path_prefix + "_height.png", "_cost.png", "_height.pfm", "_cost.pfm" and path_prefix + ".yaml".
// The prefix is already resolved (see resolveOutputPath). Returns the files written; throws
// std::runtime_error when one cannot be written.
std::vector<std::string> saveTerrainMaps(const std::string& path_prefix, const cv::Mat& heights, const cv::Mat& cost,
                                         const TerrainMapInfo& info);

}  // namespace stm
