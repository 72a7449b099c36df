# Mapping nodelet (stereo_terrain_mapping/kinfu). cfg/Kinfu.cfg documents every tunable with its unit;
# these are the non-reconfigurable ones and any overrides of the defaults.
map_frame: map
odom_frame: odom        # map->odom when tf has odom; otherwise map->base_link. Empty: never odom
base_frame: base_link   # empty: a bare depth camera, map = the first camera frame
imu_frame: ""           # empty: the frame_id of imu/data
output_dir: /tmp/stereo_terrain_mapping   # ~save_world writes only inside this folder
level_map: true         # level map with the IMU attitude at the first frame (z up); heading kept
relevel_window: 2.0     # s: an IMU without orientation that gave less accelerometer at the start re-levels
                        # the map (a restart) over this window once it is in, if the robot stood still; 0: off
publish_tf: true
surface_stride: 2       # mapping/surface: a point every 2nd full-resolution row and column (77k at VGA)
tf_timeout: 0.05        # wall-clock seconds to wait for a transform at a frame's stamp (sim time may stop)
skip_model_updates_when_behind: true   # a newer frame waiting: the tracked one may skip integration and ray cast
                                       # (max_skipped_model_updates in a row, cfg/Kinfu.cfg); tracking keeps every frame
skip_min_level: 0                      # updates skipped in a row even when keeping up: 1 = the model on every 2nd frame
