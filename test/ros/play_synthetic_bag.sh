#!/usr/bin/env bash
# Renders a short synthetic sequence into a fresh temporary folder and plays it with --clock.
# Usage (from a .test): play_synthetic_bag.sh SCENE FRAMES [--joint-states-only] [--real-camera] [--fisheye]
#                       [rosbag play args...]
# --joint-states-only: a bag without the head's tf (robot_state_publisher makes it from the joint states).
# --real-camera: the renderer's real-camera effects (vignetting, blur, shot noise, rectification error).
# --fisheye: the images through a fisheye lens with equidistant camera_info (stm_synth --fisheye).
set -euo pipefail
scene=${1:-stairs}
frames=${2:-30}
shift 2 || true
synth_args=()
if [ "${1:-}" = "--joint-states-only" ]; then synth_args+=(--joint-states-only); shift; fi
if [ "${1:-}" = "--real-camera" ]; then synth_args+=(--real-camera); shift; fi
if [ "${1:-}" = "--fisheye" ]; then synth_args+=(--fisheye); shift; fi
dir=$(mktemp -d /tmp/stm_test_bag.XXXXXX)
trap 'rm -rf "$dir"' EXIT
rosrun stereo_terrain_mapping stm_synth --out "$dir" --scene "$scene" --frames "$frames" --no-frame-files "${synth_args[@]}" >&2
# --delay lets subscribers connect before the first message; the checker waits on data, not on time.
# shellcheck source=replay_rate.sh
source "$(dirname "$0")/replay_rate.sh"
rosbag play --clock --delay=2 "${play_args[@]}" "$dir/sequence.bag"
