// stm_ptu_benchmark: the gaze error of the camera on the synthetic trot with the PTU compensating and with
// the head held at its nominal joints (the peer: what the paper had before IV-C), in the same run, on the
// same motion. Closed in simulated time through the simulated unit (speed and acceleration limits, the
// serial line's latency); then the same controller in real time against the simulator on a pseudo-terminal,
// with the driver's own serial I/O, for the cycle rate and round trip that the nodelet would see.
//
//   stm_ptu_benchmark [--duration S] [--scene stairs|stones|rocks|flat] [--realtime S]
//                     [--kp 1/S] [--kd S] [--lead S] [--latency S]   (gains and the unit's latency each way)
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>
#include <algorithm>
#include <cmath>

#include "../src/tools/command_line.h"
#include "stereo_terrain_mapping/core/common/steady_clock.h"
#include "stereo_terrain_mapping/core/ptu/compensation_simulation.h"
#include "stereo_terrain_mapping/core/ptu/ptu_driver.h"
#include "stereo_terrain_mapping/core/ptu/pty_simulator_server.h"

namespace {
constexpr double kDeg = 180.0 / M_PI;

void print(const char* name, const stm::GazeErrors& e) {
  std::printf("%-14s rms pitch %.3f deg  rms yaw %.3f deg  rms angle %.3f deg  max %.3f deg  image roll %.3f deg rms  (pan up to %.1f deg/s, tilt %.1f deg/s)\n",
              name, e.rms_pitch_rad * kDeg, e.rms_yaw_rad * kDeg, e.rms_angle_rad * kDeg, e.max_angle_rad * kDeg, e.rms_image_roll_rad * kDeg,
              e.max_pan_speed_rad_s * kDeg, e.max_tilt_speed_rad_s * kDeg);
}

// The real-time loop: driver over a pty to the simulator, controller at 60 Hz on the synthetic IMU.
void realtime(const stm::TerrainScene& scene, const stm::CompensationSimConfig& config, double seconds) {
  stm::PtySimulatorConfig pc;
  pc.unit = config.unit;
  pc.reply_latency_s = config.reply_latency_s;
  pc.baud = config.baud;
  stm::PtySimulatorServer server(pc);
  if (!server.start()) {
    std::printf("realtime: %s\n", server.error().c_str());
    return;
  }
  stm::PtuDriverConfig dc;
  dc.device = server.devicePath();
  dc.baud = config.baud;
  stm::PtuDriver driver(dc, stm::steadySeconds);
  if (!driver.connect()) {
    std::printf("realtime: %s\n", driver.error().c_str());
    return;
  }
  stm::GazeController controller(config.gaze, config.gains, config.head);
  controller.setRanges(driver.panRange(), driver.tiltRange());
  stm::TrotConfig trot = config.trot;
  const stm::TrotMotion motion(trot, scene);
  std::vector<double> round_trips;
  stm::PtuJointReading reading;
  // Start at the nominal joints, at rest.
  const stm::PointingKinematics kinematics(config.head);
  const Eigen::Quaterniond q0(motion.state(0.0).T_map_base.linear());
  controller.updateHeading(q0, 0.0);
  const stm::PanTilt nominal = kinematics.solve(q0.conjugate() * controller.desiredGaze(), stm::PanTilt{0.0, 0.4});
  driver.moveTo(nominal.pan, nominal.tilt, 1.0);
  for (int i = 0; i < 200 && driver.exchange(0.0, 0.0, &reading); ++i) {
    if (std::abs(reading.pan_rad - nominal.pan) + std::abs(reading.tilt_rad - nominal.tilt) < 2e-3) break;
    driver.moveTo(nominal.pan, nominal.tilt, 1.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  driver.exchange(0.0, 0.0, &reading);
  const double t0 = stm::steadySeconds();
  reading.stamp -= t0;
  double next = t0;
  int cycles = 0, failures = 0, scored = 0;
  double sum_fixed = 0.0, sum_comp = 0.0;
  const double res = config.unit.limits.pan.radPerPosition();
  while (stm::steadySeconds() - t0 < seconds) {
    const double t = stm::steadySeconds() - t0;
    const stm::BodyState s = motion.state(t);
    const Eigen::Quaterniond q(s.T_map_base.linear());
    controller.updateHeading(q, t);
    // Score the gaze as it is now: the unit's own axes, and the head held at the nominal joints.
    if (t > 0.5) {
      double up, ut;
      server.unitPositions(&up, &ut);
      const Eigen::Vector3d want = controller.desiredGaze();
      const Eigen::Vector3d comp = q * kinematics.opticalAxisInBase({up * res, -ut * res});
      const Eigen::Vector3d fixed = q * kinematics.opticalAxisInBase(nominal);
      sum_comp += std::pow(std::acos(std::clamp(comp.normalized().dot(want), -1.0, 1.0)), 2);
      sum_fixed += std::pow(std::acos(std::clamp(fixed.normalized().dot(want), -1.0, 1.0)), 2);
      ++scored;
    }
    const stm::PanTilt u = controller.command(controller.setpoint(q, s.omega_base), reading, t);
    const double sent = stm::steadySeconds();
    if (driver.exchange(u.pan, u.tilt, &reading)) {
      round_trips.push_back(stm::steadySeconds() - sent);
      reading.stamp -= t0;
    } else {
      ++failures;
    }
    ++cycles;
    next += 1.0 / config.control_rate_hz;
    stm::sleepUntilSteady(next);
  }
  if (scored > 0) {
    const double f = std::sqrt(sum_fixed / scored) * kDeg, c = std::sqrt(sum_comp / scored) * kDeg;
    std::printf("realtime gaze error over %.0f s: head fixed %.3f deg, compensated %.3f deg rms, ratio %.3f\n",
                seconds, f, c, c / f);
  }
  std::sort(round_trips.begin(), round_trips.end());
  const double median = round_trips.empty() ? 0.0 : round_trips[round_trips.size() / 2];
  const double p99 = round_trips.empty() ? 0.0 : round_trips[round_trips.size() * 99 / 100];
  std::printf("realtime over a pty at %d baud: %.1f cycles/s, round trip median %.2f ms, p99 %.2f ms, %d failed exchanges, %zu bytes of noise dropped\n",
              config.baud, cycles / seconds, median * 1e3, p99 * 1e3, failures, driver.droppedBytes());
}
}  // namespace

int main(int argc, char** argv) {
  stm::CompensationSimConfig config;
  stm::SceneConfig scene_config;
  double realtime_s = 5.0;
  try {
    stm::CommandLine cl(argc, argv);
    while (cl.next()) {
      if (cl.flag() == "--duration") config.duration_s = cl.real();
      else if (cl.flag() == "--scene") scene_config.type = stm::sceneTypeFromString(cl.value());
      else if (cl.flag() == "--realtime") realtime_s = cl.real();
      else if (cl.flag() == "--kp") config.gains.kp = cl.real();
      else if (cl.flag() == "--kd") config.gains.kd = cl.real();
      else if (cl.flag() == "--lead") config.gains.lead_s = cl.real();
      else if (cl.flag() == "--latency") config.reply_latency_s = cl.real();
      else cl.unknown();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_ptu_benchmark: %s\n", e.what());
    return 2;
  }
  const stm::TerrainScene scene(scene_config);
  const auto t0 = std::chrono::steady_clock::now();
  const stm::GazeErrors fixed = stm::simulateGazeCompensation(scene, config, false);
  const stm::GazeErrors comp = stm::simulateGazeCompensation(scene, config, true);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("synthetic trot on %s, %.0f s simulated (%.0f ms to simulate both), control %.0f Hz, %d baud, %.1f ms latency each way\n",
              stm::toString(scene_config.type).c_str(), config.duration_s, ms, config.control_rate_hz, config.baud,
              config.reply_latency_s * 1e3);
  print("head fixed", fixed);
  print("compensated", comp);
  std::printf("ratio compensated/fixed: pitch %.3f  yaw %.3f  angle %.3f  (target: at most 0.30)\n",
              comp.rms_pitch_rad / fixed.rms_pitch_rad, comp.rms_yaw_rad / fixed.rms_yaw_rad,
              comp.rms_angle_rad / fixed.rms_angle_rad);
  if (realtime_s > 0) realtime(scene, config, realtime_s);
  return 0;
}
