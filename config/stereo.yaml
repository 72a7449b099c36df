# Stereo nodelet defaults (cfg/Stereo.cfg documents each; units: pixels unless named).
min_disparity: 10
num_disparities: 64
window_size: 9
prefilter_cap: 31
subpixel: 0
uniqueness_ratio: 0
left_right_check: false
temporal_fill: true
median_fill: true
speckle_window_size: 100
speckle_range: 1.0
approximate_sync: false
