#include "stereo_terrain_mapping/core/synthetic/sequence_files.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace stm {
namespace {

std::map<std::string, std::string> readFlatYaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::map<std::string, std::string> kv;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string key = line.substr(0, colon), value = line.substr(colon + 1);
    const size_t b = value.find_first_not_of(" \t");
    kv[key] = b == std::string::npos ? "" : value.substr(b);
  }
  return kv;
}

double need(const std::map<std::string, std::string>& kv, const std::string& key, const std::string& path) {
  const auto it = kv.find(key);
  if (it == kv.end()) throw std::runtime_error(path + ": missing '" + key + "'");
  return std::stod(it->second);
}

}  // namespace

std::string frameFileName(const std::string& dir, const std::string& sub, int k, const std::string& ext) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06d.", k);
  return dir + "/" + sub + "/" + name + ext;
}

void prepareSequenceDir(const std::string& dir) {
  std::error_code ec;
  for (const char* sub : {"", "left", "right", "depth", "disparity"}) {
    std::filesystem::create_directories(std::filesystem::path(dir) / sub, ec);
    if (ec) throw std::runtime_error("cannot create " + dir + "/" + sub + ": " + ec.message());
  }
}

void writeCameraYaml(const std::string& path, const StereoCamera& c, double rate_hz, int num_frames) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out.precision(10);
  out << "# Rectified stereo pair of the synthetic sequence (left camera is the reference).\n"
      << "width: " << c.left.width << "\nheight: " << c.left.height << "\nfx: " << c.left.fx
      << "\nfy: " << c.left.fy << "\ncx: " << c.left.cx << "\ncy: " << c.left.cy
      << "\nbaseline_m: " << c.baseline_m << "\nrate_hz: " << rate_hz << "\nnum_frames: " << num_frames << "\n";
}

StereoCamera readCameraYaml(const std::string& path, double* rate_hz, int* num_frames) {
  const auto kv = readFlatYaml(path);
  StereoCamera c;
  c.left.width = static_cast<int>(need(kv, "width", path));
  c.left.height = static_cast<int>(need(kv, "height", path));
  c.left.fx = need(kv, "fx", path);
  c.left.fy = need(kv, "fy", path);
  c.left.cx = need(kv, "cx", path);
  c.left.cy = need(kv, "cy", path);
  c.baseline_m = need(kv, "baseline_m", path);
  if (rate_hz) *rate_hz = need(kv, "rate_hz", path);
  if (num_frames) *num_frames = static_cast<int>(need(kv, "num_frames", path));
  return c;
}

void writeGridYaml(const std::string& path, const GridGeometry& g, const std::string& frame_id) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out.precision(10);
  out << "# Height grid: cell (row r, col c) is centred at (origin_x + (c + 0.5) res, origin_y + (r + 0.5) res).\n"
      << "frame_id: " << frame_id << "\norigin_x_m: " << g.origin_x_m << "\norigin_y_m: " << g.origin_y_m
      << "\nresolution_m: " << g.resolution_m << "\ncols: " << g.cols << "\nrows: " << g.rows << "\n";
}

GridGeometry readGridYaml(const std::string& path) {
  const auto kv = readFlatYaml(path);
  GridGeometry g;
  g.origin_x_m = need(kv, "origin_x_m", path);
  g.origin_y_m = need(kv, "origin_y_m", path);
  g.resolution_m = need(kv, "resolution_m", path);
  g.cols = static_cast<int>(need(kv, "cols", path));
  g.rows = static_cast<int>(need(kv, "rows", path));
  return g;
}

}  // namespace stm
