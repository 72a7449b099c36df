// stm_terrain_benchmark: one 300k-point cloud (ground-truth depth of a synthetic stairs frame at 640x480,
// in the map frame) to a filtered 400x400 height map at 5 mm and its cost map, against the peer a PCL and
// OpenCV user would assemble from library parts in the same run, on the same cloud: pcl::VoxelGrid at
// 5 mm x 5 mm (one voxel column per cell, the centroid's z as the height), then cv::bilateralFilter,
// cv::Sobel, cv::dilate and cv::GaussianBlur on the height image. Prints both medians and their ratio.
//
//   stm_terrain_benchmark [--repeat N] [--threads N] [--simd avx2|sse4|...]
//   (threads: OpenCV's pool, both sides; simd: our kernels on that target at most, simd_targets.h)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>

#include "../src/tools/command_line.h"
#include "stereo_terrain_mapping/core/common/simd_targets.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"
#include "stereo_terrain_mapping/core/terrain/terrain_mapper.h"

namespace {

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The peer: library parts, one cloud in, heights and costs out (NaN-free images: OpenCV's filters have no
// notion of a missing cell, so unknown cells are set to the map's minimum first and masked after).
void peer(const pcl::PointCloud<pcl::PointXYZ>::Ptr& cloud, const Eigen::Vector2d& origin, int n, double res,
          cv::Mat* heights, cv::Mat* cost) {
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  grid.setLeafSize(static_cast<float>(res), static_cast<float>(res), 100.0f);
  grid.setFilterLimits(-50.0, 50.0);
  pcl::PointCloud<pcl::PointXYZ> cells;
  grid.filter(cells);
  cv::Mat raw(n, n, CV_32FC1, cv::Scalar(0.0f)), known(n, n, CV_8UC1, cv::Scalar(0));
  for (const pcl::PointXYZ& p : cells) {
    const int ix = static_cast<int>(std::floor((p.x - origin.x()) / res)), iy = static_cast<int>(std::floor((p.y - origin.y()) / res));
    if (ix < 0 || iy < 0 || ix >= n || iy >= n) continue;
    raw.at<float>(iy, ix) = p.z;
    known.at<uint8_t>(iy, ix) = 255;
  }
  cv::Mat filled;
  cv::medianBlur(raw, filled, 3);  // 3x3 median: the hole filler's spatial part
  filled.copyTo(raw, ~known);
  cv::bilateralFilter(raw, *heights, 5, 0.01, 1.5);
  cv::Mat gx, gy, mag, dilated, blurred;
  cv::Sobel(*heights, gx, CV_32F, 1, 0, 3, 1.0 / (8.0 * res));
  cv::Sobel(*heights, gy, CV_32F, 0, 1, 3, 1.0 / (8.0 * res));
  cv::magnitude(gx, gy, mag);
  mag = cv::min(cv::max((mag - 0.5f) * (100.0f / 1.0f), 0.0f), 100.0f);
  cv::dilate(mag, dilated, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(13, 13)));
  cv::GaussianBlur(dilated, blurred, cv::Size(25, 25), 4.0);
  *cost = cv::max(dilated, blurred);
  cost->setTo(100.0f, ~known);
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 50;
  try {
    for (stm::CommandLine cl(argc, argv); cl.next();) {
      if (cl.flag() == "--repeat") {
        repeat = static_cast<int>(cl.integer(1, 100000));
      } else if (cl.flag() == "--threads") {
        cv::setNumThreads(static_cast<int>(cl.integer(1, 1024)));
      } else if (cl.flag() == "--simd") {
        if (!stm::applySimdOption("stm_terrain_benchmark", cl.value())) return 2;
      } else {
        cl.unknown();
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_terrain_benchmark: %s\nusage: stm_terrain_benchmark [--repeat N] [--threads N] [--simd TARGET]\n",
                 e.what());
    return 2;
  }
  stm::SequenceConfig sc;  // stairs, 640x480
  sc.num_frames = 31;
  const stm::SyntheticSequence seq(sc);
  const int k = 30;  // 2 s in: the first risers inside the grid
  const double t = seq.frameTime(k);
  const stm::StereoFrame frame = seq.renderFrame(k);
  const Eigen::Isometry3d T_map_cam = seq.T_map_left(t), T_map_base = seq.T_map_base(t);
  std::vector<Eigen::Vector3f> points;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (int v = 0; v < frame.depth.rows; ++v)
    for (int u = 0; u < frame.depth.cols; ++u) {
      const float z = frame.depth.at<float>(v, u);
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3f p = (T_map_cam * (sc.renderer.camera.ray(u, v) * z)).cast<float>();
      points.push_back(p);
      cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    }
  stm::TerrainMapper mapper;
  std::printf("stm_terrain_benchmark: %zu points (stairs, frame %d, 640x480 ground-truth depth) -> %dx%d cells at "
              "%.0f mm, %d OpenCV threads, median of %d, our kernels on %s\n",
              points.size(), k, mapper.map().cellsX(), mapper.map().cellsY(), 1000 * mapper.resolutionM(),
              cv::getNumThreads(), repeat, stm::widestSimd().c_str());
  std::vector<double> ours, fuse, filter, cost, theirs;
  cv::Mat h, c;
  for (int r = 0; r < repeat; ++r) {
    mapper.clear();  // every repeat from an empty map: the same work each time
    auto t0 = std::chrono::steady_clock::now();
    const stm::TerrainUpdateStats s = mapper.update(reinterpret_cast<const uint8_t*>(points.data()), points.size(),
                                                    sizeof(Eigen::Vector3f), Eigen::Isometry3d::Identity(),
                                                    T_map_cam.translation(), T_map_base);
    ours.push_back(msSince(t0));
    fuse.push_back(s.fuse_ms);
    filter.push_back(s.filter_ms);
    cost.push_back(s.cost_ms);
    t0 = std::chrono::steady_clock::now();
    peer(cloud, mapper.origin(), mapper.map().cellsX(), mapper.resolutionM(), &h, &c);
    theirs.push_back(msSince(t0));
  }
  const double o = median(ours), p = median(theirs);
  std::printf("ours: %.2f ms (fuse %.2f, fill + smooth %.2f, cost %.2f); known cells %d\n", o, median(fuse),
              median(filter), median(cost), cv::countNonZero(mapper.heights() == mapper.heights()));
  std::printf("peer (pcl::VoxelGrid + OpenCV filters): %.2f ms\n", p);
  std::printf("ratio ours / peer: %.2f\n", o / p);
  return 0;
}
