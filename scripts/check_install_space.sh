#!/usr/bin/env bash
# The package as a user's robot gets it: `catkin_make install`, then, in an environment that knows only the
# install space (not the sources, not the devel space), the installed package is found, its nodelets are
# exported without test plugins, the core library holds no evaluation code, the head's URDF is generated, the demo runs end to end on a short
# synthetic sequence with its plots, and robot.launch refuses to start without camera ids. Run by scripts/run_tests.sh after the tests (about 2 minutes here).
#   scripts/check_install_space.sh [--frames N]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
frames=40
if [ "${1:-}" = "--frames" ]; then frames=$2; fi
cd "$STM_WS"
catkin_make install -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 > "$STM_WS/install.log" 2>&1 \
  || { tail -30 "$STM_WS/install.log"; echo "catkin_make install failed"; exit 1; }
# stm_core, which every nodelet loads, holds no evaluation code: none of the functions stm_eval defines
# (datasets, metrics, the OpenCV baselines, the synthetic scenes, the PTU simulator) is in its symbol list.
lib="$STM_WS/install/lib"
eval_syms="$(nm -DC --defined-only "$lib/libstm_eval.so" | awk '$2 == "T"' | cut -d' ' -f3- | grep '^stm::' | sort -u)"
core_syms="$(nm -DC --defined-only "$lib/libstm_core.so" | awk '$2 == "T" || $2 == "W"' | cut -d' ' -f3- | sort -u)"
[ -n "$eval_syms" ] || { echo "FAIL: no stm:: functions in libstm_eval.so (nm)"; exit 1; }
both="$(comm -12 <(echo "$eval_syms") <(echo "$core_syms"))"
[ -z "$both" ] || { echo "FAIL: evaluation code in libstm_core.so:"; echo "$both"; exit 1; }
echo "libstm_core.so: none of stm_eval's $(echo "$eval_syms" | wc -l) functions"
out="$(mktemp -d /tmp/stm_install_check.XXXXXX)"
trap 'rm -rf "$out"' EXIT
# A clean environment: only the install space's setup, a fresh ROS home and port.
env -i HOME="$out" PATH=/usr/bin:/bin PYENV_VERSION=system ROS_HOME="$out/ros" ROS_MASTER_URI=http://localhost:11398 \
  STM_INSTALL="$STM_WS/install" STM_OUT="$out" STM_FRAMES="$frames" bash -c '
set -euo pipefail
set +u; source "$STM_INSTALL/setup.bash"; set -u
pkg="$(rospack find stereo_terrain_mapping)"
echo "installed package: $pkg"
case "$pkg" in "$STM_INSTALL"/*) ;; *) echo "FAIL: rospack finds $pkg, not the install space"; exit 1 ;; esac
plugins="$(rospack plugins --attrib=plugin nodelet | grep "^stereo_terrain_mapping " || true)"
echo "nodelet plugins: $plugins"
[ "$(echo "$plugins" | wc -l)" -eq 1 ] || { echo "FAIL: expected exactly one plugin file"; exit 1; }
[ -f "$pkg/nodelet_plugins.xml" ] || { echo "FAIL: nodelet_plugins.xml not installed"; exit 1; }
rosrun stereo_terrain_mapping stm_head_urdf --calibration "$pkg/config/calibration.yaml" --out "$STM_OUT/head.urdf"
grep -q "<joint name=\"ptu_tilt\"" "$STM_OUT/head.urdf" || { echo "FAIL: stm_head_urdf"; exit 1; }
cmp -s "$STM_OUT/head.urdf" "$pkg/urdf/head.urdf" \
  || { echo "FAIL: the installed urdf/head.urdf is not the installed calibration'"'"'s"; exit 1; }
rosrun stereo_terrain_mapping stm_synth --out "$STM_OUT/sequence" --scene stairs --frames "$STM_FRAMES" --no-frame-files > "$STM_OUT/synth.log" 2>&1
timeout 300 roslaunch -p 11398 --no-summary stereo_terrain_mapping demo.launch bag:="$STM_OUT/sequence/sequence.bag" out:="$STM_OUT" rate:=0.5 \
  > "$STM_OUT/replay.log" 2>&1 || { tail -30 "$STM_OUT/replay.log"; echo "FAIL: demo.launch from the install space"; exit 1; }
[ -s "$STM_OUT/summary.md" ] || { tail -30 "$STM_OUT/replay.log"; echo "FAIL: no summary.md"; exit 1; }
grep -q "tracked" "$STM_OUT/summary.md" || { cat "$STM_OUT/summary.md"; echo "FAIL: summary without tracking"; exit 1; }
rosrun stereo_terrain_mapping plot_report.py "$STM_OUT"
for f in trajectory terrain_height terrain_cost terrain_error; do
  [ -s "$STM_OUT/$f.png" ] || { echo "FAIL: plot_report.py drew no $f.png"; exit 1; }
done
# robot.launch without camera ids must stop, saying how to list them (not open a test pattern).
set +e
timeout 90 roslaunch -p 11398 stereo_terrain_mapping robot.launch ptu_port:=/tmp/stm_no_ptu > "$STM_OUT/robot.log" 2>&1
rc=$?
set -e
[ $rc -ne 124 ] || { echo "FAIL: robot.launch without device ids kept running"; exit 1; }
grep -q "arv-tool-0.8" "$STM_OUT/robot.log" && grep -q "REQUIRED process \[capture" "$STM_OUT/robot.log" \
  || { tail -20 "$STM_OUT/robot.log"; echo "FAIL: robot.launch without device ids did not refuse with the message"; exit 1; }
echo "robot.launch without device ids: refused ($(grep -o "capture: no ~left_device_id[^(]*" "$STM_OUT/robot.log" | head -1))"
echo "demo from the install space:"; cat "$STM_OUT/summary.md"
'
echo "install space: OK"
