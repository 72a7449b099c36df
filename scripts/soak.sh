#!/usr/bin/env bash
# A long run: the synthetic sequence looped through the whole pipeline at the camera's rate for --minutes
# (each loop goes back in time, so every stage restarts on it: a soak of restarts as well as of frames),
# the manager's RSS and the stages' frame times sampled every 10 s (scripts/soak_monitor.py). Fails when
# the RSS grows by more than 5 % after the first minute. Not part of the test suite (10 minutes); run it
# before a release or after changing memory management.
#   scripts/soak.sh [--minutes 10] [--scene stairs] [--frames 300] [--rate 1.0] [--out DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
minutes=10 scene=stairs frames=300 rate=1.0 out=/tmp/stm_soak
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --scene) scene=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
stm_source_ws
mkdir -p "$out"
export ROS_MASTER_URI=http://localhost:11397
rosrun stereo_terrain_mapping stm_synth --out "$out/sequence" --scene "$scene" --frames "$frames" --no-frame-files > "$out/synth.log" 2>&1
roslaunch -p 11397 --no-summary stereo_terrain_mapping pipeline.launch use_sim_time:=true robot_description:=false \
  enable_static_tf:=true output_dir:="$out" > "$out/pipeline.log" 2>&1 &
launch=$!
trap 'kill $launch 2>/dev/null; kill $play 2>/dev/null; wait 2>/dev/null || true' EXIT
pid=""
for _ in $(seq 1 60); do
  pid=$(pgrep -f "__name:=stm_manager" | head -1 || true)
  [ -n "$pid" ] && break
  sleep 1
done
[ -n "$pid" ] || { echo "soak: no manager"; exit 1; }
rosbag play --clock --loop --delay=3 --rate="$rate" -q "$out/sequence/sequence.bag" > "$out/play.log" 2>&1 &
play=$!
echo "soak: $scene, $frames frames looped at rate $rate for $minutes min; manager pid $pid; samples in $out/soak.csv"
/usr/bin/python3 "$here/soak_monitor.py" --pid "$pid" --out "$out/soak.csv" --duration $((minutes * 60))
