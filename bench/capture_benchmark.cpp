// stm_capture_benchmark: the CPU cost per frame pair of capturing two cameras at 1024x768 and 20 Hz
// (software-triggered), with the bytes copied per frame: our path (frames land in the memory that is
// published, lent out and returned) against the usual driver path (each frame copied into a new message
// buffer), in the same run, on the same cameras. Process CPU time (user + system) per pair, so the
// cameras' own work counts on both sides: with Aravis' in-process fake (the default) that includes
// drawing the test pattern; with a GigE camera (--left/--right ids) it is the stream's receive thread.
//
//   stm_capture_benchmark [--left ID] [--right ID] [--seconds S] [--rate HZ] [--width W] [--height H]
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "../src/tools/command_line.h"
#include "stereo_terrain_mapping/core/capture/aravis_camera.h"
#include "stereo_terrain_mapping/core/common/steady_clock.h"

namespace {

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct Result {
  int pairs = 0;
  double cpu_ms_per_pair = 0.0, bytes_copied_per_frame = 0.0;
};

// copy = true: each frame goes into a freshly allocated buffer, as a copying driver fills a new message.
Result run(stm::AravisCamera* cams, double seconds, double rate, bool copy) {
  Result r;
  uint64_t copied = 0;
  std::string error;
  const double t0 = stm::steadySeconds(), c0 = cpuSeconds();
  double next = t0;
  while (stm::steadySeconds() - t0 < seconds) {
    for (int i = 0; i < 2; ++i) cams[i].softwareTrigger(&error);
    int got = 0;
    for (int i = 0; i < 2; ++i) {
      stm::Frame f;
      if (!cams[i].pop(0.5, &f)) continue;
      ++got;
      if (copy) {
        std::vector<uint8_t> message(static_cast<std::size_t>(f.stride) * f.height);
        std::memcpy(message.data(), f.data, message.size());
        copied += message.size();
        volatile uint8_t sink = message[message.size() / 2];
        (void)sink;
      } else {
        volatile uint8_t sink = f.data[static_cast<std::size_t>(f.stride) * f.height / 2];  // the subscriber reads it
        (void)sink;
      }
      stm::releaseFrame(f);
    }
    if (got == 2) ++r.pairs;
    next += 1.0 / rate;
    stm::sleepUntilSteady(next);
  }
  r.cpu_ms_per_pair = r.pairs ? 1e3 * (cpuSeconds() - c0) / r.pairs : 0.0;
  r.bytes_copied_per_frame = r.pairs ? static_cast<double>(copied) / (2.0 * r.pairs) : 0.0;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  stm::CameraSettings s[2];
  s[0].device_id = s[1].device_id = "Fake_1";
  double seconds = 5.0, rate = 20.0;
  int width = 1024, height = 768;
  try {
    stm::CommandLine cl(argc, argv);
    while (cl.next()) {
      if (cl.flag() == "--left") s[0].device_id = cl.value();
      else if (cl.flag() == "--right") s[1].device_id = cl.value();
      else if (cl.flag() == "--seconds") seconds = cl.real();
      else if (cl.flag() == "--rate") rate = cl.real();
      else if (cl.flag() == "--width") width = static_cast<int>(cl.integer(1, 65535));
      else if (cl.flag() == "--height") height = static_cast<int>(cl.integer(1, 65535));
      else cl.unknown();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_capture_benchmark: %s\n", e.what());
    return 2;
  }
  stm::AravisCamera::enableFakeInterface();
  stm::AravisCamera cams[2];
  const stm::MemoryFactory memory = [](std::size_t bytes, std::shared_ptr<void>* owner) {
    auto v = std::make_shared<std::vector<uint8_t>>(bytes);
    *owner = v;
    return v->data();
  };
  for (int i = 0; i < 2; ++i) {
    s[i].width = width;
    s[i].height = height;
    s[i].frame_rate_hz = rate;
    std::string error;
    if (!cams[i].open(s[i], memory, &error) || !cams[i].start(&error)) {
      std::fprintf(stderr, "stm_capture_benchmark: %s\n", error.c_str());
      return 1;
    }
  }
  run(cams, 1.0, rate, false);  // warm up
  const Result ours = run(cams, seconds, rate, false);
  const Result peer = run(cams, seconds, rate, true);
  std::printf("two cameras (%s, %s) at %dx%d, %.0f Hz, %.0f s each\n", s[0].device_id.c_str(), s[1].device_id.c_str(),
              width, height, rate, seconds);
  std::printf("zero copy (ours):   %d pairs, %.3f ms CPU per pair, %.0f bytes copied per frame\n", ours.pairs,
              ours.cpu_ms_per_pair, ours.bytes_copied_per_frame);
  std::printf("copying driver:     %d pairs, %.3f ms CPU per pair, %.0f bytes copied per frame\n", peer.pairs,
              peer.cpu_ms_per_pair, peer.bytes_copied_per_frame);
  for (int i = 0; i < 2; ++i)
    std::printf("%s: %lu frames, %lu incomplete, %lu timeouts\n", s[i].device_id.c_str(),
                static_cast<unsigned long>(cams[i].stats().frames), static_cast<unsigned long>(cams[i].stats().incomplete),
                static_cast<unsigned long>(cams[i].stats().timeouts));
  std::printf("ratio ours/copying: %.2f\n", peer.cpu_ms_per_pair > 0 ? ours.cpu_ms_per_pair / peer.cpu_ms_per_pair : 0.0);
  return 0;
}
