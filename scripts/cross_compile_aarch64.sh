#!/usr/bin/env bash
# Compiles the ROS-free core for aarch64 (an Arm board: Raspberry Pi, Jetson) with Debian's cross
# compiler, to catch code that builds on x86 only: Highway kernels that a sizeless vector target cannot
# take, x86 intrinsics outside their guards, x86-only attributes. Compile only (the objects are not
# linked; the Aravis wrapper is left out, its headers being the host's). The flags are stm_core's in
# CMakeLists.txt, the Highway target definition read from there. About 4 minutes on 2 cores: not part of
# the test command; CI may call it when time allows. Exits non-zero on any error or warning.
#   scripts/cross_compile_aarch64.sh [SOURCE ...]
# STM_SKIP_DEPS=1 skips the apt step.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source "$here/common.sh"
if [ "${STM_SKIP_DEPS:-0}" != "1" ]; then
  sudo_cmd=""
  [ "$(id -u)" = 0 ] || sudo_cmd=sudo
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq g++-aarch64-linux-gnu > /dev/null
fi
cd "$STM_REPO"
hwy_targets=$(sed -n 's/^add_compile_definitions("\(HWY_DISABLED_TARGETS=.*\)")$/\1/p' CMakeLists.txt)
[ -n "$hwy_targets" ] || { echo "cross_compile_aarch64: no HWY_DISABLED_TARGETS in CMakeLists.txt" >&2; exit 1; }
# The host's architecture-independent headers without the rest of /usr/include (its C library headers are
# the host's), as system headers, as CMake passes them; OpenCV's generated configuration headers are the
# host's too, which a compile-only check tolerates.
inc=$(mktemp -d)
trap 'rm -rf "$inc"' EXIT
for d in hwy eigen3 opencv4 octomap yaml-cpp; do ln -s "/usr/include/$d" "$inc/$d"; done
flags=(-std=c++17 -O2 -Wall -Wextra -Werror -DHWY_SHARED_DEFINE "-D$hwy_targets" -fno-trapping-math -fno-math-errno
       -I. -Iinclude -isystem "$inc" -isystem "$inc/eigen3" -isystem "$inc/opencv4"
       -isystem "/usr/include/$(gcc -dumpmachine)/opencv4")
if [ $# -gt 0 ]; then sources=("$@"); else mapfile -t sources < <(ls src/core/*/*.cpp | grep -v '^src/core/capture/'); fi
failed=0
printf '%s\n' "${sources[@]}" | xargs -P "$(nproc)" -I{} sh -c \
  'aarch64-linux-gnu-g++ "$@" -c {} -o /dev/null || { echo "cross_compile_aarch64: {} failed" >&2; exit 255; }' \
  sh "${flags[@]}" || failed=1
if [ "$failed" = 0 ]; then echo "cross_compile_aarch64: ${#sources[@]} core sources compile for aarch64"; fi
exit $failed
