// The compensation loop closed in simulated time: the synthetic trot moves the body, an IMU samples it,
// the gaze controller commands the simulated unit through the protocol, with the serial line's latency
// and byte times, and the camera's gaze is scored against the desired one. Deterministic (seeded), so
// a test can assert the compensation bound and the benchmark can print it.
#pragma once

#include "stereo_terrain_mapping/core/ptu/gaze_controller.h"
#include "stereo_terrain_mapping/core/ptu/ptu_simulator.h"
#include "stereo_terrain_mapping/core/synthetic/trot_motion.h"

namespace stm {

struct CompensationSimConfig {
  TrotConfig trot;
  GazeConfig gaze;
  PdGains gains;
  PtuSimulatorConfig unit;
  CameraHeadConfig head;
  double duration_s = 20.0;
  double settle_s = 2.0;          // not scored: the loop and the heading filter start up
  double control_rate_hz = 60.0;  // the paper's unit: at most 60 Hz
  double imu_rate_hz = 200.0;
  double gyro_noise_rad_s = 0.003;  // white, per sample
  double reply_latency_s = 0.002;   // the unit's processing, each way
  int baud = 38400;
  unsigned seed = 7;
};

struct GazeErrors {
  double rms_pitch_rad = 0.0;  // optical axis' depression against the desired one
  double rms_yaw_rad = 0.0;    // its heading against the desired heading
  double rms_angle_rad = 0.0;  // the angle between the two directions
  double max_angle_rad = 0.0;
  // The image's roll about the optical axis (the camera's x axis against the horizontal): what two axes
  // cannot cancel.
  double rms_image_roll_rad = 0.0;
  double max_pan_speed_rad_s = 0.0, max_tilt_speed_rad_s = 0.0;  // what the unit had to do
  int samples = 0;
};

// compensate = false holds the head at its nominal joints for the whole run.
GazeErrors simulateGazeCompensation(const TerrainScene& scene, const CompensationSimConfig& config, bool compensate);

}  // namespace stm
