// Zero-copy audit: nodelets note the address of every message they publish; a subscriber in the same
// process can then tell whether what it received is that very object (shared pointer handed over) or a
// copy (serialised and rebuilt). A ring of the last 1024 (address, stamp) pairs, process-wide.
//
// Compiled in only with the CMake option stereo_terrain_mapping_ZERO_COPY_AUDIT (off by default;
// scripts/run_tests.sh turns it on for the zero-copy tests): without it every call is an empty inline
// function, so a robot's build pays no global mutex and no scan on each publish and receive.
#pragma once

#include <cstddef>

#include <ros/time.h>

namespace stm {

#ifdef STM_ZERO_COPY_AUDIT
constexpr bool kZeroCopyAudit = true;

void noteZeroCopyPublished(const void* msg, const ros::Time& stamp);
bool wasPublishedInThisProcess(const void* msg, const ros::Time& stamp);

// Driver memory: a capture nodelet registers the memory its driver writes frames into; a subscriber can
// then tell whether an image's pixels are that memory (no copy from the driver) or somewhere else.
void noteDriverMemory(const void* begin, std::size_t bytes);
void forgetDriverMemory(const void* begin);
bool isDriverMemory(const void* pixels);
#else
constexpr bool kZeroCopyAudit = false;

inline void noteZeroCopyPublished(const void*, const ros::Time&) {}
inline bool wasPublishedInThisProcess(const void*, const ros::Time&) { return false; }
inline void noteDriverMemory(const void*, std::size_t) {}
inline void forgetDriverMemory(const void*) {}
inline bool isDriverMemory(const void*) { return false; }
#endif

}  // namespace stm
