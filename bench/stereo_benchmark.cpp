// Stereo benchmark: ours (the SAD default and the semi-global mode with 3, 4 and 8 paths) against
// cv::StereoBM (XSOBEL prefilter, same range, window and speckle filter) and cv::StereoSGBM (3-way), in one
// run, on the same inputs, with the same thread count. Prints the median time of each and the ratios to
// StereoBM, then the accuracy table on the real pairs.
//
//   stm_stereo_benchmark [--data ../shared/data] [--runs 30] [--threads N] [--simd avx2|sse4|...]
//                        [--sgm-paths 3|4|8] [--sgm-cost sad|census] [--sgm-p1 COST] [--sgm-p1-vertical COST]
//                        [--sgm-p2 COST] [--sgm-p2-edge GREY] [--census WxH] [--sgm-subpixel parabola|equiangular]
//                        [--sgm-left-border 0|1] [--sgm-border-uniqueness PERCENT] [--sgm-left-right 0|1]
//                        [--sgm-uniqueness PERCENT]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "../src/tools/command_line.h"
#include "stereo_terrain_mapping/core/common/simd_targets.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/disparity_metrics.h"
#include "stereo_terrain_mapping/core/stereo/opencv_matchers.h"
#include "stereo_terrain_mapping/core/stereo/stereo_datasets.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"

