#!/usr/bin/env bash
# The sustainable rate: the highest replay rate of the synthetic sequence at which the pipeline keeps up,
# i.e. at least 98 % of the bag's frames mapped and tracked and the median image -> cost map latency under
# 100 ms (wall clock). Replaying faster than the camera is how a fast machine shows what a slower one (or a
# faster camera) sees at 1.0. Prints per rate: frames taken and tracked, ATE, latency, the stages' median
# times, and StereoBM's time at 640x480 on this machine, for scale.
#   scripts/sustainable_rate.sh [--scene stairs] [--frames 150] [--rates "1.0 1.5 2.0 3.0 4.0"] [--out DIR]
# STM_SKIP_DEPS=1 skips the apt step (as the other scripts).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
scene=stairs frames=150 rates="1.0 1.5 2.0 3.0 4.0" out="$STM_REPO/output/sustainable_rate"
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) scene=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --rates) rates=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
if [ "${STM_SKIP_DEPS:-0}" != "1" ]; then bash "$here/setup_deps.sh"; fi
bash "$here/build.sh" > "$STM_WS/sustainable_rate_build.log" 2>&1 || { tail -30 "$STM_WS/sustainable_rate_build.log"; exit 1; }
stm_source_ws
mkdir -p "$out"
out="$(cd "$out" && pwd)"
echo "== machine: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores"
# The whole output first, then the BM column by its header: an awk that exits at its match closes the pipe
# under the benchmark, and with pipefail that SIGPIPE ended this script before any replay.
rosrun stereo_terrain_mapping stm_stereo_benchmark --runs 5 > "$out/stereo_benchmark.txt" 2>/dev/null || true
bm=$(awk '$1 == "input" { for (i = 1; i <= NF; ++i) if ($i == "BM") col = i + 1 }  # rows name the input in two words
          col && /^synthetic 640x480/ { print $col; exit }' "$out/stereo_benchmark.txt")
echo "== StereoBM at 640x480, 64 disparities, on this machine: ${bm} ms"
echo "== rendering $scene, $frames frames"
rosrun stereo_terrain_mapping stm_synth --out "$out/sequence" --scene "$scene" --frames "$frames" --no-frame-files > /dev/null

# One value of summary.md's table: the row whose first cell starts with $2.
row() { grep -F "| $2" "$1" | head -1 | awk -F'|' '{print $3}' | sed 's/^ *//; s/ *$//'; }

sustainable=none
printf '\n| rate | taken | tracked | ATE mm | latency median, p95 ms | stereo ms | mapping ms | terrain ms | keeps up |\n'
printf '|---|---|---|---|---|---|---|---|---|\n'
for rate in $rates; do
  dir="$out/rate_$rate"
  mkdir -p "$dir"
  roslaunch --no-summary stereo_terrain_mapping demo.launch bag:="$out/sequence/sequence.bag" out:="$dir" \
    rate:="$rate" scene:="$scene" > "$dir/replay.log" 2>&1 || { echo "replay at $rate failed: $dir/replay.log"; continue; }
  s="$dir/summary.md"
  taken_tracked=$(row "$s" "mapping: frames taken, tracked")
  taken=${taken_tracked%%,*}
  tracked=$(echo "${taken_tracked#*,}" | tr -d ' ')
  ate=$(row "$s" "mapping: camera ATE" | awk '{print $1}')
  latency=$(row "$s" "end-to-end latency" | sed 's/ ms over.*//')
  lat_median=${latency%%,*}
  stereo_ms=$(grep -E '^\| [^|]*stereo[^|]*: median frame time' "$s" | awk -F'|' '{print $3}' | awk '{print $1}' | head -1)
  mapping_ms=$(grep -E '^\| [^|]*(kinfu|mapping)[^|]*: median frame time' "$s" | awk -F'|' '{print $3}' | awk '{print $1}' | head -1)
  terrain_ms=$(grep -E '^\| [^|]*terrain[^|]*: median frame time' "$s" | awk -F'|' '{print $3}' | awk '{print $1}' | head -1)
  ok=$(awk -v n="$frames" -v t="$tracked" -v l="$lat_median" 'BEGIN { print (t >= 0.98 * n && l < 100) ? "yes" : "no" }')
  if [ "$ok" = yes ]; then sustainable=$rate; fi
  printf '| %s | %s | %s | %s | %s | %s | %s | %s | %s |\n' "$rate" "$taken" "$tracked" "$ate" "$latency" \
    "${stereo_ms:-?}" "${mapping_ms:-?}" "${terrain_ms:-?}" "$ok"
done
echo
echo "sustainable rate: $sustainable (the highest rate tried with >= 98 % of $frames frames tracked and median latency < 100 ms; StereoBM ${bm} ms here)"
