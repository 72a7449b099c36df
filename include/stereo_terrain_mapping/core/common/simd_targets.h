// The instruction sets the core's Highway kernels may run on, for benchmarks and tests: what a machine
// without AVX-512 (or without AVX2) would run, measured or checked on one that has it. Highway's
// run-time dispatch is narrowed for the whole process; the default is every target the CPU has.
#pragma once

#include <string>
#include <vector>

namespace stm {

// Lower-case names of the targets the kernels are compiled for that this CPU supports ("avx3", "avx2",
// "sse4", ..., "neon" on Arm), widest first.
std::vector<std::string> simdTargets();

// Dispatch from now on to `name` at most (it and the narrower targets); false, nothing changed, for a name
// not in simdTargets().
bool limitSimd(const std::string& name);

// Back to every target the CPU has.
void resetSimd();

// The widest target dispatch may pick now.
std::string widestSimd();

// A benchmark's --simd NAME: limitSimd(name), or on an unknown name a message on stderr naming this CPU's
// targets and false. An empty name changes nothing.
bool applySimdOption(const std::string& program, const std::string& name);

}  // namespace stm
