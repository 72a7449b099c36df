#!/usr/bin/env bash
# Compiles the ROS-free core for aarch64 (an Arm board: Raspberry Pi, Jetson) with Debian's cross
# compiler, to catch code that builds on x86 only: Highway kernels that a sizeless vector target cannot
# take, x86 intrinsics outside their guards, x86-only attributes. The flags are stm_core's in
# CMakeLists.txt, the Highway target definition read from there; the Aravis wrapper is left out (its
# headers are the host's). About 3 minutes on 2 cores: not part of the test command; CI may call it when
# time allows. Exits non-zero on any error or warning, or a failed test.
#   scripts/cross_compile_aarch64.sh [--tests "GTEST ..."] [SOURCE ...]
# --tests also runs those core gtests on the NEON code under qemu-aarch64: Debian's arm64 libraries
# (OpenCV, Highway, gtest, ...) are downloaded and unpacked beside the repository (../<clone>-aarch64),
# not installed, the core linked statically. OpenCV runs on one thread there (qemu-user hangs in TBB's
# hand-over to its workers). Only gtests that need no image files link (the arm64 imgcodecs pulls GDAL):
# test_vectorised_filters test_integration_kernels test_model_packing test_pyramid_kernels test_terrain_core
# test_terrain_cost test_fusion_helpers test_synthetic test_fusion_strided.
# STM_SKIP_DEPS=1 skips the apt step (the cross compiler, qemu-user and the arm64 package lists).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
tests=""
if [ "${1:-}" = "--tests" ]; then
  tests=$2
  shift 2
fi
sysroot="$(dirname "$STM_REPO")/$(basename "$STM_REPO")-aarch64"
if [ "${STM_SKIP_DEPS:-0}" != "1" ]; then
  sudo_cmd=""
  [ "$(id -u)" = 0 ] || sudo_cmd=sudo
  [ -z "$tests" ] || $sudo_cmd dpkg --add-architecture arm64
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq g++-aarch64-linux-gnu ${tests:+qemu-user} > /dev/null
fi
cd "$STM_REPO"
hwy_targets=$(sed -n 's/^add_compile_definitions("\(HWY_DISABLED_TARGETS=.*\)")$/\1/p' CMakeLists.txt)
[ -n "$hwy_targets" ] || { echo "cross_compile_aarch64: no HWY_DISABLED_TARGETS in CMakeLists.txt" >&2; exit 1; }
# The host's architecture-independent headers without the rest of /usr/include (its C library headers are
# the host's), as system headers, as CMake passes them; OpenCV's generated configuration headers are the
# host's too, which a compile-only check tolerates.
inc=$(mktemp -d)
trap 'rm -rf "$inc"' EXIT
for d in hwy eigen3 opencv4 octomap yaml-cpp gtest; do ln -s "/usr/include/$d" "$inc/$d"; done
flags=(-std=c++17 -O2 -Wall -Wextra -Werror -DHWY_SHARED_DEFINE "-D$hwy_targets" -fno-trapping-math -fno-math-errno
       -I. -Iinclude -isystem "$inc" -isystem "$inc/eigen3" -isystem "$inc/opencv4"
       -isystem "/usr/include/$(gcc -dumpmachine)/opencv4")
