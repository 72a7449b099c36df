#include "stereo_terrain_mapping/core/capture/aravis_camera.h"

#include <arv.h>

#include <algorithm>

namespace stm {

// Holds a reference to the stream and the owners of every buffer's memory, so that neither goes while a
// lease is out or while the stream (and its receiving thread) still exists: the stream is finalised
// first, in the destructor, then the memory goes.
class StreamReturn {
 public:
  explicit StreamReturn(ArvStream* stream) : stream_(stream) { g_object_ref(stream_); }
  ~StreamReturn() {
    g_object_unref(stream_);
    owners.clear();
  }
  std::vector<std::shared_ptr<void>> owners;
  void give(ArvBuffer* buffer) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (open_) {
      arv_stream_push_buffer(stream_, buffer);
    } else {
      g_object_unref(buffer);  // the camera closed while this frame was out
    }
  }
  void shut() {
    std::lock_guard<std::mutex> lock(mutex_);
    open_ = false;
  }

 private:
  std::mutex mutex_;
  ArvStream* stream_;
  bool open_ = true;
};

void releaseFrame(const Frame& frame) {
  if (frame.buffer && frame.home) frame.home->give(frame.buffer);
}

namespace {
std::string takeError(GError** e) {
  std::string s = *e ? (*e)->message : "unknown error";
  g_clear_error(e);
  return s;
}
std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? std::string("none") : s;
}
}  // namespace

AravisCamera::AravisCamera() = default;
AravisCamera::~AravisCamera() { close(); }

std::shared_ptr<void> AravisCamera::owner(int slot) const {
  if (!home_ || slot < 0 || slot >= static_cast<int>(home_->owners.size())) return nullptr;
  return home_->owners[slot];
}

void AravisCamera::enableFakeInterface() { arv_enable_interface("Fake"); }

std::vector<std::string> AravisCamera::listDevices() {
  arv_update_device_list();
  std::vector<std::string> ids;
  for (unsigned i = 0; i < arv_get_n_devices(); ++i)
    if (const char* id = arv_get_device_id(i)) ids.emplace_back(id);
  return ids;
}

void AravisCamera::onControlLost(void* /*device*/, void* self) {
  static_cast<AravisCamera*>(self)->control_lost_ = true;
}

bool AravisCamera::open(const CameraSettings& s, const MemoryFactory& memory, std::string* error) {
  close();
  settings_ = s;
  control_lost_ = false;
  unresponsive_ = false;
  stats_ = CameraStats();
  GError* e = nullptr;
  // A fresh discovery first: opened from a stale device list, a GigE Vision camera answers its control
  // channel but its stream never arrives (seen with arv-fake-gv-camera restarted under the same id).
  arv_update_device_list();
  camera_ = arv_camera_new(s.device_id.c_str(), &e);
  if (!camera_) {
    *error = "cannot open camera '" + s.device_id + "' (" + takeError(&e) + "); available: " + joined(listDevices());
    return false;
  }
  guint n = 0;
  const char** formats = arv_camera_dup_available_pixel_formats_as_strings(camera_, &n, &e);
  std::vector<std::string> available;
  for (guint i = 0; formats && i < n; ++i) available.emplace_back(formats[i]);
  g_free(formats);
  g_clear_error(&e);
  if (std::find(available.begin(), available.end(), s.pixel_format) == available.end()) {
    *error = "camera '" + s.device_id + "' has no pixel format '" + s.pixel_format + "'; available: " + joined(available);
    close();
    return false;
  }
  auto check = [&](const char* what) {
    if (!e) return true;
    *error = "camera '" + s.device_id + "': " + what + ": " + takeError(&e);
    close();
    return false;
  };
  arv_camera_set_pixel_format_from_string(camera_, s.pixel_format.c_str(), &e);
  if (!check("pixel format")) return false;
  if (s.width > 0 && s.height > 0) {
    arv_camera_set_region(camera_, 0, 0, s.width, s.height, &e);
    if (!check("region")) return false;
  }
  if (s.exposure_us > 0.0) {
    arv_camera_set_exposure_time(camera_, s.exposure_us, &e);
    if (!check("exposure")) return false;
  }
  if (s.gain_db >= 0.0) {
    arv_camera_set_gain(camera_, s.gain_db, &e);
    if (!check("gain")) return false;
  }
  if (s.trigger == TriggerMode::kFreeRunning) {
    arv_camera_clear_triggers(camera_, &e);
    g_clear_error(&e);  // cameras without triggers
    arv_camera_set_frame_rate(camera_, s.frame_rate_hz, &e);
    if (!check("frame rate")) return false;
  } else {
    arv_camera_set_trigger(camera_, s.trigger == TriggerMode::kSoftware ? "Software" : s.hardware_trigger_source.c_str(), &e);
    if (!check(s.trigger == TriggerMode::kSoftware ? "software trigger" : "hardware trigger")) return false;
  }
  if (s.packet_size > 0 && arv_camera_is_gv_device(camera_)) {
    arv_camera_gv_set_packet_size(camera_, s.packet_size, &e);
    if (!check("packet size")) return false;
  }
  ArvDevice* device = arv_camera_get_device(camera_);
  g_signal_connect(device, "control-lost", G_CALLBACK(&AravisCamera::onControlLost), this);
  stream_ = arv_camera_create_stream(camera_, nullptr, nullptr, &e);
  if (!stream_) {
    *error = "camera '" + s.device_id + "': cannot create a stream: " + takeError(&e);
    close();
    return false;
  }
  payload_ = arv_camera_get_payload(camera_, &e);
  if (!check("payload")) return false;
  home_ = std::make_shared<StreamReturn>(stream_);
  for (int i = 0; i < std::max(2, s.buffers); ++i) {
    std::shared_ptr<void> owner;
    uint8_t* mem = memory(payload_, &owner);
    // The memory belongs to its owner: no destroy notify, Aravis only writes into it.
    ArvBuffer* b = arv_buffer_new_full(payload_, mem, nullptr, nullptr);
    home_->owners.push_back(owner);
    buffers_.push_back(b);
    arv_stream_push_buffer(stream_, b);
  }
  return true;
}

