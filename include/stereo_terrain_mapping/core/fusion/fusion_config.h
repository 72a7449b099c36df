// Parameters of the CPU KinectFusion Large Scale pipeline, with KinFu LS's defaults where it has them.
// The ROS layer reads cfg/Kinfu.cfg into this struct; repairFusionConfig() makes any values usable.
#pragma once

#include <array>
#include <string>

namespace stm {

struct FusionConfig {
  // Depth preprocessing.
  double min_depth_m = 0.3;            // closer measurements are dropped (stereo near limit, Kinect blind zone)
  double max_depth_m = 3.5;            // farther ones are dropped before tracking and integration
  int bilateral_radius_px = 2;         // 5x5 window; KinFu's 13x13 costs 7x more for no gain in ICP accuracy
  double bilateral_sigma_space_px = 4.5;
  double bilateral_sigma_depth_m = 0.03;

  // Projective point-to-plane ICP, frame to model. iterations[0] is the finest level. KinFu's 10, 5, 4 do
  // not converge from a guess several centimetres off (the motion between the frames an overloaded
  // computer takes): on the synthetic stairs at a stride of 4-5 ICP settled 4-5 cm along the walking
  // direction (ATE 29-53 mm); with 10, 10, 20 (and the cross-check below) strides 2-7 give 4.5-10 mm. Each
  // level stops once converged, so the extra coarse iterations cost little where the guess is good.
  std::array<int, 3> icp_iterations{{10, 10, 20}};
  double icp_distance_gate_m = 0.10;   // a correspondence farther apart is rejected
  double icp_angle_gate_deg = 20.0;    // normals differing by more are rejected
  // The depth's noise model, sigma_z = depth_noise_k * z^2 (1/m): stereo's z^2 sigma_d / (f b), 0.0052 for
  // 1/4 px on the synthetic head (f 400 px, b 0.12 m) and 0.0045 on EuRoC's VI-Sensor; a Kinect's is about
  // 0.0015. ICP weights each pair by its inverse variance, floor^2 + sigma_z^2, so that far, noisy pixels
  // do not outvote near ones (0 = unweighted, KinFu's). The ROS layer sets it from camera_info's baseline.
  double depth_noise_k = 0.0052;
  double icp_noise_floor_m = 0.005;   // the model's part of a residual's noise: about a voxel
  // A frame's inliers (min_inlier_fraction, the cross-check's fit): the pixels on the model whose
  // point-to-plane residual is within this many sigmas of that noise model, after ICP. Not the pair gates
  // above: at stereo's noise the frame's own normals fail the angle gate (the synthetic stairs rendered with
  // withRealCameraEffects: 22 % of the pixels passed it at the true pose, and every frame was lost).
  double icp_agreement_sigmas = 3.0;
  // Pixel step at the finest level: 2 uses a quarter of the pixels (still ~70k pairs at 640x480), which
  // costs 0.1 mm ATE on 7-Scenes and saves three quarters of the finest iterations.
  int icp_fine_stride = 2;
  // Pixel step at level 1 (half resolution). Its pixels at step 1 are as many as the finest level's at
  // step 2, against the same ray-cast model (FusionConfig::raycast_level 1): 2 takes a quarter of them.
  // stm_fusion_benchmark (2-core EPYC VM, Zen 5): ICP 1.3 -> 0.9 ms a frame, 7-Scenes ATE 13.61 -> 13.62 mm;
  // the strided replays' ATE unchanged (0.6-1.0 mm with the gyro, 0.6-0.9 mm without) and EuRoC's still
  // camera 5.32 -> 5.27 mm. (Before the coarse level's damping, step 2 here sent the stairs' stride-3 replay
  // without a gyro 17 mm off; dropping the level instead lost the stepping stones at stride 8: 65 mm.)
  int icp_mid_stride = 2;
  // An increment smaller than this (rad, and m) ends a level's iterations: 2^level times icp_convergence
  // on the coarser levels (levels 1 and 2: 2e-5 and 4e-5), icp_fine_convergence on the finest. A coarse
  // level must bring the next one into its basin: at 3e-5 a stride-3 replay of the stairs without a gyro
  // ended 18 mm off instead of 0.7 (before icp_coarse_damping, when that replay's figure also depended on
  // the SIMD target). The finest level's last iterations were steps of hundredths of a
  // millimetre back and forth on stereo noise; 3e-5 there (0.03 mm at 1 m) ends them: on the stairs' stereo
  // depth at the camera's rate the finest level took 3 iterations (median) instead of 5.5 and ICP 8.4 ms
  // a frame instead of 10.3 (2-core EPYC VM, StereoBM 15 ms); the strided replays, EuRoC and 7-Scenes
  // kept their figures (7-Scenes' Kinect depth converges sooner either way).
  double icp_convergence = 1e-5;
  double icp_fine_convergence = 3e-5;
  // Levenberg-Marquardt damping at the coarsest level: icp_coarse_damping times the normal matrix's largest
  // eigenvalue is added to every eigenvalue in the first iteration, times icp_coarse_damping_decay less in
  // each one after (0.1, 0.03, 0.009, ...). A weakly constrained direction (the length of a stair's edge,
  // eigenvalue ~0.5 % of the largest) is held for the first iterations, while the first correspondences of
  // a guess several degrees off are still wrong, and released once the strong directions have converged.
  // Undamped, the first step slid 39 mm along the stairs' edges from a guess 10 mm off along them (57 mm
  // in all) and 3 deg off, into a basin 35 mm from the true pose; whether it did depended on the SIMD target's rounding. Without a gyro
  // the stairs' strided replays (test_fusion_strided) at strides 3, 4, 6 and 8 then gave ATE 0.6-21.5,
  // 15.4-15.9, 30.7-31.3 and 20 mm over the x86 targets; damped, 0.6-0.9 mm at every stride and target,
  // with the gyro's figures, 7-Scenes' ATE and EuRoC's stillness unchanged (0 = undamped Gauss-Newton).
  double icp_coarse_damping = 0.1;
  double icp_coarse_damping_decay = 0.3;
  // ICP's finest-level points from the raw depth rather than the bilateral-filtered one (the normals stay
  // filtered). The filter deforms slanted and curved surfaces the same way each frame, and frame-to-model
  // tracking then drifts: 0.7 % of the distance walked on test_fusion_long_walk's corridor (55 mm over
  // 20 m; 6.4 mm with this on). On EuRoC's real stereo the track follows the left image's own motion
  // (test_euroc_tracking) to 0.18 px rms instead of 0.41, and V1_01's ground truth to 1.13 mm instead of
  // 1.16 (mean offset removed); 7-Scenes' ATE 13.62 -> 13.75 mm. (It was off while EuRoC's stretch was
  // taken for a still camera, which it is not: 5.8 mm and 0.21 deg from the first frame with it, 5.4 mm and
  // 0.15 deg without.)
  bool icp_vertices_from_raw_depth = true;
  // ICP's sample grid balanced against the half-resolution model (SampleGrid, depth_pyramid.h): at step 2
  // the plain grid's samples all round to model pixels on the same side. Measured balanced against plain:
  // a still camera fed one EuRoC pair 40 times 0.4 mm against 1.7 mm of drift (with fresh sensor noise on
  // each frame the two are alike: 2.6-3.5 against 2.5-3.5 mm over 95 frames); V1_01's stretch 5.5 against
  // 5.8 mm from the first pose, its truth 1.7 against 2.0 mm RMSE; the image-motion check 0.20 against
  // 0.18 px rms; 7-Scenes 13.80 against 13.75 mm; the synthetic strided replays 0.6-1.3 against 0.6-1.1 mm;
  // test_fusion_long_walk 56 against 43 mm; the stepping-stones bag's terrain 10.13 against 9.58 mm RMSE,
  // over its 1 cm goal (its edge cells flip with any small change of the track: 9.94 with another unbiased
  // variant). With step gaps across the line of sight left unknown (TerrainConfig::step_gap_cells, 2026-12-25)
  // the stones hold with it (8.42 against 7.96 mm; stairs 4.86 against 4.75), but EuRoC's image-motion check
  // gave 0.20 against 0.18 px rms, V1_01 5.49 against 5.78 mm from the first pose and the long walk 55.9
  // against 43 mm: mixed, so still off.
  bool icp_balanced_samples = false;
  bool use_imu_prior = true;           // rotate the initial guess by the IMU's rotation since the last frame
  // Further initial guesses (see motion_prior.h), tried in turn until one passes the tracking tests: the
  // odom frame's motion from tf (leg odometry, a state estimator) and the constant-velocity prediction
  // from the last two accepted poses, no further apart or ahead than constant_velocity_max_gap_s.
  bool use_odom_prior = true;
  bool use_constant_velocity = true;
  double constant_velocity_max_gap_s = 1.0;
  // A frame tracked from the gyro or held guess whose pose disagrees with the odom or constant-velocity
  // prediction by more than cross_check_m or cross_check_deg is tracked from that prediction too, and the
  // result with the larger share of inliers kept: one more ICP, on the frames after a gap mostly.
  bool cross_check_predictions = true;
  double cross_check_m = 0.02;
  double cross_check_deg = 2.0;
  // When the caller is behind (a newer frame already waits), a tracked frame may skip integration and the
  // ray cast, at most this many in a row: the next frame is then tracked against the last model. 0: every
  // tracked frame updates the model.
  int max_skipped_model_updates = 2;

