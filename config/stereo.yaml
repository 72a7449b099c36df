# Stereo nodelet defaults (cfg/Stereo.cfg documents each; units: pixels unless named).
# 0: the paper's SAD (fastest); 1: semi-global matching (denser, SGBM's accuracy with 4 paths at about 2x
# StereoBM's time on a 2-core VM, less than SGBM's: README, stereo benchmark).
matcher: 0
min_disparity: 10
num_disparities: 64
window_size: 9
prefilter_cap: 31
subpixel: 0
uniqueness_ratio: 0
left_right_check: false
temporal_fill: true
median_fill: true
saturation_level: 250         # grey levels; flat windows more than max_saturated_fraction saturated give no depth
max_saturated_fraction: 0.5
texture_threshold: 0.0        # mean |edge| in the window, grey levels; 0 = off (see README for the measurements)
speckle_window_size: 100
speckle_range: 1.0
# Semi-global mode only (matcher: 1).
sgm_paths: 4                  # 3 (one pass, fastest), 4 (left, right, up, down) or 8 (and the diagonals)
sgm_cost: 0                   # 0: edge SAD over sgm_window_size; 1: census (census_width x census_height)
sgm_window_size: 5
census_width: 9
census_height: 7
sgm_p1: 20                    # cost units: edge SAD over the window / 32, or census bits
sgm_p1_vertical: 0            # P1 on the paths between rows (less lag on the ground's slant); 0: sgm_p1
sgm_p2: 180                   # at most 255 - the largest cost (8-bit path costs)
sgm_p2_edge: 16.0             # grey levels: P2 halves across an intensity step this large
sgm_left_border: true         # also the left border x < min + num - 1, where SGBM and StereoBM report nothing
approximate_sync: false
# Niceness of the stereo worker thread relative to the manager (Linux). Downstream stages first: when the
# cores are short, stereo at the camera's rate would take the CPU the mapping needs for frames it cannot
# use. Measured on a 2-core VM (scripts/sustainable_rate.sh, stairs, 150 frames): at 4x the mapping took
# 30 -> 44 frames, ATE 76 -> 13 mm, latency median 159 -> 125 ms; at 2x 100 -> 109 frames; at 1x no change.
# 0 gives stereo an equal share (for a machine where other processes at nice 0 would starve it).
worker_nice: 10
# Start each pair just in time for the mapping's next take (it announces it on mapping/ready_at): under
# overload stereo then computes only the pairs the mapping will take, instead of every pair the camera
# sends, and its depth does not wait in the mapping's slot. Pacing is off while no announcement comes (no
# mapping running) and never holds a pair longer than 0.25 s. false: every pair, for a system that wants
# disparity or points at the camera's rate whatever the mapping takes.
pace_to_mapping: true
# Paced, how much of its own time stereo starts ahead of the mapping's next take: 0 when the mapping is
# expected free (the two run one after the other: on two cores they share every core anyway, and the
# overlapped stereo ran at a third of its speed), 1 fully overlapped (a machine with cores to spare).
pace_lead: 0.0
