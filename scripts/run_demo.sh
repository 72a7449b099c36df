#!/usr/bin/env bash
# Command 1 of README.md: installs the dependencies, builds, renders the synthetic terrain sequence,
# replays it through every nodelet in one manager and scores the output against ground truth.
#   scripts/run_demo.sh [--scene stairs|flat|stepping_stones|rocks] [--frames N] [--seed N] [--out DIR] [--rate R]
# --rate (default 1.0, the camera's 15 Hz) below 1 slows the replay for machines slower than this 2-core
# VM, where the mapping (25-38 ms a frame here, beside stereo and terrain on the same cores) would skip
# frames: the motion between the frames it takes could then grow too large to track. Here it takes all
# 300 frames at 1.0.
# STM_SKIP_DEPS=1 skips the apt step.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
scene=stairs frames=300 seed=1 rate=1.0 out="$STM_REPO/output"
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) scene=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
if [ "${STM_SKIP_DEPS:-0}" != "1" ]; then bash "$here/setup_deps.sh"; fi
bash "$here/build.sh"
stm_source_ws
mkdir -p "$out"
out="$(cd "$out" && pwd)"
echo "== 1/2 rendering the synthetic sequence ($scene, $frames frames) into $out/sequence"
t0=$(date +%s)
rosrun stereo_terrain_mapping stm_synth --out "$out/sequence" --scene "$scene" --frames "$frames" --seed "$seed"
t1=$(date +%s)
echo "== 2/2 replaying $out/sequence/sequence.bag through the pipeline (one nodelet manager) at rate $rate"
rm -f "$out/progress.txt"
roslaunch --no-summary stereo_terrain_mapping demo.launch bag:="$out/sequence/sequence.bag" out:="$out" rate:="$rate" scene:="$scene" seed:="$seed" \
  > "$out/replay.log" 2>&1 &
replay_pid=$!
# Progress every 15 s while the replay runs (stm_evaluate writes it every 30 frames).
while kill -0 "$replay_pid" 2>/dev/null; do
  sleep 15
  if [ -f "$out/progress.txt" ]; then echo "   ... $(cat "$out/progress.txt") of $frames"; fi
done
wait "$replay_pid" || { tail -40 "$out/replay.log"; echo "replay failed: see $out/replay.log"; exit 1; }
rosrun stereo_terrain_mapping plot_report.py "$out"
t2=$(date +%s)
echo
echo "== summary"
echo "ran: stm_synth ($((t1 - t0)) s), then nodelets static_tf, stereo, kinfu and terrain in one manager on the bag ($((t2 - t1)) s)"
cat "$out/summary.md"
echo
echo "report: $out/report.md (maps, trajectory plot, timings, rates, latency, errors against ground truth)"
echo "results in $out: report.md, summary.md, metrics.csv, terrain_height.png, terrain_cost.png, terrain_error.png, trajectory.png, replay.log, sequence/ (bag, ground truth, PFM, TUM poses)"
