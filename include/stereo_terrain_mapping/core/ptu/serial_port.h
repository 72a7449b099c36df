// A serial line through termios: raw 8N1, no flow control, reads with a deadline. Any failure (the device
// unplugged, a pseudo-terminal's other end closed) comes back as an error with errno's text and leaves the
// port closed, so the caller's reconnect logic has a single state to look at.
#pragma once

#include <cstddef>
#include <string>

namespace stm {

class SerialPort {
 public:
  SerialPort() = default;
  ~SerialPort() { close(); }
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens and configures the device; false with error() set when it cannot (missing, busy, bad baud).
  bool open(const std::string& device, int baud);
  void close();
  bool isOpen() const { return fd_ >= 0; }

  bool write(const std::string& bytes);
  // Waits up to timeout_s for data; returns the bytes read (possibly none). A hang-up or I/O error closes
  // the port and sets error().
  std::string read(double timeout_s);
  // Drops whatever is waiting in the input queue.
  void flushInput();

  const std::string& error() const { return error_; }
  const std::string& device() const { return device_; }

 private:
  void fail(const std::string& what);

  int fd_ = -1;
  std::string device_;
  std::string error_;
};

// The termios speed constant for a baud rate, or 0 when termios has none.
unsigned baudConstant(int baud);

}  // namespace stm
