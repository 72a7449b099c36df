#include "stereo_terrain_mapping/core/ptu/compensation_simulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "stereo_terrain_mapping/core/ptu/ptu_protocol.h"

namespace stm {

GazeErrors simulateGazeCompensation(const TerrainScene& scene, const CompensationSimConfig& config, bool compensate) {
  TrotConfig trot = config.trot;
  trot.ptu_compensation = 0.0;  // the body only: the head is what we simulate here
  const TrotMotion motion(trot, scene);
  const PointingKinematics kinematics(config.head);
  const CameraHead head(config.head);
  GazeController controller(config.gaze, config.gains, config.head);
  PtuSimulator unit(config.unit);
  const PtuLimits& lim = config.unit.limits;
  const double accel = config.unit.acceleration * lim.pan.radPerPosition();
  controller.setRanges({lim.pan.minRad(), lim.pan.maxRad(), lim.pan.maxSpeedRad(), accel},
                       {-lim.tilt.maxRad(), -lim.tilt.minRad(), lim.tilt.maxSpeedRad(), accel});
  std::mt19937 rng(config.seed);
  std::normal_distribution<double> noise(0.0, config.gyro_noise_rad_s);

  // Start at the nominal joints for the initial attitude, at rest.
  const BodyState s0 = motion.state(0.0);
  const Eigen::Quaterniond q0(s0.T_map_base.linear());
  controller.updateHeading(q0, 0.0);
  const PanTilt nominal = kinematics.solve(q0.conjugate() * controller.desiredGaze(), PanTilt{0.0, 0.4});
  unit.setPositions(nominal.pan / lim.pan.radPerPosition(), -nominal.tilt / lim.tilt.radPerPosition());
  unit.advanceTo(0.0);
  unit.execute("CV", 0.0);

  const double byte_time = 10.0 / config.baud;
  const double control_dt = 1.0 / config.control_rate_hz, imu_dt = 1.0 / config.imu_rate_hz;
  const double score_dt = 1e-3;
  double next_control = 0.0, next_imu = 0.0;
  Eigen::Quaterniond q_imu = q0;
  Eigen::Vector3d omega_imu = Eigen::Vector3d::Zero();
  PtuJointReading reading{nominal.pan, nominal.tilt, 0.0};
  // An exchange in flight: its commands reach the unit at exec_time, its reply arrives at reply_time.
  bool exec_pending = false, reply_pending = false;
  double carry_pan = 0.0, carry_tilt = 0.0;  // positions/s owed by the lower-speed-limit rounding
  double exec_time = 0.0, reply_time = 0.0, sent_time = 0.0;
  std::string out_batch;
  long pending_pan = 0, pending_tilt = 0;

  double sum_p = 0.0, sum_y = 0.0, sum_a = 0.0, sum_r = 0.0;
  GazeErrors err;
  for (double t = 0.0; t < config.duration_s; t += score_dt) {
    for (;;) {  // the events due by t, in time order
      double next = next_imu;
      int kind = 0;
      if (compensate && next_control < next) { next = next_control; kind = 1; }
      if (exec_pending && exec_time < next) { next = exec_time; kind = 2; }
      if (reply_pending && reply_time < next) { next = reply_time; kind = 3; }
      if (next > t) break;
      if (kind == 0) {  // an IMU sample
        const BodyState s = motion.state(next);
        q_imu = Eigen::Quaterniond(s.T_map_base.linear());
        omega_imu = s.omega_base + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
        controller.updateHeading(q_imu, next);
        next_imu += imu_dt;
      } else if (kind == 1 && (exec_pending || reply_pending)) {
        next_control += control_dt;  // the last exchange is still on the line: this tick is skipped, as the driver's
      } else if (kind == 1) {  // a control cycle: command from the last reading, then one exchange
        const PanTilt u = controller.command(controller.setpoint(q_imu, omega_imu), reading, next);
        // As the driver sends them: never a speed under the unit's lower limit (PtuAxisLimits::acceptedSpeed).
        const long big = std::numeric_limits<long>::max(), small = std::numeric_limits<long>::min();
        out_batch = ptu_cmd::speed(PtuAxis::kPan, lim.pan.acceptedSpeed(lim.pan.clampedSpeed(u.pan), &carry_pan, big, small)) +
                    ptu_cmd::speed(PtuAxis::kTilt, lim.tilt.acceptedSpeed(lim.tilt.clampedSpeed(-u.tilt), &carry_tilt, big, small)) +
                    ptu_cmd::queryBothPositions();
        sent_time = next;
        exec_time = next + config.reply_latency_s + out_batch.size() * byte_time;
        exec_pending = true;
        next_control += control_dt;
      } else if (kind == 2) {  // the unit parses the batch and answers
        const std::string reply = unit.receive(out_batch, next);
        PtuReplyParser parser;
        parser.feed(reply.data(), reply.size());
        std::optional<PtuReply> r, last;
        while ((r = parser.next())) last = r;
        if (last && parsePtuPair(last->text, &pending_pan, &pending_tilt)) {
          reply_time = next + config.reply_latency_s + reply.size() * byte_time;
          reply_pending = true;
        }
        exec_pending = false;
      } else {  // the reply arrives: a new reading, stamped as the driver stamps it
        reading.pan_rad = pending_pan * lim.pan.radPerPosition();
        reading.tilt_rad = -pending_tilt * lim.tilt.radPerPosition();
        reading.stamp = 0.5 * (sent_time + next);
        reply_pending = false;
      }
    }
    unit.advanceTo(t);
    err.max_pan_speed_rad_s = std::max(err.max_pan_speed_rad_s, std::abs(unit.velocity(true)) * lim.pan.radPerPosition());
    err.max_tilt_speed_rad_s = std::max(err.max_tilt_speed_rad_s, std::abs(unit.velocity(false)) * lim.tilt.radPerPosition());
    if (t < config.settle_s) continue;
    const PanTilt joints{unit.position(true) * lim.pan.radPerPosition(), -unit.position(false) * lim.tilt.radPerPosition()};
    const Eigen::Matrix3d R_map_base = motion.T_map_base(t).linear();
    const Eigen::Vector3d axis = R_map_base * kinematics.opticalAxisInBase(joints);
    const Eigen::Vector3d cam_x = R_map_base * head.T_base_left_optical(joints.pan, joints.tilt).linear().col(0);
    const double roll = std::asin(std::clamp(cam_x.z(), -1.0, 1.0));
    sum_r += roll * roll;
    const Eigen::Vector3d want = controller.desiredGaze();
    double pitch, yaw, want_pitch, want_yaw;
    directionAngles(axis, &pitch, &yaw);
    directionAngles(want, &want_pitch, &want_yaw);
    const double ep = pitch - want_pitch, ey = std::remainder(yaw - want_yaw, 2.0 * M_PI);
    const double ea = std::acos(std::clamp(axis.normalized().dot(want), -1.0, 1.0));
    sum_p += ep * ep;
    sum_y += ey * ey;
    sum_a += ea * ea;
    err.max_angle_rad = std::max(err.max_angle_rad, ea);
    ++err.samples;
  }
  if (err.samples > 0) {
    err.rms_pitch_rad = std::sqrt(sum_p / err.samples);
    err.rms_yaw_rad = std::sqrt(sum_y / err.samples);
    err.rms_angle_rad = std::sqrt(sum_a / err.samples);
    err.rms_image_roll_rad = std::sqrt(sum_r / err.samples);
  }
  return err;
}

}  // namespace stm
