# Terrain nodelet (stereo_terrain_mapping/terrain). cfg/Terrain.cfg documents every tunable with its unit;
# these are the non-reconfigurable ones and any overrides of the defaults.
map_frame: map                          # the grid's frame: gravity-aligned, z up (the mapping levels it)
base_frame: base_link                   # centres the grid, gives the heading and the ground level
sensor_frame: camera_left_optical_frame # ranges for the height noise model; empty: the cloud's origin
output_dir: /tmp/stereo_terrain_mapping # ~save writes only inside this folder
tf_timeout: 0.05                        # wall-clock seconds to wait for a transform at a cloud's stamp
# Hips in base_link, metres, [x, y] for LF RF LH RH (HyQ).
hips: [0.3735, 0.207, 0.3735, -0.207, -0.3735, 0.207, -0.3735, -0.207]
hip_height: 0.0                         # metres, in base_link
