// stm_ptu_simulator: a simulated FLIR PTU-D46 on a pseudo-terminal, for the demo, the launch files and
// anyone without the unit at hand. The PTU nodelet opens --link as its serial port.
//
//   stm_ptu_simulator --link /tmp/ptu [--latency S] [--baud N] [--acceleration POS_PER_S2] [--no-combined-query]
// Runs from a launch file too (ROS remapping arguments, NAME:=VALUE, are ignored).
#include <csignal>
#include <cstdio>
#include <string>
#include <thread>

#include "command_line.h"
#include "stereo_terrain_mapping/core/ptu/pty_simulator_server.h"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  stm::PtySimulatorConfig config;
  config.link_path = "/tmp/stm_ptu";
  try {
    stm::CommandLine cl(argc, argv);
    while (cl.next()) {
      if (cl.flag() == "--link") config.link_path = cl.value();
      else if (cl.flag() == "--latency") config.reply_latency_s = cl.real();
      else if (cl.flag() == "--baud") config.baud = cl.integer();
      else if (cl.flag() == "--acceleration") config.unit.acceleration = cl.integer();
      else if (cl.flag() == "--no-combined-query") config.unit.has_combined_query = false;
      else if (cl.flag().find(":=") != std::string::npos) continue;  // roslaunch's __name:= and __log:=
      else cl.unknown();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_ptu_simulator: %s\n", e.what());
    return 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  stm::PtySimulatorServer server(config);
  if (!server.start()) {
    std::fprintf(stderr, "stm_ptu_simulator: %s\n", server.error().c_str());
    return 1;
  }
  std::printf("stm_ptu_simulator: PTU-D46 simulator on %s\n", server.devicePath().c_str());
  std::fflush(stdout);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  server.stop();
  return 0;
}
