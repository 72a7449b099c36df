// stm_disparity: the left-reference disparity of one rectified pair as a float PFM (Middlebury convention:
// little-endian, rows bottom-up, unknown = inf), with the time the matcher took.
//
//   stm_disparity --left L.png --right R.png --out D.pfm [--min-disparity N] [--num-disparities N]
//                 [--window N] [--matcher sad|sgm|bm|sgbm] [--sgm-paths 3|4|8] [--sgm-cost sad|census]
//                 [--sgm-p1-vertical COST] [--sgm-border-uniqueness PERCENT] [--uniqueness PERCENT]
//                 [--no-temporal]
// sad is the paper's matcher (the default), sgm our semi-global mode; bm and sgbm are OpenCV's.
#include <cstdio>
#include <iostream>
#include <string>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "command_line.h"
#include "stereo_terrain_mapping/core/common/pfm_io.h"
#include "stereo_terrain_mapping/core/stereo/opencv_matchers.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"

int main(int argc, char** argv) {
  std::string left_path, right_path, out_path, matcher = "sad";
  stm::StereoConfig config;
  try {
    for (stm::CommandLine args(argc, argv); args.next();) {
      const std::string& a = args.flag();
      auto next = [&args]() { return args.value(); };
      if (a == "--left") left_path = next();
      else if (a == "--right") right_path = next();
      else if (a == "--out") out_path = next();
      else if (a == "--min-disparity") config.min_disparity = args.integer();
      else if (a == "--num-disparities") config.num_disparities = args.integer();
      else if (a == "--window") config.window_size = args.integer();
      else if (a == "--matcher") matcher = args.word({"sad", "sgm", "bm", "sgbm"});
      else if (a == "--sgm-paths") config.sgm_paths = args.integer();
      else if (a == "--sgm-cost")
        config.sgm_cost =
            args.word({"sad", "census"}) == "census" ? stm::SgmCost::kCensus : stm::SgmCost::kEdgeSad;
      else if (a == "--sgm-p1-vertical") config.sgm_p1_vertical = args.integer();
      else if (a == "--sgm-border-uniqueness") config.sgm_border_uniqueness = args.integer();
      else if (a == "--uniqueness") config.uniqueness_ratio = args.integer();
      else if (a == "--no-temporal") config.temporal_fill = false;
      else args.unknown();
    }
    if (left_path.empty() || right_path.empty() || out_path.empty())
      throw std::invalid_argument("--left, --right and --out are required");
  } catch (const std::exception& e) {
    std::cerr << "stm_disparity: " << e.what() << "\nusage: stm_disparity --left L.png --right R.png --out D.pfm "
                 "[--min-disparity N] [--num-disparities N] [--window N] [--matcher sad|sgm|bm|sgbm] [--sgm-paths 3|4|8] "
                 "[--sgm-cost sad|census] [--sgm-p1-vertical COST] [--sgm-border-uniqueness PERCENT] [--uniqueness PERCENT] "
                 "[--no-temporal]\n";
    return 2;
  }
  const stm::StereoConfig asked = config;
  config.repair();
  if (config.window_size != asked.window_size || config.num_disparities != asked.num_disparities)
    std::fprintf(stderr, "stm_disparity: using window %d and %d disparities (window must be odd in 5..21, "
                         "disparities a multiple of 16)\n", config.window_size, config.num_disparities);
  const cv::Mat left = cv::imread(left_path, cv::IMREAD_GRAYSCALE), right = cv::imread(right_path, cv::IMREAD_GRAYSCALE);
  if (left.empty() || right.empty()) {
    std::cerr << "stm_disparity: cannot read " << (left.empty() ? left_path : right_path) << "\n";
    return 1;
  }
  if (left.size() != right.size()) {
    std::cerr << "stm_disparity: left is " << left.cols << "x" << left.rows << " but right is " << right.cols << "x"
              << right.rows << "\n";
    return 1;
  }
  cv::Mat disparity;
  const int64 t0 = cv::getTickCount();
  if (matcher == "sad" || matcher == "sgm") {
    config.matcher = matcher == "sgm" ? stm::MatcherType::kSemiGlobal : stm::MatcherType::kSad;
    stm::StereoPipeline pipeline(config);
    pipeline.process(left, right, disparity);
  } else {
    stm::OpenCvMatcher m(matcher == "bm" ? stm::OpenCvMatcher::Kind::kBm : stm::OpenCvMatcher::Kind::kSgbm, config);
    m.compute(left, right, disparity);
  }
  const double ms = (cv::getTickCount() - t0) * 1000.0 / cv::getTickFrequency();
  try {
    stm::writePfm(out_path, disparity);
  } catch (const std::exception& e) {
    std::cerr << "stm_disparity: " << e.what() << "\n";
    return 1;
  }
  std::printf("stm_disparity: %s, %dx%d, disparities %d..%d, window %d: %.2f ms -> %s\n", matcher.c_str(), left.cols,
              left.rows, config.min_disparity, config.min_disparity + config.num_disparities - 1, config.window_size,
              ms, out_path.c_str());
  return 0;
}
