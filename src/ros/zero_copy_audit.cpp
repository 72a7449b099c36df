#include "stereo_terrain_mapping/ros/zero_copy_audit.h"

#include <array>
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

}  // namespace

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
