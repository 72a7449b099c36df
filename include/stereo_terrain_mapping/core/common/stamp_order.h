// One rule for every stage's input stamps (stereo pairs, depth frames, clouds), so that a bag that loops,
// a clock that is reset and a message delivered twice mean the same thing everywhere:
//   newer than the last         -> process it
//   equal to the last           -> a repeat: drop it, keep the state (it was processed already)
//   older by at most the slack  -> out of order (two publishers, a reordering transport): drop it
//   older by more than the slack -> time went backwards (a looped bag, a reset clock): restart the state
#pragma once

namespace stm {

enum class StampOrder { kNewer, kRepeated, kOutOfOrder, kWentBack };

// Half a second: more than any reordering a transport causes, less than a bag's loop.
constexpr double kTimeJumpSlackS = 0.5;

// last_s: the last stamp processed, 0 (or negative) for none.
inline StampOrder classifyStamp(double last_s, double stamp_s, double slack_s = kTimeJumpSlackS) {
  if (last_s <= 0.0 || stamp_s > last_s) return StampOrder::kNewer;
  if (stamp_s == last_s) return StampOrder::kRepeated;
  return stamp_s >= last_s - slack_s ? StampOrder::kOutOfOrder : StampOrder::kWentBack;
}

inline const char* toString(StampOrder o) {
  switch (o) {
    case StampOrder::kNewer: return "newer";
    case StampOrder::kRepeated: return "repeated";
    case StampOrder::kOutOfOrder: return "out of order";
    case StampOrder::kWentBack: return "went back";
  }
  return "?";
}

}  // namespace stm
