# Static transforms of the camera head (REP-103: metres and radians; rpy = fixed-axis roll, pitch, yaw,
# applied as R = Rz(yaw) Ry(pitch) Rx(roll)). Loaded by launch/pipeline.launch into the static_tf nodelet,
# read by stm_synth to render the synthetic sequence, and rewritten by the calibration nodelet.
# The pan and tilt joints between ptu_base_link, ptu_pan_link and ptu_tilt_link come from the PTU.
static_transforms:
  - parent: base_link
    child: ptu_base_link
    xyz: [0.40, 0.0, 0.30]
    rpy: [0.0, 0.0, 0.0]
  # The camera is mounted pitched down 30 deg on the tilt bracket: the PTU's nominal 25 deg tilt then
  # gives the paper's 55 deg downward gaze.
  - parent: ptu_tilt_link
    child: camera_link
    xyz: [0.05, 0.0, 0.10]
    rpy: [0.0, 0.5235987755982988, 0.0]
  - parent: camera_link
    child: camera_left_optical_frame
    xyz: [0.0, 0.06, 0.0]
    rpy: [-1.5707963267948966, 0.0, -1.5707963267948966]
  - parent: camera_link
    child: camera_right_optical_frame
    xyz: [0.0, -0.06, 0.0]
    rpy: [-1.5707963267948966, 0.0, -1.5707963267948966]
# Offset of the tilt axis above the pan link's origin (the PTU's own geometry), metres.
ptu_pan_to_tilt_xyz: [0.0, 0.0, 0.05]
