#!/usr/bin/env bash
# The core's unit tests under AddressSanitizer + UndefinedBehaviorSanitizer, and the threaded ones (the
# latest-wins hand-over, the PTU driver over a pseudo-terminal, the capture pairer) under ThreadSanitizer,
# each in a workspace of its own beside the normal one (../<clone>-asan-ws, ../<clone>-tsan-ws). Too long
# for every CI run (a sanitizer build of the core is about 10 minutes on 2 cores); CI may call it when time
# allows. Exits non-zero on any test failure or sanitizer report.
#   scripts/sanitize.sh [asan|tsan|both] [GTEST_TARGET ...]
# STM_SKIP_DEPS=1 skips the apt step.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
mode=${1:-both}
shift || true
asan_tests=${*:-"test_latest_slot test_recent_change test_gravity_levelling test_cloud_layout test_stereo_conversions test_stereo_real_images test_fusion_helpers test_terrain_core test_terrain_cost test_ptu_protocol test_capture_core test_calibration_yaml"}
tsan_tests=${*:-"test_latest_slot test_ptu_serial test_capture_core"}
if [ "${STM_SKIP_DEPS:-0}" != "1" ]; then bash "$here/setup_deps.sh"; fi

run() {  # run KIND FLAGS TESTS...
  local kind=$1 flags=$2
  shift 2
  local ws
  ws="$(dirname "$STM_REPO")/$(basename "$STM_REPO")-$kind-ws"
  mkdir -p "$ws/src"
  ln -sfn "$STM_REPO" "$ws/src/stereo_terrain_mapping"
  echo "== $kind: building $* in $ws"
  (cd "$ws" && catkin_make -j2 -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS="$flags" \
      -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags" \
      -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 -Dstereo_terrain_mapping_DATA_DIR="$STM_DATA_DIR" \
      -Dstereo_terrain_mapping_ZERO_COPY_AUDIT=ON \
      "$@" > "$ws/build.log" 2>&1) || { tail -30 "$ws/build.log"; return 1; }
  local failed=0
  for t in "$@"; do
    local log="$ws/$t.log"
    if "$ws/devel/lib/stereo_terrain_mapping/$t" --data "$STM_DATA_DIR" > "$log" 2>&1 && ! grep -qE "ERROR: (Address|Thread|Leak)Sanitizer|runtime error:|WARNING: ThreadSanitizer" "$log"; then
      echo "   $t: ok"
    else
      echo "   $t: FAILED (see $log)"; grep -E "Sanitizer|runtime error" "$log" | head -5; failed=1
    fi
  done
  return $failed
}

status=0
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 TSAN_OPTIONS="second_deadlock_stack=1 suppressions=$STM_REPO/test/tsan.supp"
if [ "$mode" = asan ] || [ "$mode" = both ]; then
  # shellcheck disable=SC2086
  run asan "-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined" $asan_tests || status=1
fi
if [ "$mode" = tsan ] || [ "$mode" = both ]; then
  # shellcheck disable=SC2086
  run tsan "-fsanitize=thread -fno-omit-frame-pointer -DSTM_NO_TARGET_CLONES" $tsan_tests || status=1
fi
exit $status