  // Tracking failure: any of these marks a frame lost.
  double min_valid_fraction = 0.05;        // of the finest level's pixels with a vertex and a normal
  // Of the valid pixels that project onto the ray-cast model (pixels beyond the volume or the model's
  // extent have nothing to pair with and do not count against the frame), the fraction that found a gated
  // correspondence.
  double min_inlier_fraction = 0.25;
  double min_overlap_fraction = 0.10;      // of the valid pixels, those that project onto the model
  // ICP's 6x6 normal matrix: eigen-directions weaker than icp_degenerate_ratio times the strongest get no
  // update (they keep the initial guess); more than max_degenerate_directions of them is a failure (a
  // plane leaves three: two translations and the rotation about its normal).
  double icp_degenerate_ratio = 1e-5;
  int max_degenerate_directions = 1;
  double max_translation_per_frame_m = 0.15;
  double max_rotation_per_frame_deg = 15.0;
  // Over a longer time since the last frame tracked (frames skipped), the jump allowed grows at these
  // speeds: a trotting quadruped's 1 m/s and a head turning at 90 deg/s.
  double max_speed_mps = 1.0;
  double max_turn_rate_dps = 90.0;
  int lost_frames_before_reset = 30;       // then the volume is cleared and mapping restarts at the held pose

  // TSDF volume: a cube of side volume_size_m at volume_resolution voxels per side (a power of two).
  double volume_size_m = 3.0;
  int volume_resolution = 512;
  double truncation_m = 0.03;
  // A measurement updates the voxels up to this many of its noise sigmas (depth_noise_k z^2) behind it when
  // that is more than truncation_m (see TsdfVolume::integrate); 0: one truncation, KinFu's. Stereo's noise at
  // 2 m (2 cm) is most of a 3 cm truncation, and dropping the short measurements biased the surface: EuRoC's
  // still camera moved 8.9 mm with 0, 5.3 mm with 3 (6 cm truncation instead: 5.9 mm). Synthetic stairs
  // bag RMSE 4.93 -> 4.78 mm, stones 9.30 -> 9.55 mm; 7-Scenes unchanged (a Kinect's noise is under it).
  double integration_noise_sigmas = 3.0;
  int max_weight = 128;                    // running-average weight cap: old surface can still be revised

