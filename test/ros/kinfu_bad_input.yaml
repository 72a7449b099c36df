# A bare depth camera: map is the first camera frame, nothing to look up in tf.
base_frame: ""
odom_frame: ""
use_imu_prior: false
icp_fine_stride: 1   # 320x240 frames: every pixel at the finest level
