// Which tracked frames update the model (integration, the ray cast, and with them the surface the terrain
// takes) while the pipeline cannot keep up with the camera. Tracking (ICP against the last ray-cast model)
// runs on every frame taken; the model update, about half of the mapping's frame and all of the terrain's,
// may be left out.
//
// Why a level and not only "a newer frame waits": on two cores the mapping that updates every frame takes
// the CPU stereo needs, so it is stereo that misses the pairs, and the mapping, which then always finds its
// slot empty, never sees itself behind. On the 2-core EPYC VM at rate 2.0 (the stairs, 150 frames) the
// pipeline settled there in one run of two: stereo dropped 60 pairs, the mapping took 86 frames and skipped
// 11 updates. So the gaps between the frames taken count as missed frames too, whoever dropped them.
//
// The level is how many updates may be skipped between two that run: min_level (0 by default: every
// tracked frame updates) up to max_skips_in_row. A newer frame waiting raises it at once; missed frames (a
// gap between taken frames of more than miss_gap_periods camera periods) raise it once a second gap comes
// within calm_s of the first, so that a single hiccup (a start, a slow tf) does not. calm_s without a
// missed frame lowers it by one.
// A skip never leaves the model older than max_model_age_periods at the next frame, assuming the next comes
// no later than the longest of the last recent_gaps gaps: when the frames taken are far apart anyway, or
// their gaps vary (a 4x overload: every 2nd to 13th), each updates the model, since tracking against a
// model several strides old slid into the wrong basin (the stairs at 4x, a skip after a gap of 2 periods
// followed by one of 13: 62-174 mm off for the rest of the run; at 3x, skipping on strided frames, 16-316 mm).
//
// ROS-free; times are the camera's stamps (s), so that a replay behaves as the camera would.
#pragma once

#include <cstdint>
#include <deque>

namespace stm {

struct ModelUpdatePolicyConfig {
  int max_skips_in_row = 2;            // FusionConfig::max_skipped_model_updates; 0: never skip
  double miss_gap_periods = 1.5;       // a longer gap between frames taken: frames were missed
  double calm_s = 10.0;                // this long without a missed frame: the level goes down by one
  // The model's age at the next frame after a skip, at most. 4 kept a mapping that had fallen to every 2nd
  // frame there whenever a gap of 3 came in (2-core VM, rate 2.0, slow phase: 76-120 of 150 frames taken
  // over three runs; 107-122 with 6, interleaved); strides up to 8 track against a model updated at each.
  double max_model_age_periods = 6.0;
  int recent_gaps = 8;                 // the next frame's gap is taken as the longest of this many last ones
  // The lowest level, kept when the pipeline keeps up (at most max_skips_in_row): 1 updates the model on
  // every 2nd frame tracked, a mapping that needs less CPU at once, not only when behind. On 7-Scenes
  // (every frame tracked, the model updated on every 2nd) ATE 13.40 against 13.75 mm and a frame's mean
  // time 30 % lower; the terrain then gets half the surfaces: through the bags (2026-12-25) the stairs
  // tracked on all 40 frames to 1.9 mm ATE, the stepping stones' terrain 8.79 mm RMSE (9.58 updating every
  // frame) over 5 % fewer cells, the stairs' 4.56 mm (4.88) but with 83 edge crossings placed against the
  // 120 the test wants. 0 (the default): every frame updates while keeping up.
  int min_level = 0;
};

struct ModelUpdatePolicyStats {
  int level = 0;            // updates that may be skipped in a row now
  uint64_t skipped = 0;     // frames that skipped the update
  uint64_t missed = 0;      // camera frames not taken, from the gaps between the frames taken
  uint64_t raises = 0, lowers = 0;
};

class ModelUpdatePolicy {
 public:
  explicit ModelUpdatePolicy(const ModelUpdatePolicyConfig& config = ModelUpdatePolicyConfig()) : config_(config) {}

  // A frame taken at stamp_s, with the camera's period (s; 0 or less: unknown, gaps then tell nothing),
  // whether a newer frame already waits, and whether the mapping could skip this one's update (tracked,
  // a model to track the next against). Returns true when the update is to be skipped; every frame taken
  // must come here, tracked or not, so that the gaps are right.
  bool skip(double stamp_s, double period_s, bool newer_waiting, bool may_skip);
  // The frame at stamp_s updated the model (after skip() said no, and the frame was tracked).
  void modelUpdated(double stamp_s);
  // Whether the next frame, a period after the last one, would skip (if the mapping may): for announcing
  // how soon the mapping takes another.
  bool expectSkipNext(double period_s) const;
  // A restart (the map, or time went back): the level and the stamps start again.
  void reset();

  void setConfig(const ModelUpdatePolicyConfig& config) { config_ = config; }
  const ModelUpdatePolicyConfig& config() const { return config_; }
  ModelUpdatePolicyStats stats() const { return stats_; }

 private:
  bool ageAllows(double next_stamp_s, double period_s) const;
  int floorLevel() const;  // min_level within [0, max_skips_in_row]
  void raise(double stamp_s);

  ModelUpdatePolicyConfig config_;
  ModelUpdatePolicyStats stats_;
  bool have_taken_ = false, have_update_ = false, have_miss_ = false;
  double last_taken_s_ = 0.0, last_update_s_ = 0.0, last_miss_s_ = 0.0, last_change_s_ = 0.0;
  std::deque<double> gaps_s_;  // the last recent_gaps gaps between frames taken
  double longestRecentGap(double period_s) const;
  int skips_in_row_ = 0;
};

}  // namespace stm
