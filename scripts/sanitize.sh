#!/usr/bin/env bash
# The core's unit tests under AddressSanitizer + UndefinedBehaviorSanitizer, and the threaded ones (the
# latest-wins hand-over, the PTU driver over a pseudo-terminal, the capture pairer) under ThreadSanitizer,
# each in a workspace of its own beside the normal one (../<clone>-asan-ws, ../<clone>-tsan-ws). Too long
# for every CI run (a sanitizer build of the core is about 10 minutes on 2 cores); CI may call it when time
# allows. Exits non-zero on any test failure or sanitizer report.
#   scripts/sanitize.sh [asan|tsan|both] [GTEST_TARGET ...]
# The bag rostests, with every nodelet, checker and tool of the package built under the sanitizer and its
# runtime preloaded into the nodelet manager (STM_MANAGER_PREFIX, which the launch files take as the
# manager's launch-prefix): the whole package is built, about 25 minutes for asan on 2 cores.
#   scripts/sanitize.sh asan-bags [ROSTEST ...]
# STM_SKIP_DEPS=1 skips the apt step.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
mode=${1:-both}
shift || true
asan_tests=${*:-"test_latest_slot test_recent_change test_gravity_levelling test_imu_attitude_buffer test_relevel_policy test_model_update_policy test_cloud_layout test_stereo_conversions test_stereo_real_images test_stereo_semi_global test_fusion_helpers test_terrain_core test_terrain_cost test_vectorised_filters test_integration_kernels test_model_packing test_pyramid_kernels test_ptu_protocol test_capture_core test_calibration_yaml test_euroc_tracking"}
# Not the OpenCV parallel_for_ users (the stereo matchers' bands, the filters): OpenCV runs them on TBB,
# built without ThreadSanitizer, whose hand-overs it cannot see (tried on test_stereo_semi_global: 193
# reports; those read were all at hand-overs to or from TBB's workers, in the prefilter and speckle
# filter as well).
tsan_tests=${*:-"test_latest_slot test_downstream_pacer test_ptu_serial test_capture_core"}
# The bag tests: the pipeline's stages on the synthetic bags, bad and fuzzed input, the PTU on its
# simulator, the capture on Aravis' fake camera, the real EuRoC stretch.
asan_bags=${*:-"stereo_synthetic_bag kinfu_synthetic_bag terrain_synthetic_bag terrain_stones_bag euroc_replay stereo_bad_input kinfu_bad_input terrain_bad_input fuzz_inputs ptu_simulated_unit capture_lazy_bayer"}
if [ "${STM_SKIP_DEPS:-0}" != "1" ]; then bash "$here/setup_deps.sh"; fi

sanitizer_ws() { echo "$(dirname "$STM_REPO")/$(basename "$STM_REPO")-$1-ws"; }

build() {  # build KIND FLAGS MAKE_TARGETS...
  local kind=$1 flags=$2
  shift 2
  local ws
  ws="$(sanitizer_ws "$kind")"
  mkdir -p "$ws/src"
  ln -sfn "$STM_REPO" "$ws/src/stereo_terrain_mapping"
  echo "== $kind: building $* in $ws"
  (cd "$ws" && catkin_make -j2 -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS="$flags" \
      -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags" \
      -DPYTHON_EXECUTABLE=/usr/bin/python3 -DPython3_EXECUTABLE=/usr/bin/python3 -Dstereo_terrain_mapping_DATA_DIR="$STM_DATA_DIR" \
      -Dstereo_terrain_mapping_ZERO_COPY_AUDIT=ON \
      "$@" > "$ws/build.log" 2>&1) || { tail -30 "$ws/build.log"; return 1; }
}

run() {  # run KIND FLAGS TESTS...
  local kind=$1 flags=$2
  shift 2
  build "$kind" "$flags" "$@" || return 1
  local ws
  ws="$(sanitizer_ws "$kind")"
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

# The rostests on an ASan + UBSan build of the whole package. Reports go to files (log_path): the manager's
# stderr is roslaunch's, and a report there would pass unnoticed. The manager (/usr/bin/nodelet, built
# without sanitizers) gets the runtime preloaded; the package's own executables link it. Leaks are not
# checked in the ROS processes: roscpp, class_loader and pluginlib keep allocations to the end of the
# process by design, and the core's own leaks are checked by the gtests above.
run_bags() {  # run_bags ROSTESTS...
  local kind=asan
  build "$kind" "$asan_flags" all tests || return 1
  local ws reports failed=0
  ws="$(sanitizer_ws "$kind")"
  reports="$ws/reports"
  rm -rf "$reports"
  mkdir -p "$reports"
  (
    STM_WS="$ws" stm_source_ws
    export STM_MANAGER_PREFIX="env LD_PRELOAD=$(gcc -print-file-name=libasan.so):$(gcc -print-file-name=libubsan.so)"
    # The bags play 4x slower (test/ros/replay_rate.sh): the sanitized stages are 2-4x slower than the
    # budget the tests' rates were set for, and here what they compute is checked, not their keeping up.
    export STM_REPLAY_SLOWDOWN=4
    export ASAN_OPTIONS="detect_leaks=0:log_path=$reports/asan" UBSAN_OPTIONS="print_stacktrace=1:log_path=$reports/ubsan"
    for t in "$@"; do
      local log="$ws/$t.rostest.log"
      if rostest --text stereo_terrain_mapping "$t.test" > "$log" 2>&1; then
        echo "   $t: passed"
      else
        echo "   $t: FAILED (see $log)"; failed=1
      fi
    done
    exit $failed
  ) || failed=1
  local n
  n=$(find "$reports" -type f | wc -l)
  if [ "$n" -gt 0 ]; then
    echo "   $n sanitizer report file(s) in $reports:"; grep -hE "ERROR: |runtime error:" "$reports"/* | sort | uniq -c | head -20
    failed=1
  else
    echo "   no sanitizer reports"
  fi
  return $failed
}

asan_flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
tsan_flags="-fsanitize=thread -fno-omit-frame-pointer -DSTM_NO_TARGET_CLONES"
status=0
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 TSAN_OPTIONS="second_deadlock_stack=1 suppressions=$STM_REPO/test/tsan.supp"
if [ "$mode" = asan ] || [ "$mode" = both ]; then
  # shellcheck disable=SC2086
  run asan "$asan_flags" $asan_tests || status=1
fi
if [ "$mode" = tsan ] || [ "$mode" = both ]; then
  # shellcheck disable=SC2086
  run tsan "$tsan_flags" $tsan_tests || status=1
fi
if [ "$mode" = asan-bags ]; then
  # shellcheck disable=SC2086
  run_bags $asan_bags || status=1
fi

exit $status