void AravisCamera::close() {
  stop();
  if (home_) home_->shut();  // leases still out free their buffers when released
  if (camera_) {
    ArvDevice* device = arv_camera_get_device(camera_);
    g_signal_handlers_disconnect_by_data(device, this);
  }
  if (stream_) g_object_unref(stream_);  // the last reference may be home_'s or a lease's
  stream_ = nullptr;
  home_.reset();
  if (camera_) g_object_unref(camera_);
  camera_ = nullptr;
  buffers_.clear();
  acquiring_ = false;
}

bool AravisCamera::start(std::string* error) {
  if (!camera_) {
    *error = "camera not open";
    return false;
  }
  GError* e = nullptr;
  arv_camera_start_acquisition(camera_, &e);
  if (e) {
    *error = "camera '" + settings_.device_id + "': cannot start: " + takeError(&e);
    return false;
  }
  acquiring_ = true;
  return true;
}

void AravisCamera::stop() {
  if (!camera_ || !acquiring_) return;
  if (unresponsive_ || control_lost_) {  // nobody to tell: stopping would only wait for timeouts
    acquiring_ = false;
    return;
  }
  GError* e = nullptr;
  arv_camera_stop_acquisition(camera_, &e);
  g_clear_error(&e);
  acquiring_ = false;
}

bool AravisCamera::softwareTrigger(std::string* error) {
  if (!camera_) return false;
  GError* e = nullptr;
  arv_camera_software_trigger(camera_, &e);
  if (e) {
    *error = "camera '" + settings_.device_id + "': software trigger: " + takeError(&e);
    unresponsive_ = true;  // a GigE Vision write that timed out: every further command would wait as long
    return false;
  }
  return true;
}

bool AravisCamera::pop(double timeout_s, Frame* frame) {
  if (!stream_) return false;
  ArvBuffer* b = arv_stream_timeout_pop_buffer(stream_, static_cast<guint64>(std::max(0.0, timeout_s) * 1e6));
  if (!b) {
    ++stats_.timeouts;
    return false;
  }
  if (arv_buffer_get_status(b) != ARV_BUFFER_STATUS_SUCCESS) {
    ++stats_.incomplete;
    arv_stream_push_buffer(stream_, b);
    return false;
  }
  ++stats_.frames;
  const auto it = std::find(buffers_.begin(), buffers_.end(), b);
  frame->slot = it == buffers_.end() ? -1 : static_cast<int>(it - buffers_.begin());
  size_t size = 0;
  frame->data = static_cast<const uint8_t*>(arv_buffer_get_data(b, &size));
  frame->width = arv_buffer_get_image_width(b);
  frame->height = arv_buffer_get_image_height(b);
  const guint32 pf = arv_buffer_get_image_pixel_format(b);
  const int bits = ARV_PIXEL_FORMAT_BIT_PER_PIXEL(pf);
  frame->stride = frame->width * std::max(1, bits / 8);
  frame->pixel_format = settings_.pixel_format;
  frame->camera_ns = static_cast<int64_t>(arv_buffer_get_timestamp(b));
  frame->system_ns = static_cast<int64_t>(arv_buffer_get_system_timestamp(b));
  frame->buffer = b;
  frame->home = home_;
  return true;
}

}  // namespace stm
