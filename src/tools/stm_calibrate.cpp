// stm_calibrate: camera-to-robot calibration of the stereo pair from a recorded samples file (one sample a
// line: "u_r v_r u_l v_l x y z", the marker's pixel in the right and left images and its position in the
// reference frame, metres). Solves from no initial guess (a direct linear transform, then Levenberg-Marquardt)
// and writes the updated head calibration, camera_info files and the full models into --out.
//
//   stm_calibrate --samples FILE [--out DIR] [--calibration config/calibration.yaml] [--reference ptu_tilt_link]
//                 [--width 640] [--height 480] [--free default|all|NAME,NAME,...] [--huber PX]
#include <sys/stat.h>

#include <cstdio>
#include <sstream>
#include <string>

#include "command_line.h"
#include "stereo_terrain_mapping/ros/calibration_output.h"

namespace {

std::array<bool, stm::CameraModel::kNumParams> parseFree(const std::string& text) {
  if (text == "default") return stm::SolverOptions::defaultFree();
  std::array<bool, stm::CameraModel::kNumParams> f{};
  if (text == "all") {
    f.fill(true);
    return f;
  }
  std::stringstream ss(text);
  std::string name;
  while (std::getline(ss, name, ',')) {
    bool known = false;
    for (int i = 0; i < stm::CameraModel::kNumParams; ++i)
      if (name == stm::CameraModel::parameterNames()[i]) f[i] = known = true;
    if (!known) throw std::invalid_argument("--free: unknown parameter '" + name + "'");
  }
  return f;
}

void report(const char* name, const stm::CameraSolution& s) {
  constexpr double kDeg = 180.0 / M_PI;
  if (!s.ok) {
    std::printf("%s camera: FAILED: %s\n", name, s.error.c_str());
    return;
  }
  const stm::CameraModel& m = s.model;
  std::printf("%s camera: %d samples, rms %.3f px (max %.2f), %d iterations, %.1f ms\n", name, s.samples, s.rms_px,
              s.max_px, s.iterations, 1e3 * s.seconds);
  std::printf("  position %.4f %.4f %.4f m (+- %.2f %.2f %.2f mm)\n", m.position.x(), m.position.y(), m.position.z(),
              1e3 * s.stddev[0], 1e3 * s.stddev[1], 1e3 * s.stddev[2]);
  std::printf("  rpy %.3f %.3f %.3f deg (+- %.3f %.3f %.3f)\n", m.rpy.x() * kDeg, m.rpy.y() * kDeg, m.rpy.z() * kDeg,
              s.stddev[3] * kDeg, s.stddev[4] * kDeg, s.stddev[5] * kDeg);
  std::printf("  fx %.2f fy %.2f x0 %.2f y0 %.2f px; k1 %.4f k2 %.4f p1 %.5f p2 %.5f\n", m.fx, m.fy, m.x0, m.y0,
              m.distortion[0], m.distortion[1], m.distortion[5], m.distortion[6]);
}

}  // namespace

int main(int argc, char** argv) {
  std::string samples_path, out_dir = ".", calibration_path, reference = "ptu_tilt_link";
  int width = 640, height = 480;
  stm::SolverOptions options;
  try {
    stm::CommandLine cl(argc, argv);
    while (cl.next()) {
      if (cl.flag() == "--samples") samples_path = cl.value();
      else if (cl.flag() == "--out") out_dir = cl.value();
      else if (cl.flag() == "--calibration") calibration_path = cl.value();
      else if (cl.flag() == "--reference") reference = cl.value();
      else if (cl.flag() == "--width") width = cl.integer();
      else if (cl.flag() == "--height") height = cl.integer();
      else if (cl.flag() == "--free") options.free = parseFree(cl.value());
      else if (cl.flag() == "--huber") options.huber_px = cl.real();
      else cl.unknown();
    }
    if (samples_path.empty()) throw std::invalid_argument("--samples FILE is required");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_calibrate: %s\n", e.what());
    return 2;
  }
  try {
    const auto samples = stm::readSamplesFile(samples_path);
    const stm::StereoSolution sol = stm::solveStereo(samples, stm::CameraModel(), stm::CameraModel(), false, options);
    report("left", sol.left);
    report("right", sol.right);
    if (!sol.ok()) return 1;
    ::mkdir(out_dir.c_str(), 0755);
    stm::HeadCalibration cal;
    if (!calibration_path.empty()) cal = stm::loadCalibrationYaml(calibration_path);
    stm::applyStereoSolution(sol.left.model, sol.right.model, reference, &cal);
    stm::saveCalibrationYaml(out_dir + "/calibration.yaml", cal, "written by stm_calibrate from " + samples_path);
    std::string warning;
    stm::saveCameraInfoYamls(out_dir + "/left.yaml", out_dir + "/right.yaml", sol.left.model, sol.right.model, width,
                             height, &warning);
    if (!warning.empty()) std::printf("warning: %s\n", warning.c_str());
    stm::saveSolutionYaml(out_dir + "/stereo_model.yaml", sol, reference);
    std::printf("wrote %s/calibration.yaml, left.yaml, right.yaml, stereo_model.yaml\n", out_dir.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_calibrate: %s\n", e.what());
    return 1;
  }
  return 0;
}
