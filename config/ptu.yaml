# PTU nodelet (stereo_terrain_mapping/ptu). Tunables of the gaze loop are in cfg/Ptu.cfg (dynamic_reconfigure);
# these are read once at start. The head's geometry comes from config/calibration.yaml, loaded alongside.
port: /dev/ttyUSB0          # serial device (a udev name survives re-plugging; the simulator makes a symlink)
baud: 38400                 # 9600..115200; a 60 Hz loop needs at least 19200
control_rate: 60.0          # Hz, the unit's maximum (the paper)
reply_timeout: 0.1          # s, for one exchange's replies
max_timeouts: 3             # exchanges in a row without replies before the link is reopened
acceleration: 8000          # positions/s^2 set at connect (about 410 deg/s^2); 0 keeps the unit's
reconnect_min: 0.5          # s, first retry after the link is lost; doubles up to reconnect_max
reconnect_max: 5.0          # s
reconnect_silent_max: 1.0   # s: the longest wait while the port opens but the unit is silent (its power-up reset)
park_on_shutdown: true      # drive to the nominal joints when the nodelet stops
base_frame: base_link
ptu_base_frame: ptu_base_link
pan_frame: ptu_pan_link
tilt_frame: ptu_tilt_link
publish_tf: false           # the joints' tf: robot_state_publisher's (the launch files); true without a URDF
pan_joint: ptu_pan
tilt_joint: ptu_tilt
