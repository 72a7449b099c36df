#!/usr/bin/env bash
# Converts shared/data's EuRoC stretch into a bag in a fresh temporary folder (stm_dataset_to_bag) and plays
# it with --clock. Usage (from a .test): play_euroc_bag.sh DATA_DIR [rosbag play args...]
set -euo pipefail
data=${1:?data dir}
shift
dir=$(mktemp -d /tmp/stm_euroc_bag.XXXXXX)
trap 'rm -rf "$dir"' EXIT
rosrun stereo_terrain_mapping stm_dataset_to_bag --euroc "$data/euroc_V1_01_micro/mav0" --out "$dir/euroc.bag" >&2
# shellcheck source=replay_rate.sh
source "$(dirname "$0")/replay_rate.sh"
rosbag play --clock --delay=2 "${play_args[@]}" "$dir/euroc.bag"
