#!/usr/bin/env bash
# Command 2 of README.md: installs the dependencies, builds, and runs every test (gtest and rostest).
# Prints a summary and exits non-zero on any failure. STM_SKIP_DEPS=1 skips the apt step.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
if [ "${STM_SKIP_DEPS:-0}" != "1" ]; then bash "$here/setup_deps.sh"; fi
# The zero-copy audit is off in a default build; the zero-copy tests need it compiled in.
bash "$here/build.sh" -Dstereo_terrain_mapping_ZERO_COPY_AUDIT=ON
bash "$here/build.sh" tests
# The package's build files as catkin and rosdep read them: no error, warning or notice at -W2.
(cd "$STM_WS" && catkin_lint -W2 --strict src/stereo_terrain_mapping)
stm_source_ws
# Every package.xml key resolvable by rosdep (the upstream ones against a checked list when offline).
bash "$here/check_rosdep_keys.sh"
export STM_DATA_DIR
rm -rf "$STM_WS/build/test_results"
cd "$STM_WS"
# -j1: rostests each start a roscore and a pipeline; run them one at a time on a 2-core machine.
catkin_make run_tests -j1 -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 \
  -Dstereo_terrain_mapping_DATA_DIR="$STM_DATA_DIR" > "$STM_WS/run_tests.log" 2>&1 || true
# catkin_make run_tests exits 0 when tests fail: the results decide.
set +e
catkin_test_results "$STM_WS/build/test_results" --verbose > "$STM_WS/test_results.txt" 2>&1
status=$?
set -e
/usr/bin/python3 "$here/summarize_test_results.py" "$STM_WS/build/test_results"
summary=$?
if [ $status -ne 0 ] || [ $summary -ne 0 ]; then
  echo "Tests failed. Full log: $STM_WS/run_tests.log; details: $STM_WS/test_results.txt"
  grep -E "FAILED|Failure|failure message" -A3 "$STM_WS/test_results.txt" | head -80 || true
  exit 1
fi
bash "$here/check_install_space.sh"
