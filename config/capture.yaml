# Capture nodelet (stereo_terrain_mapping/capture). Tunables (trigger, pixel format, rate, exposure, gain,
# region, pairing) are in cfg/Capture.cfg; these are read once at start.
# Device ids and enable_fake_interface come from pipeline.launch's arguments (left_device_id,
# right_device_id, enable_fake_interface); a node loading this file alone sets them as parameters.
left_frame_id: camera_left_optical_frame
right_frame_id: camera_right_optical_frame
lazy: true                            # acquire only while someone subscribes
reconnect_min: 0.5                    # s, first retry after a camera is lost; doubles up to reconnect_max
reconnect_max: 5.0                    # s
hardware_trigger_source: Line1        # the GenICam line both cameras are triggered on with trigger:=hardware
buffers: 8                            # stream buffers per camera, 2..64 (frames the driver may hold)
packet_size: 0                        # GigE Vision packet size, bytes (9000 with jumbo frames); 0: the camera's
