// A stage's latest-wins hand-over in its diagnostics, under the same keys for every nodelet that has one.
#pragma once

#include <cstdint>
#include <string>

#include <diagnostic_updater/DiagnosticStatusWrapper.h>

#include "stereo_terrain_mapping/core/common/latest_slot.h"

namespace stm {

inline void addHandOverDiagnostics(const LatestSlotStats& s, uint64_t processing_errors,
                                   diagnostic_updater::DiagnosticStatusWrapper& stat) {
  stat.add("stale inputs dropped (a newer one came first)", s.dropped);
  stat.add("stale input age, last / max (ms)",
           std::to_string(s.last_dropped_wait_ms) + " / " + std::to_string(s.max_dropped_wait_ms));
  stat.add("hand-over wait, last input (ms)", s.last_taken_wait_ms);
  stat.add("processing errors", processing_errors);
}

}  // namespace stm
