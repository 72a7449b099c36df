#!/usr/bin/env bash
# The rostests on a smaller computer: every process of each test (roscore, the nodelet manager, the player,
# the checker) pinned to the first N cores (taskset; default 1), so that on this 2-core machine the
# pipeline has half the CPU it has in the normal run. Issue 19's rule is that the bag tests pass on a
# machine 2x slower without slowing the replay: with one core the stages share it, as on a robot's
# computer that is busy with the controller. Single-thread speed is not lowered, so this is a lower bound
# of what a 2x slower machine sees. Prints each test's result, time and figures; exits non-zero on a failure.
#   scripts/slow_machine_tests.sh [--cores N] [ROSTEST ...]     (default: every rostest but rviz_screenshot)
# Builds nothing: run command 2 of the README (or scripts/build.sh and `build.sh tests`) first.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
cores=1
tests=()
while [ $# -gt 0 ]; do
  case "$1" in
    --cores) cores=$2; shift 2 ;;
    -*) echo "unknown argument $1" >&2; exit 2 ;;
    *) tests+=("$1"); shift ;;
  esac
done
[[ "$cores" =~ ^[1-9][0-9]*$ ]] || { echo "--cores: '$cores' is not a positive whole number" >&2; exit 2; }
if [ ${#tests[@]} -eq 0 ]; then
  # rviz_screenshot needs the X server that run_tests.sh starts; the others run headless.
  for f in "$STM_REPO"/test/ros/*.test; do
    name=$(basename "$f" .test)
    [ "$name" = rviz_screenshot ] || tests+=("$name")
  done
fi
last=$(( $(nproc) < cores ? $(nproc) - 1 : cores - 1 ))
stm_source_ws
export STM_DATA_DIR
out="$STM_WS/slow_machine_tests"
mkdir -p "$out"
echo "== $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores; the tests on cores 0-$last"
passed=0 failed=0
for t in "${tests[@]}"; do
  start=$(date +%s)
  set +e
  taskset -c "0-$last" rostest stereo_terrain_mapping "$t.test" --text > "$out/$t.log" 2>&1
  rc=$?
  set -e
  # The unittest runner's verdict as well as the exit status: "OK" after "Ran 1 test".
  if [ $rc -eq 0 ] && grep -q "^OK" "$out/$t.log"; then
    result=passed; passed=$((passed + 1))
  else
    result=FAILED; failed=$((failed + 1))
  fi
  printf '%-28s %-7s %4d s\n' "$t" "$result" $(( $(date +%s) - start ))
  # The checkers' own figures, where they print them.
  grep -hE "^(terrain after|EuRoC replay|terrain:|overload at|stage medians|stereo on the bag|kinfu on the)" \
    "$out/$t.log" | sed 's/^/    /' | head -4 || true
done
echo "$passed passed, $failed failed (logs in $out)"
[ "$failed" -eq 0 ]
