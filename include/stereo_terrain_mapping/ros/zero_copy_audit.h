// Zero-copy audit: nodelets note the address of every message they publish; a subscriber in the same
// process can then tell whether what it received is that very object (shared pointer handed over) or a
// copy (serialised and rebuilt). A ring of the last 1024 (address, stamp) pairs, process-wide.
#pragma once

#include <cstddef>

#include <ros/time.h>

namespace stm {

void noteZeroCopyPublished(const void* msg, const ros::Time& stamp);
bool wasPublishedInThisProcess(const void* msg, const ros::Time& stamp);

// Driver memory: a capture nodelet registers the memory its driver writes frames into; a subscriber can
// then tell whether an image's pixels are that memory (no copy from the driver) or somewhere else.
void noteDriverMemory(const void* begin, std::size_t bytes);
void forgetDriverMemory(const void* begin);
bool isDriverMemory(const void* pixels);

}  // namespace stm
