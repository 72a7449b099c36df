// Prints the head's URDF, generated from a calibration yaml and the PTU-D46's limits: the launch files load
// it as robot_description (`command="rosrun stereo_terrain_mapping stm_head_urdf --calibration FILE"`), so
// the calibration stays the one source of the head's geometry.
//   stm_head_urdf --calibration FILE [--out FILE] [--no-visuals]
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "command_line.h"
#include "stereo_terrain_mapping/ros/head_urdf.h"

int main(int argc, char** argv) {
  std::string calibration_path, out_path;
  stm::HeadUrdfOptions options;
  try {
    stm::CommandLine cl(argc, argv);
    while (cl.next()) {
      if (cl.flag() == "--calibration") calibration_path = cl.value();
      else if (cl.flag() == "--out") out_path = cl.value();
      else if (cl.flag() == "--no-visuals") options.visuals = false;
      else cl.unknown();
    }
    if (calibration_path.empty()) throw std::invalid_argument("--calibration FILE is required");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_head_urdf: %s\nusage: stm_head_urdf --calibration FILE [--out FILE] [--no-visuals]\n",
                 e.what());
    return 2;
  }
  try {
    // The limits are the PTU-D46-17's nominal ones (the driver reads the unit's own at connect and clamps to
    // those; a URDF is static).
    const std::string urdf = stm::headUrdf(stm::loadCalibrationYaml(calibration_path), stm::paperPtuLimits(), options);
    if (out_path.empty()) {
      std::cout << urdf;
    } else {
      std::ofstream out(out_path);
      out << urdf;
      if (!out) throw std::runtime_error("cannot write " + out_path);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "stm_head_urdf: %s\n", e.what());
    return 1;
  }
  return 0;
}
