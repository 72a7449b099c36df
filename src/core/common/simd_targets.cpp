#include "stereo_terrain_mapping/core/common/simd_targets.h"

#include <hwy/targets.h>

#include <cctype>
#include <cstdint>
#include <cstdio>

namespace stm {

namespace {

std::string lowerName(uint64_t bit) {
  std::string n = hwy::TargetName(static_cast<int64_t>(bit));
  for (char& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return n;
}

// Highway's target bits: the lower the bit, the wider the target.
template <typename Visit>
void forEachSupported(uint64_t supported, const Visit& visit) {
  for (uint64_t bit = 1; bit != 0; bit <<= 1)
    if (supported & bit) visit(bit);
}

// The targets the kernels are compiled for (HWY_TARGETS: the same flags build every file of the core).
// The CPU may have more whose code this Highway does not build (AVX3_DL on Ice Lake and Zen 4, the
// disabled SVE on Arm servers, see CMakeLists.txt): dispatch runs the widest compiled one, and the names
// here are what runs, not what the CPU could run.
constexpr uint64_t kCompiled = static_cast<uint64_t>(HWY_TARGETS);

// Every compiled target the CPU has, read once before any limit (SupportedTargets() reports a limit in
// force).
uint64_t allTargets() {
  static const uint64_t all = [] {
    hwy::SetSupportedTargetsForTest(0);
    return static_cast<uint64_t>(hwy::SupportedTargets()) & kCompiled;
  }();
  return all;
}

}  // namespace

std::vector<std::string> simdTargets() {
  std::vector<std::string> names;
  forEachSupported(allTargets(), [&](uint64_t bit) { names.push_back(lowerName(bit)); });
  return names;
}

bool limitSimd(const std::string& name) {
  uint64_t keep = 0;
  bool found = false;
  forEachSupported(allTargets(), [&](uint64_t bit) {
    found = found || lowerName(bit) == name;
    if (found) keep |= bit;
  });
  if (!found) return false;
  hwy::SetSupportedTargetsForTest(static_cast<int64_t>(keep));
  return true;
}

void resetSimd() { hwy::SetSupportedTargetsForTest(0); }

std::string widestSimd() {
  std::string widest;
  forEachSupported(static_cast<uint64_t>(hwy::SupportedTargets()) & kCompiled, [&](uint64_t bit) {
    if (widest.empty()) widest = lowerName(bit);
  });
  return widest;
}

bool applySimdOption(const std::string& program, const std::string& name) {
  if (name.empty() || limitSimd(name)) return true;
  std::string list;
  for (const std::string& t : simdTargets()) list += (list.empty() ? "" : " ") + t;
  std::fprintf(stderr, "%s: --simd %s is not a target of this CPU (it has: %s)\n", program.c_str(), name.c_str(),
               list.c_str());
  return false;
}

}  // namespace stm
