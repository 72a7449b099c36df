#include "stereo_terrain_mapping/core/ptu/pty_simulator_server.h"

#include "stereo_terrain_mapping/core/common/steady_clock.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <random>

namespace stm {

PtySimulatorServer::PtySimulatorServer(const PtySimulatorConfig& config) : config_(config), sim_(config.unit) {}

std::string PtySimulatorServer::devicePath() const {
  return config_.link_path.empty() ? slave_path_ : config_.link_path;
}

bool PtySimulatorServer::start() {
  stop();
  master_ = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master_ < 0 || grantpt(master_) != 0 || unlockpt(master_) != 0) {
    error_ = std::string("cannot create a pseudo-terminal: ") + std::strerror(errno);
    stop();
    return false;
  }
  slave_path_ = ptsname(master_);
  // Holding the slave open keeps the master readable while no driver is connected (Linux answers EIO
  // otherwise), and makes the line raw before a driver arrives.
  slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  termios tio{};
  if (slave_ < 0 || tcgetattr(slave_, &tio) != 0) {
    error_ = "cannot open " + slave_path_ + ": " + std::strerror(errno);
    stop();
    return false;
  }
  cfmakeraw(&tio);
  tcsetattr(slave_, TCSANOW, &tio);
  if (!config_.link_path.empty()) {
    // Replace the link atomically so a driver never sees it missing while the unit is up.
    const std::string tmp = config_.link_path + ".tmp";
    ::unlink(tmp.c_str());
    if (::symlink(slave_path_.c_str(), tmp.c_str()) != 0 || ::rename(tmp.c_str(), config_.link_path.c_str()) != 0) {
      error_ = "cannot link " + config_.link_path + " to " + slave_path_ + ": " + std::strerror(errno);
      stop();
      return false;
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    sim_ = PtuSimulator(config_.unit);  // a power cycle: echo on, verbose, axes at home
  }
  running_ = true;
  thread_ = std::thread([this] { serve(); });
  return true;
}

void PtySimulatorServer::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
  if (!config_.link_path.empty() && !slave_path_.empty()) ::unlink(config_.link_path.c_str());
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
  slave_ = master_ = -1;
  slave_path_.clear();
}

void PtySimulatorServer::unitPositions(double* pan, double* tilt) {
  std::lock_guard<std::mutex> lock(mutex_);
  sim_.advanceTo(steadySeconds());
  *pan = sim_.position(true);
  *tilt = sim_.position(false);
}

double PtySimulatorServer::powerCycle(double off_s, double reset_s) {
  const double back = steadySeconds() + std::max(0.0, off_s) + std::max(0.0, reset_s);
  powered_at_ = back;  // first: the serving thread must not see the reset pending with the old time
  reset_pending_ = true;
  return back;
}

void PtySimulatorServer::serve() {
  struct Pending {
    double due;
    std::string bytes;
  };
  std::deque<Pending> outbox;
  std::mt19937 rng(config_.noise_seed);
  const double byte_time = 10.0 / std::max(300, config_.baud);
  double line_free_at = 0.0;  // the serial line sends one byte after another
  while (running_) {
    double wait = 0.02;
    if (!outbox.empty()) wait = std::max(0.0, std::min(wait, outbox.front().due - steadySeconds()));
    pollfd p{master_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(wait * 1000.0 + 0.5));
    const double t = steadySeconds();
    const bool unpowered = t < powered_at_;
    if (!unpowered && reset_pending_) {
      // Power is back and the reset is over: a fresh unit, as at power-up, that announces itself.
      {
        std::lock_guard<std::mutex> lock(mutex_);
        sim_ = PtuSimulator(config_.unit);
      }
      reset_pending_ = false;
      const std::string banner = "!T!T!P!P\r\n";
      line_free_at = std::max(t, line_free_at) + banner.size() * byte_time;
      outbox.push_back({line_free_at, banner});
    }
    if (r > 0 && (p.revents & POLLIN)) {
      char buf[512];
      const ssize_t n = ::read(master_, buf, sizeof(buf));
      if (n > 0 && unpowered) {
        outbox.clear();  // nothing is answered, and what was on its way is lost with the power
      } else if (n > 0) {
        const std::string in(buf, static_cast<std::size_t>(n));
        for (char c : in) commands_seen_ += (c == ' ' || c == '\n') ? 1 : 0;
        std::string reply;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          reply = sim_.receive(in, t);
        }
        if (!silent_ && !reply.empty()) {
          std::string noise;
          for (int i = 0; i < noise_bytes_; ++i) noise.push_back(static_cast<char>('A' + rng() % 26));
          if (!noise.empty()) noise += "\r\n";
          const std::string bytes = noise + reply;
          const double start = std::max(t + config_.reply_latency_s, line_free_at);
          line_free_at = start + bytes.size() * byte_time;
          outbox.push_back({line_free_at, bytes});
        }
      }
    }
    while (!outbox.empty() && outbox.front().due <= steadySeconds()) {
      const std::string& b = outbox.front().bytes;
      if (::write(master_, b.data(), b.size()) < 0 && errno != EAGAIN) break;
      outbox.pop_front();
    }
  }
}

}  // namespace stm
