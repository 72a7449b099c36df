// Runs a test body once per instruction set this CPU has (simd_targets.h narrows Highway's dispatch), so
// that the code another machine's widest target runs is checked here too.
#pragma once

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "stereo_terrain_mapping/core/common/simd_targets.h"

namespace stm {
namespace test {

// body() once per Highway target the CPU supports, then the dispatch as it was.
template <typename Body>
void forEachTarget(const Body& body) {
  const std::vector<std::string> targets = simdTargets();
  for (const std::string& name : targets) {
    ASSERT_TRUE(limitSimd(name));
    ASSERT_EQ(widestSimd(), name);
    SCOPED_TRACE(name);
    body();
  }
  resetSimd();
  EXPECT_GE(targets.size(), 1u);
}

}  // namespace test
}  // namespace stm