namespace {

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

template <typename F>
double medianMs(int runs, F&& f) {
  std::vector<double> t;
  // Warm-up: buffers allocated, caches filled, the thread pool and the clock up to speed, for 0.2 s and at
  // least twice. After one call only, the first pair timed (640x480, the SAD) read up to 40 % slow in one
  // run of five on the Xeon VM (3.06 ms against 2.1-2.3 in the others).
  const int64 warm_until = cv::getTickCount() + static_cast<int64>(0.2 * cv::getTickFrequency());
  for (int i = 0; i < 2 || cv::getTickCount() < warm_until; ++i) f();
  for (int i = 0; i < runs; ++i) {
    const int64 t0 = cv::getTickCount();
    f();
    t.push_back((cv::getTickCount() - t0) * 1000.0 / cv::getTickFrequency());
  }
  return median(t);
}

struct Pair {
  std::string name;
  cv::Mat left, right, truth;
  stm::StereoConfig config;
  double fb = 0.0;  // focal * baseline for depth (synthetic only)
};

Pair syntheticPair(int width, int height, double focal) {
  stm::SequenceConfig c;
  c.scene.type = stm::SceneType::kRocks;
  c.scene.x_max_m = 5.0;
  c.renderer.camera.width = width;
  c.renderer.camera.height = height;
  c.renderer.camera.fx = c.renderer.camera.fy = focal;
  c.renderer.camera.cx = (width - 1) * 0.5;
  c.renderer.camera.cy = (height - 1) * 0.5;
  c.num_frames = 2;
  const stm::SyntheticSequence seq(c);
  const stm::StereoFrame f = seq.renderFrame(0);
  Pair p;
  p.name = "synthetic " + std::to_string(width) + "x" + std::to_string(height);
  p.left = f.left;
  p.right = f.right;
  p.fb = focal * seq.stereoCamera().baseline_m;
  p.truth = cv::Mat(f.depth.size(), CV_32FC1);
  for (int y = 0; y < f.depth.rows; ++y)
    for (int x = 0; x < f.depth.cols; ++x) p.truth.at<float>(y, x) = static_cast<float>(p.fb / f.depth.at<float>(y, x));
  // 1024x768 with f = 640 px sees up to 1.6x the disparities: widen the range to keep the near ground.
  if (width > 800) p.config.num_disparities = 96;
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = "../shared/data";
  int runs = 30, threads = -1;
  std::string simd;                 // --simd: our kernels on this target at most (simd_targets.h)
  stm::StereoConfig sgm_defaults;  // the semi-global mode's settings, defaults unless asked otherwise
  bool sgm_paths_asked = false;     // else every path count
  try {
    for (stm::CommandLine cl(argc, argv); cl.next();) {
      const std::string& a = cl.flag();
      if (a == "--data") data = cl.value();
      else if (a == "--sgm-paths") {
        sgm_defaults.sgm_paths = static_cast<int>(cl.integer(3, 8));
        sgm_paths_asked = true;
      }
      else if (a == "--sgm-p1") sgm_defaults.sgm_p1 = static_cast<int>(cl.integer(0, 255));
      else if (a == "--sgm-p1-vertical") sgm_defaults.sgm_p1_vertical = static_cast<int>(cl.integer(0, 255));
      else if (a == "--sgm-p2") sgm_defaults.sgm_p2 = static_cast<int>(cl.integer(0, 255));
      else if (a == "--sgm-p2-edge") sgm_defaults.sgm_p2_edge = cl.real();
      else if (a == "--sgm-subpixel") {
        const bool parabola = cl.word({"parabola", "equiangular"}) == "parabola";
        sgm_defaults.subpixel = parabola ? stm::SubpixelMethod::kParabola : stm::SubpixelMethod::kEquiangular;
      }
      else if (a == "--sgm-cost") {
        const bool census = cl.word({"sad", "census"}) == "census";
        sgm_defaults.sgm_cost = census ? stm::SgmCost::kCensus : stm::SgmCost::kEdgeSad;
      }
      else if (a == "--sgm-left-border") sgm_defaults.sgm_left_border = cl.integer(0, 1) != 0;
      else if (a == "--sgm-border-uniqueness") sgm_defaults.sgm_border_uniqueness = static_cast<int>(cl.integer(0, 100));
      else if (a == "--sgm-left-right") sgm_defaults.left_right_check = cl.integer(0, 1) != 0;
      else if (a == "--sgm-uniqueness") sgm_defaults.uniqueness_ratio = static_cast<int>(cl.integer(0, 100));
      else if (a == "--census") {
        const std::string v = cl.value();
        char end = 0;
        if (std::sscanf(v.c_str(), "%dx%d%c", &sgm_defaults.census_width, &sgm_defaults.census_height, &end) != 2)
          throw std::invalid_argument("--census: '" + v + "' is not WxH (9x7)");
      }
      else if (a == "--runs") runs = static_cast<int>(cl.integer(1, 100000));
      else if (a == "--threads") threads = static_cast<int>(cl.integer(1, 1024));
      else if (a == "--simd") simd = cl.value();
      else cl.unknown();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_stereo_benchmark: %s\n", e.what());
    return 2;
  }
  if (!stm::applySimdOption("stm_stereo_benchmark", simd)) return 2;
  if (threads > 0) cv::setNumThreads(threads);
  std::printf("stereo benchmark: %d threads, median of %d runs, our kernels on %s\n\n", cv::getNumThreads(), runs,
              stm::widestSimd().c_str());

  std::vector<Pair> pairs = {syntheticPair(640, 480, 400.0), syntheticPair(1024, 768, 640.0)};
  try {
    for (const stm::StereoSample& s : stm::loadMiddlebury(data)) {
      if (s.name != "teddy") continue;
      Pair p{"middlebury teddy 450x375", s.left, s.right, s.truth, {}, 0.0};
      p.config.min_disparity = 0;
      p.config.num_disparities = s.num_disparities;
      pairs.push_back(p);
    }
    const std::vector<stm::StereoSample> kitti = stm::loadKitti(data);
    Pair k{"kitti 000045 1242x375", kitti[0].left, kitti[0].right, kitti[0].truth, {}, 0.0};
    k.config.min_disparity = 0;
    k.config.num_disparities = 128;
    pairs.push_back(k);
  } catch (const std::exception& e) {
    std::printf("(real pairs skipped: %s)\n", e.what());
  }

  // The semi-global mode of a pair's configuration: same range and filters, the asked SGM settings.
  auto semiGlobal = [&](stm::StereoConfig c, int paths) {
    c.matcher = stm::MatcherType::kSemiGlobal;
    c.sgm_paths = paths;
    c.sgm_p1 = sgm_defaults.sgm_p1;
    c.sgm_p1_vertical = sgm_defaults.sgm_p1_vertical;
    c.sgm_p2 = sgm_defaults.sgm_p2;
    c.sgm_p2_edge = sgm_defaults.sgm_p2_edge;
    c.sgm_cost = sgm_defaults.sgm_cost;
    c.census_width = sgm_defaults.census_width;
    c.census_height = sgm_defaults.census_height;
    c.subpixel = sgm_defaults.subpixel;
    c.sgm_left_border = sgm_defaults.sgm_left_border;
    c.sgm_border_uniqueness = sgm_defaults.sgm_border_uniqueness;
    c.left_right_check = sgm_defaults.left_right_check;
    c.uniqueness_ratio = sgm_defaults.uniqueness_ratio;
    return c;
  };
  // The methods compared, in one run: SAD, the semi-global mode with each path count (or the asked one),
  // StereoBM and SGBM.
  struct Method {
    std::string name;
    int paths;  // 0: SAD; -1: StereoBM; -2: SGBM
  };
  std::vector<Method> methods = {{"SAD", 0}};
  for (const int paths : {3, 4, 8})
    if (!sgm_paths_asked || paths == sgm_defaults.sgm_paths) methods.push_back({"SGM" + std::to_string(paths), paths});
  methods.push_back({"BM", -1});
  methods.push_back({"SGBM", -2});
  {
    const stm::StereoConfig c = semiGlobal({}, 4);
    const std::string cost = c.sgm_cost == stm::SgmCost::kCensus
                                 ? "census " + std::to_string(c.census_width) + "x" + std::to_string(c.census_height)
                                 : "edge SAD " + std::to_string(c.sgm_window_size) + "x" + std::to_string(c.sgm_window_size);
    std::printf("semi-global mode (SGMn: n paths): %s, P1 %d (%d between rows), P2 %d, P2 halved at a %.0f grey-level "
                "step, left border %s (uniqueness %d %%), left-right check %s, uniqueness %d %%\n\n",
                cost.c_str(), c.sgm_p1, c.sgmP1Vertical(), c.sgm_p2, c.sgm_p2_edge,
                c.sgm_left_border ? "matched" : "empty", c.sgmBorderUniqueness(),
                c.left_right_check ? "on" : "off", c.uniqueness_ratio);
  }

  struct Split {
    std::string name;
    double prefilter, match, filter;
  };
  std::vector<Split> splits;
  std::printf("median ms, then ours / StereoBM\n%-26s %5s", "input", "disp");
  for (const Method& m : methods) std::printf(" %7s", m.name.c_str());
  for (const Method& m : methods)
    if (m.paths >= 0) std::printf(" %7s", (m.name + "/BM").c_str());
  std::printf("\n");
  for (Pair& p : pairs) {
    cv::Mat d, z;
    std::vector<double> t(methods.size());
    size_t bm_index = 0;
    for (size_t i = 0; i < methods.size(); ++i) {
      const Method& m = methods[i];
      if (m.paths < 0) {
        stm::OpenCvMatcher peer(m.paths == -1 ? stm::OpenCvMatcher::Kind::kBm : stm::OpenCvMatcher::Kind::kSgbm,
                                p.config);
        if (m.paths == -1) bm_index = i;
        t[i] = medianMs(m.paths == -1 ? runs : std::max(3, runs / 5), [&] {
          peer.compute(p.left, p.right, d);
          stm::disparityToDepth(d, p.fb > 0 ? p.fb : 1.0, 1.0, z);
        });
        continue;
      }
      // Ours: the full step, rectified pair to filtered disparity and depth.
      stm::StereoPipeline pipeline(m.paths == 0 ? p.config : semiGlobal(p.config, m.paths));
      std::vector<double> pre, match, filt;
      t[i] = medianMs(runs, [&] {
        pipeline.process(p.left, p.right, d);
        stm::disparityToDepth(d, p.fb > 0 ? p.fb : 1.0, 1.0, z);
        pre.push_back(pipeline.lastTimings().prefilter_ms);
        match.push_back(pipeline.lastTimings().match_ms);
        filt.push_back(pipeline.lastTimings().filter_ms);
      });
      splits.push_back({p.name + " " + m.name, median(pre), median(match), median(filt)});
    }
    std::printf("%-26s %5d", p.name.c_str(), p.config.num_disparities);
    for (const double ti : t) std::printf(" %7.2f", ti);
    for (size_t i = 0; i < methods.size(); ++i)
      if (methods[i].paths >= 0) std::printf(" %7.2f", t[i] / t[bm_index]);
    std::printf("\n");
  }

  std::printf("\nours split into steps (median ms): prefilter, matching, hole fill + speckle filter\n");
  for (const Split& s : splits)
    std::printf("%-30s %10.2f %10.2f %10.2f\n", s.name.c_str(), s.prefilter, s.match, s.filter);

  std::printf("\naccuracy (bad-1.0 / bad-2.0: share of GT pixels missing or off by more than 1 / 2 px; bad1 x>=b:\n"
              "bad-1.0 right of base = min + num - 1, where StereoBM and SGBM report; MAE over output pixels)\n");
  std::printf("%-14s %-5s %8s %8s %8s %8s %10s\n", "scene", "who", "bad1", "bad2", "density", "MAE px", "bad1 x>=b");
  std::vector<stm::StereoSample> samples;
  try {
    samples = stm::loadMiddlebury(data);
    for (const auto& k : stm::loadKitti(data)) samples.push_back(k);
  } catch (const std::exception& e) {
    std::printf("(skipped: %s)\n", e.what());
  }
  for (const Pair& p : pairs)
    if (p.name.rfind("synthetic", 0) == 0) samples.push_back({p.name, p.left, p.right, p.truth, p.config.min_disparity,
                                                              p.config.num_disparities, false});
  std::vector<double> sum_bad1(methods.size(), 0.0);
  for (const stm::StereoSample& s : samples) {
    stm::StereoConfig c;
    c.min_disparity = s.min_disparity;
    c.num_disparities = s.num_disparities;
    c.temporal_fill = false;
    cv::Mat d;
    cv::Mat right_of_base_mask(s.truth.size(), CV_8UC1, cv::Scalar(255));
    right_of_base_mask.colRange(0, std::min(s.truth.cols, c.min_disparity + c.num_disparities - 1)).setTo(0);
    for (size_t i = 0; i < methods.size(); ++i) {
      const Method& m = methods[i];
      if (m.paths < 0)
        stm::OpenCvMatcher(m.paths == -1 ? stm::OpenCvMatcher::Kind::kBm : stm::OpenCvMatcher::Kind::kSgbm, c)
            .compute(s.left, s.right, d);
      else stm::StereoPipeline(m.paths == 0 ? c : semiGlobal(c, m.paths)).process(s.left, s.right, d);
      const stm::DisparityScore sc = stm::scoreDisparity(d, s.truth);
      sum_bad1[i] += sc.bad1;
      const stm::DisparityScore right_of_base = stm::scoreDisparity(d, s.truth, right_of_base_mask);
      std::printf("%-14.14s %-5s %8.3f %8.3f %8.3f %8.3f %10.3f\n", s.name.c_str(), m.name.c_str(), sc.bad1, sc.bad2,
                  sc.density, sc.mae, right_of_base.bad1);
    }
  }
  if (!samples.empty()) {
    std::printf("\nmean bad-1.0 over %zu scenes:", samples.size());
    for (size_t i = 0; i < methods.size(); ++i)
      std::printf(" %s %.3f", methods[i].name.c_str(), sum_bad1[i] / samples.size());
    std::printf("\n");
  }
  return 0;
}