if [ $# -gt 0 ]; then sources=("$@"); else mapfile -t sources < <(ls src/core/*/*.cpp | grep -v '^src/core/capture/'); fi
objects=/dev/null
if [ -n "$tests" ]; then
  objects="$sysroot/obj"
  rm -rf "$objects"
  mkdir -p "$objects"
fi
# Each object named by its path (two files may share a name), or all to /dev/null for the check alone.
failed=0
printf '%s\n' "${sources[@]}" | xargs -P "$(nproc)" -I{} sh -c '
  out=$0; [ "$out" = /dev/null ] || out="$out/$(echo {} | tr / _).o"
  aarch64-linux-gnu-g++ "$@" -c {} -o "$out" || { echo "cross_compile_aarch64: {} failed" >&2; exit 255; }' \
  "$objects" "${flags[@]}" || failed=1
[ "$failed" = 0 ] || exit 1
echo "cross_compile_aarch64: ${#sources[@]} core sources compile for aarch64"
[ -n "$tests" ] || exit 0

# The arm64 run-time libraries and their dependencies, unpacked (not installed) into the sysroot; the
# graphics stack that libopencv-core's GLX link drags in is left out but for the libraries it loads.
libs="$sysroot/root/usr/lib/aarch64-linux-gnu"
if [ ! -d "$libs" ]; then
  mkdir -p "$sysroot/debs"
  wanted="libopencv-core406:arm64 libopencv-imgproc406:arm64 libopencv-calib3d406:arm64 libhwy1:arm64 libgtest-dev:arm64
          liboctomap1.9:arm64 libyaml-cpp0.7:arm64"
  # shellcheck disable=SC2086
  packages=$(apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts --no-breaks --no-replaces \
               --no-enhances $wanted | grep -E '^[a-z0-9][^ ]*:arm64$' | sort -u |
             grep -v -E '^(libgl1|libglx-mesa|libglapi|libllvm|libdrm|libsensors|libz3|libedit|libicu|libxml2|libelf|libxcb-|libx11-xcb|libxext|libxfixes|libxxf86|libxshmfence)')
  # One at a time: a name without a candidate (a virtual package) fails alone.
  for p in $packages; do (cd "$sysroot/debs" && apt-get download "$p" > /dev/null 2>&1) || true; done
  for deb in "$sysroot"/debs/*.deb; do dpkg -x "$deb" "$sysroot/root"; done
fi
[ -f "$libs/libopencv_core.so.406" ] && [ -f "$libs/libgtest.a" ] ||
  { echo "cross_compile_aarch64: the arm64 libraries did not download into $sysroot" >&2; exit 1; }
rm -f "$sysroot/libstm_core.a"
aarch64-linux-gnu-ar rcs "$sysroot/libstm_core.a" "$objects"/*.o
# qemu-user hangs in TBB's hand-over: every cv::setNumThreads asks for one thread, and so does start-up.
cat > "$sysroot/one_thread.cpp" << 'EOF'
extern "C" void __real__ZN2cv13setNumThreadsEi(int);
extern "C" void __wrap__ZN2cv13setNumThreadsEi(int) { __real__ZN2cv13setNumThreadsEi(1); }
static const int one_thread = (__real__ZN2cv13setNumThreadsEi(1), 0);
EOF
# Where the unpacked libraries lie: the linker's -rpath-link and the run's LD_LIBRARY_PATH.
lib_dirs=("$libs" "$libs/lapack" "$libs/blas" "$sysroot/root/lib/aarch64-linux-gnu")
rpath_links=()
for d in "${lib_dirs[@]}"; do rpath_links+=("-Wl,-rpath-link,$d"); done
run_path=$(IFS=:; echo "${lib_dirs[*]}")
for t in $tests; do
  aarch64-linux-gnu-g++ "${flags[@]}" -Wno-error -DSTM_DEFAULT_DATA_DIR="\"$STM_DATA_DIR\"" -DSTM_SOURCE_DIR="\"$STM_REPO\"" \
    "test/core/$t.cpp" test/core/test_main_data_dir.cpp "$sysroot/one_thread.cpp" -o "$sysroot/$t" \
    -Wl,--wrap=_ZN2cv13setNumThreadsEi "$sysroot/libstm_core.a" "$libs/libgtest.a" \
    "$libs/libopencv_calib3d.so.406" "$libs/libopencv_features2d.so.406" "$libs/libopencv_flann.so.406" \
    "$libs/libopencv_imgproc.so.406" "$libs/libopencv_core.so.406" "$libs/libhwy.so.1" "$libs/liboctomap.so.1.9" \
    "$libs/liboctomath.so.1.9" "$libs/libyaml-cpp.so.0.7" -lpthread "${rpath_links[@]}" || { echo "cross_compile_aarch64: $t does not link" >&2; failed=1; continue; }
  if QEMU_LD_PREFIX=/usr/aarch64-linux-gnu qemu-aarch64 -E LD_LIBRARY_PATH="$run_path" "$sysroot/$t" \
       --gtest_brief=1 > "$sysroot/$t.log" 2>&1; then
    echo "cross_compile_aarch64: $t passed on aarch64 (qemu, $(grep -m1 -o 'ran\. ([0-9]* ms total)' "$sysroot/$t.log" || true))"
  else
    echo "cross_compile_aarch64: $t FAILED on aarch64 (qemu), $sysroot/$t.log:" >&2
    tail -n 30 "$sysroot/$t.log" >&2
    failed=1
  fi
done
exit $failed
