// One GenICam camera through Aravis, with a stream whose buffers live in memory the caller provides.
//
// Zero copy: the caller's MemoryFactory allocates each buffer's bytes inside an object it owns (for the
// nodelet, a sensor_msgs::Image's data), and Aravis writes frames straight into it. A frame popped from the
// stream is lent out until its Lease is released; then the buffer goes back to the stream, or, if the camera
// was closed meanwhile, is freed. Nothing is copied between the driver and the subscriber.
//
// No ROS here; glib/Aravis only. Errors come back as text naming what was asked and what is available.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

typedef struct _ArvCamera ArvCamera;
typedef struct _ArvStream ArvStream;
typedef struct _ArvBuffer ArvBuffer;

namespace stm {

enum class TriggerMode { kSoftware, kHardware, kFreeRunning };

struct CameraSettings {
  std::string device_id;             // GenICam id as Aravis lists it ("Fake_1", "Aravis-Fake-GV01", an IP)
  std::string pixel_format = "Mono8";
  double exposure_us = 0.0;          // 0: the camera's own
  double gain_db = -1.0;             // < 0: the camera's own
  double frame_rate_hz = 20.0;       // free-running rate; with a software trigger, the trigger rate
  TriggerMode trigger = TriggerMode::kSoftware;
  std::string hardware_trigger_source = "Line1";
  int width = 0, height = 0;         // region from (0, 0); 0 keeps the camera's
  int buffers = 8;
  int packet_size = 0;               // GigE Vision packet size, bytes; 0 keeps the default
};

// Memory for one buffer of `bytes`: returns where to write, and sets *owner to what keeps it alive.
using MemoryFactory = std::function<uint8_t*(std::size_t bytes, std::shared_ptr<void>* owner)>;

// What the stream returns to when a lease ends; shared by the camera and every outstanding lease, so a
// lease may outlive the camera's stream (it is then simply freed).
class StreamReturn;

struct Frame {
  int slot = -1;               // which buffer (AravisCamera::owner)
  const uint8_t* data = nullptr;
  int width = 0, height = 0, stride = 0;
  std::string pixel_format;
  int64_t camera_ns = 0;       // the camera's timestamp
  int64_t system_ns = 0;       // host time the buffer completed
  ArvBuffer* buffer = nullptr;
  std::shared_ptr<StreamReturn> home;
};

// Gives a frame's buffer back to its stream (or frees it). Call exactly once per popped frame.
void releaseFrame(const Frame& frame);

struct CameraStats {
  uint64_t frames = 0, incomplete = 0, timeouts = 0;
};

class AravisCamera {
 public:
  AravisCamera();
  ~AravisCamera();
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;

  // Enables Aravis' in-process "Fake" interface (ids Fake_1...), for tests and demos.
  static void enableFakeInterface();
  static std::vector<std::string> listDevices();

  bool open(const CameraSettings& settings, const MemoryFactory& memory, std::string* error);
  void close();
  bool isOpen() const { return camera_ != nullptr; }
  bool start(std::string* error);
  void stop();
  bool acquiring() const { return acquiring_; }
  bool softwareTrigger(std::string* error);
  // Waits up to timeout_s for a complete frame. Incomplete buffers are counted and recycled.
  bool pop(double timeout_s, Frame* frame);
  // The device reported its control channel lost (GigE Vision heartbeat) since open().
  bool controlLost() const { return control_lost_; }
  // A command timed out (the device stopped answering); close() then skips what would wait for it.
  bool unresponsive() const { return unresponsive_; }
  const CameraStats& stats() const { return stats_; }
  const CameraSettings& settings() const { return settings_; }
  // The owner of a buffer's memory (what MemoryFactory made), by slot; null when closed.
  std::shared_ptr<void> owner(int slot) const;
  std::size_t payloadBytes() const { return payload_; }

 private:
  static void onControlLost(void* device, void* self);

  CameraSettings settings_;
  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
  std::shared_ptr<StreamReturn> home_;
  std::vector<ArvBuffer*> buffers_;  // by slot, for finding a popped buffer's slot
  std::size_t payload_ = 0;
  bool acquiring_ = false;
  std::atomic<bool> control_lost_{false};
  bool unresponsive_ = false;
  CameraStats stats_;
};

}  // namespace stm
