// Kalibr's calibration of a stereo pair (camchain.yaml, or camchain-imucam.yaml with the IMU) and the
// pair's image folders, as most users of their own stereo camera have them: the same AslStereoSequence as
// an EuRoC folder gives, for stm_dataset_to_bag.
//
// camchain: cam0 (left) and cam1 (right), each with camera_model pinhole, intrinsics [fu, fv, pu, pv],
// resolution [w, h], distortion_model radtan with distortion_coeffs [k1, k2, p1, p2], equidistant with
// [k1, k2, k3, k4] (a fisheye lens; the two cameras must share the model), or none; cam1 with
// T_cn_cnm1 (points from cam0's frame into cam1's); T_cam_imu (points from the IMU's frame into the
// camera's) when the calibration included the IMU. The body frame is the IMU's when cam0 has T_cam_imu,
// cam0's otherwise.
// Image folders: an ASL folder (data.csv and data/) or plain files named by their timestamp in
// nanoseconds (Kalibr's bagcreater layout, "1403715273262142976.png"). Left and right images pair when
// their stamps are within pair_tolerance_ns.
// IMU: an optional csv in EuRoC's / Kalibr's columns (t [ns], w_x, w_y, w_z [rad/s], a_x, a_y, a_z
// [m/s^2]), in the IMU's frame.
#pragma once

#include <cstdint>
#include <string>

#include "stereo_terrain_mapping/core/stereo/euroc_dataset.h"

namespace stm {

struct KalibrSources {
  std::string camchain_yaml;
  std::string left_dir, right_dir;
  std::string imu_csv;  // empty: no IMU
  int64_t pair_tolerance_ns = 1000000;  // 1 ms
};

// Throws std::runtime_error naming the file and key on anything missing or malformed.
AslStereoSequence loadKalibrStereo(const KalibrSources& sources);

}  // namespace stm
