#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

#ifdef STM_ZERO_COPY_AUDIT  // otherwise the header's inline stubs are all there is

#include <array>
#include <map>
#include <mutex>

namespace stm {
namespace {

struct Entry {
  const void* msg = nullptr;
  ros::Time stamp;
};

std::mutex g_mutex;
std::array<Entry, 1024> g_ring;
size_t g_next = 0;

std::map<const char*, std::size_t> g_driver_memory;  // begin -> bytes

}  // namespace

void noteDriverMemory(const void* begin, std::size_t bytes) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_driver_memory[static_cast<const char*>(begin)] = bytes;
}

void forgetDriverMemory(const void* begin) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_driver_memory.erase(static_cast<const char*>(begin));
}

bool isDriverMemory(const void* pixels) {
  std::lock_guard<std::mutex> lock(g_mutex);
  const char* p = static_cast<const char*>(pixels);
  auto it = g_driver_memory.upper_bound(p);
  if (it == g_driver_memory.begin()) return false;
  --it;
  return p >= it->first && p < it->first + it->second;
}

void noteZeroCopyPublished(const void* msg, const ros::Time& stamp) {
  std::lock_guard<std::mutex> lock(g_mutex);
  g_ring[g_next++ % g_ring.size()] = {msg, stamp};
}

bool wasPublishedInThisProcess(const void* msg, const ros::Time& stamp) {
  std::lock_guard<std::mutex> lock(g_mutex);
  for (const Entry& e : g_ring)
    if (e.msg == msg && e.stamp == stamp) return true;
  return false;
}

}  // namespace stm

#endif  // STM_ZERO_COPY_AUDIT