  // Pyramid level the model is ray cast at: 0 full resolution (KinFu), 1 half (the default): a quarter of
  // the rays, still denser than ICP's stride-2 finest level samples. stm_fusion_benchmark on the 2-core
  // EPYC VM: ray cast 14.9 -> 6.6 ms, the whole frame 33 -> 26 ms; 7-Scenes ATE 13.32 -> 13.62 mm, the
  // synthetic strided runs 0.6-1.2 mm either way, EuRoC's still camera 8.9 -> 8.3 mm. (Level 1 drifted on
  // the stairs until the normals were taken from central differences: the forward difference's half-pixel
  // offset is a whole pixel at full resolution there.)
  int raycast_level = 1;

  // Large scale: the volume shifts when the point distance_camera_target_m ahead of the camera moves more
  // than shift_threshold_m from the volume centre.
  double distance_camera_target_m = 1.5;
  double shift_threshold_m = 1.5;

  // World model (OctoMap) of what leaves the volume.
  double world_resolution_m = 0.02;
  // The world model keeps the surface within this distance of the volume's centre (metres; 0 = all of
  // it), pruned each time the volume has moved a quarter of it: without a bound its octree grows with the
  // ground walked over, 2.8 MB per 10 m of test_fusion_long_walk's corridor; 30 m keeps it near 10 MB.
  double world_keep_radius_m = 30.0;
  int world_min_weight = 2;                // voxels seen fewer times are not exported
};

// depth_noise_k of a Kinect-style structured-light camera (about 1.5 mm at 1 m, 6 mm at 2 m): for the
// 7-Scenes and TUM RGB-D sequences. On 7-Scenes redkitchen ATE 13.2 mm with it, 13.6 unweighted.
constexpr double kStructuredLightDepthNoise = 0.0015;

// Clamps values into working ranges (resolution a power of two in [64, 1024], positive sizes, ordered
// depth range) and returns a description of each repair made, empty when none was needed.
std::string repairFusionConfig(FusionConfig* config);

}  // namespace stm
