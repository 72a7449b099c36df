// GCC's target_clones for a few hot loops: an AVX2 + FMA copy beside the baseline one, picked at load time
// by an ifunc resolver. ThreadSanitizer cannot run ifunc resolvers (they run during relocation, before its
// runtime starts, and crash), so its build (scripts/sanitize.sh) defines STM_NO_TARGET_CLONES. Elsewhere
// than x86-64 (an Arm board) the one build is the baseline's.
#pragma once

#if defined(STM_NO_TARGET_CLONES) || !defined(__x86_64__)
#define STM_CLONES_X86_64_V3
#else
#define STM_CLONES_X86_64_V3 __attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
