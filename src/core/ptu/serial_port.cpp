#include "stereo_terrain_mapping/core/ptu/serial_port.h"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>

namespace stm {

unsigned baudConstant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    default: return 0;
  }
}

void SerialPort::fail(const std::string& what) {
  error_ = what + " " + device_ + ": " + std::strerror(errno);
  close();
}

bool SerialPort::open(const std::string& device, int baud) {
  close();
  device_ = device;
  const unsigned speed = baudConstant(baud);
  if (speed == 0) {
    error_ = "unsupported baud rate " + std::to_string(baud) + " (9600, 19200, 38400, 57600 or 115200)";
    return false;
  }
  fd_ = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    error_ = "cannot open " + device + ": " + std::strerror(errno);
    return false;
  }
  termios tio{};
  if (tcgetattr(fd_, &tio) != 0) {
    fail("not a serial line:");
    return false;
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CRTSCTS | CSTOPB);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  cfsetispeed(&tio, speed);
  cfsetospeed(&tio, speed);
  if (tcsetattr(fd_, TCSANOW, &tio) != 0) {
    fail("cannot configure");
    return false;
  }
  tcflush(fd_, TCIOFLUSH);
  error_.clear();
  return true;
}

void SerialPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

bool SerialPort::write(const std::string& bytes) {
  if (fd_ < 0) return false;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd p{fd_, POLLOUT, 0};
      if (::poll(&p, 1, 100) <= 0 || (p.revents & (POLLERR | POLLHUP | POLLNVAL))) {
        errno = EIO;
        fail("write stalled on");
        return false;
      }
      continue;
    }
    fail("write failed on");
    return false;
  }
  return true;
}

std::string SerialPort::read(double timeout_s) {
  std::string out;
  if (fd_ < 0) return out;
  pollfd p{fd_, POLLIN, 0};
  const int ms = std::max(0, static_cast<int>(std::lround(timeout_s * 1000.0)));
  const int r = ::poll(&p, 1, ms);
  if (r < 0) {
    if (errno != EINTR) fail("poll failed on");
    return out;
  }
  if (r == 0) return out;
  if (p.revents & POLLIN) {
    char buf[512];
    const ssize_t n = ::read(fd_, buf, sizeof(buf));
    if (n > 0) {
      out.assign(buf, static_cast<std::size_t>(n));
      return out;
    }
    if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
      if (n == 0) errno = EIO;
      fail("read failed on");
    }
    return out;
  }
  if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) {
    errno = EIO;
    fail("hang-up on");
  }
  return out;
}

void SerialPort::flushInput() {
  if (fd_ >= 0) tcflush(fd_, TCIFLUSH);
}

}  // namespace stm
