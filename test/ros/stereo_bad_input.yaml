# The bad-input test's pairs are 320x240 with a 30 px disparity.
min_disparity: 10
num_disparities: 48
window_size: 9
