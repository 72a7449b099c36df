#!/usr/bin/env bash
# Builds the package in a catkin workspace at .ws (the repository is linked in as its only package).
set -euo pipefail
source "$(dirname "$0")/common.sh"
mkdir -p "$STM_WS/src"
ln -sfn "$STM_REPO" "$STM_WS/src/stereo_terrain_mapping"
cd "$STM_WS"
catkin_make -j2 -DCMAKE_BUILD_TYPE=Release \
  -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
  -Dstereo_terrain_mapping_DATA_DIR="$STM_DATA_DIR" "$@"
