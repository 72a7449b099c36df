// Capture core: the clock mapping and the pairing (pure), and the Aravis wrapper against Aravis' own
// in-process fake camera (Fake_1): clear errors for a wrong id or pixel format, frames written straight
// into the caller's memory (no copy), buffers lent out and returned, and a lease that outlives its camera.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <set>

#include "stereo_terrain_mapping/core/capture/aravis_camera.h"
#include "stereo_terrain_mapping/core/capture/clock_mapper.h"
#include "stereo_terrain_mapping/core/capture/frame_pairer.h"

namespace stm {
namespace {

TEST(ClockMapper, RecoversTheOffsetUnderJitterDriftAndJumps) {
  ClockMapper m(100);
  std::mt19937 rng(4);
  std::exponential_distribution<double> latency(1.0 / 2e6);  // mean 2 ms beyond the minimum
  const int64_t offset = 5'000'000'000LL, min_latency = 300'000;
  for (int i = 0; i < 400; ++i) {
    const int64_t cam = 1'000'000'000LL + i * 50'000'000LL;
    int64_t lat = min_latency + static_cast<int64_t>(latency(rng));
    if (i % 37 == 0) lat += 40'000'000;  // a stalled frame
    m.observe(cam, cam + offset + lat);
  }
  EXPECT_NEAR(static_cast<double>(m.offsetNs()), static_cast<double>(offset + min_latency), 200'000.0);
  // The camera restarts: its clock starts again near zero. The mapper starts over and follows.
  for (int i = 0; i < 50; ++i) m.observe(i * 50'000'000LL, 9'000'000'000LL + i * 50'000'000LL + min_latency);
  EXPECT_EQ(m.jumps(), 1);
  EXPECT_NEAR(static_cast<double>(m.toHost(0)), 9'000'000'000.0 + min_latency, 1.0);
  // 100 ppm of drift over the window is followed to within the drift of one window.
  ClockMapper d(40);
  for (int i = 0; i < 2000; ++i) {
    const int64_t host = i * 50'000'000LL;
    d.observe(static_cast<int64_t>(host * (1.0 - 1e-4)), host + min_latency);
  }
  const int64_t host = 1999 * 50'000'000LL;
  EXPECT_NEAR(static_cast<double>(d.toHost(static_cast<int64_t>(host * (1.0 - 1e-4)))), static_cast<double>(host + min_latency),
              40 * 50'000'000 * 1e-4 + 1.0);
}

TEST(FramePairer, PairsWithinToleranceAndCountsDrops) {
  FramePairer<int> p(5'000'000);  // 5 ms
  int pairs = 0;
  for (int i = 0; i < 10; ++i) {
    const int64_t t = i * 50'000'000LL;
    EXPECT_FALSE(p.push(true, t, i));
    auto pr = p.push(false, t + 2'000'000, 100 + i);  // right 2 ms later
    ASSERT_TRUE(pr);
    EXPECT_EQ(pr->first, i);
    EXPECT_EQ(pr->second, 100 + i);
    ++pairs;
  }
  // The right frame of t = 500 ms is lost; the left waits, then is superseded when the next pair forms.
  EXPECT_FALSE(p.push(true, 500'000'000, 10));
  EXPECT_FALSE(p.push(true, 550'000'000, 11));
  auto pr = p.push(false, 551'000'000, 111);
  ASSERT_TRUE(pr);
  EXPECT_EQ(pr->first, 11);
  EXPECT_EQ(p.stats().dropped_left, 1u);
  // Out of tolerance: no pair.
  EXPECT_FALSE(p.push(true, 600'000'000, 12));
  EXPECT_FALSE(p.push(false, 610'000'000, 112));
  EXPECT_EQ(p.stats().pairs, static_cast<uint64_t>(pairs + 1));
  EXPECT_EQ(p.pending(), 2u);
}

class FakeCamera : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { AravisCamera::enableFakeInterface(); }
  CameraSettings settings() const {
    CameraSettings s;
    s.device_id = "Fake_1";
    s.width = 640;
    s.height = 480;
    s.buffers = 4;
    return s;
  }
  // Memory that the test owns and can recognise.
  MemoryFactory memory() {
    return [this](std::size_t bytes, std::shared_ptr<void>* owner) {
      auto v = std::make_shared<std::vector<uint8_t>>(bytes, 0xAB);
      regions_.insert(v->data());
      *owner = v;
      return v->data();
    };
  }
  bool popTriggered(AravisCamera* c, Frame* f) {
    for (int attempt = 0; attempt < 20; ++attempt) {
      std::string e;
      c->softwareTrigger(&e);
      if (c->pop(0.5, f)) return true;
    }
    return false;
  }
  std::set<const uint8_t*> regions_;
};

TEST_F(FakeCamera, WrongIdAndPixelFormatNameWhatIsAvailable) {
  AravisCamera c;
  std::string error;
  CameraSettings s = settings();
  s.device_id = "No-Such-Camera";
  EXPECT_FALSE(c.open(s, memory(), &error));
  EXPECT_NE(error.find("No-Such-Camera"), std::string::npos) << error;
  EXPECT_NE(error.find("available"), std::string::npos) << error;
  s = settings();
  s.pixel_format = "YUV422_8";
  EXPECT_FALSE(c.open(s, memory(), &error));
  EXPECT_NE(error.find("YUV422_8"), std::string::npos) << error;
  EXPECT_NE(error.find("Mono8"), std::string::npos) << error;
  EXPECT_FALSE(c.isOpen());
}

TEST_F(FakeCamera, FramesLandInTheCallersMemoryAndBuffersComeBack) {
  AravisCamera c;
  std::string error;
  ASSERT_TRUE(c.open(settings(), memory(), &error)) << error;
  EXPECT_EQ(regions_.size(), 4u);
  EXPECT_EQ(c.payloadBytes(), 640u * 480u);
  ASSERT_TRUE(c.start(&error)) << error;
  // Many more frames than buffers: each one returned goes round again.
  std::set<const uint8_t*> seen;
  for (int i = 0; i < 12; ++i) {
    Frame f;
    ASSERT_TRUE(popTriggered(&c, &f)) << "frame " << i;
    EXPECT_TRUE(regions_.count(f.data)) << "pixels not in the caller's memory: a copy";
    EXPECT_EQ(static_cast<const void*>(f.data), c.owner(f.slot) ? static_cast<std::vector<uint8_t>*>(c.owner(f.slot).get())->data() : nullptr);
    EXPECT_EQ(f.width, 640);
    EXPECT_EQ(f.height, 480);
    // The fake camera's test pattern overwrote our 0xAB fill.
    EXPECT_NE(std::memcmp(f.data, std::vector<uint8_t>(640, 0xAB).data(), 640), 0);
    seen.insert(f.data);
    releaseFrame(f);
  }
  EXPECT_EQ(seen.size(), 4u);
  // Holding every buffer starves the stream: no frame until one is given back.
  std::vector<Frame> held;
  for (int i = 0; i < 4; ++i) {
    Frame f;
    ASSERT_TRUE(popTriggered(&c, &f));
    held.push_back(f);
  }
  Frame none;
  std::string e;
  c.softwareTrigger(&e);
  EXPECT_FALSE(c.pop(0.3, &none));
  releaseFrame(held.back());
  held.pop_back();
  Frame again;
  EXPECT_TRUE(popTriggered(&c, &again));
  held.push_back(again);
  // Closing with frames still lent: the leases end later, safely.
  c.close();
  for (const Frame& f : held) releaseFrame(f);
  EXPECT_FALSE(c.isOpen());
}

}  // namespace
}  // namespace stm
