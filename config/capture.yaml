# Capture nodelet (stereo_terrain_mapping/capture). Tunables (trigger, pixel format, rate, exposure, gain,
# region, pairing) are in cfg/Capture.cfg; these are read once at start.
left_device_id: Fake_1                # GenICam ids as arv-tool-0.8 lists them
right_device_id: Fake_1
enable_fake_interface: true           # Aravis' in-process fake cameras (Fake_1); false on the robot
left_frame_id: camera_left_optical_frame
right_frame_id: camera_right_optical_frame
lazy: true                            # acquire only while someone subscribes
reconnect_min: 0.5                    # s, first retry after a camera is lost; doubles up to reconnect_max
reconnect_max: 5.0                    # s
