#!/usr/bin/env bash
# Checks that `rosdep install` can resolve this package's dependencies.
# - Always (offline): rosdep itself resolves the keys of the package's own rosdep source
#   (rosdep/stereo_terrain_mapping.yaml) on Debian 12 and Ubuntu 22.04/24.04, and every system key in
#   package.xml is either there or in the upstream base.yaml / python.yaml list below. That list was checked
#   against ros/rosdistro on 2026-12-17; a key added to package.xml must be checked and added here too.
# - With network: rosdep's default sources plus the package's own resolve package.xml on Debian 12
#   (`rosdep install --simulate`), which checks the upstream keys themselves.
set -euo pipefail
source "$(dirname "$0")/common.sh"
upstream_keys="boost eigen aravis-dev libglib-dev libopencv-dev libopencv-contrib-dev libpcl-all-dev yaml-cpp
  gtest xvfb imagemagick python3-matplotlib python3-numpy"
own_yaml="$STM_REPO/rosdep/stereo_terrain_mapping.yaml"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# The system keys package.xml names: everything that is not a catkin package on this machine.
keys="$(sed -n 's:.*<\(build_\|build_export_\|exec_\|test_\)\?depend>\([^<]*\)</.*:\2:p' "$STM_REPO/package.xml" | sort -u)"
own_keys="$(sed -n 's/^\([a-z0-9][^: ]*\):$/\1/p' "$own_yaml")"
status=0
for key in $keys; do
  if rospack find "$key" >/dev/null 2>&1 || [ "$key" = catkin ]; then continue; fi
  if ! grep -qxF "$key" <(tr -s ' \n' '\n' <<<"$upstream_keys $own_keys"); then
    echo "rosdep key '$key' (package.xml) is neither in rosdep/stereo_terrain_mapping.yaml nor in this script's checked list"
    status=1
  fi
done

# Offline rosdep over the package's own source: an empty distribution index and one yaml source.
mkdir -p "$tmp/sources" "$tmp/home"
printf '%%YAML 1.1\n---\ndistributions: {}\ntype: index\nversion: 4\n' > "$tmp/index-v4.yaml"
echo "yaml file://$own_yaml" > "$tmp/sources/30-stereo-terrain-mapping.list"
export ROSDISTRO_INDEX_URL="file://$tmp/index-v4.yaml" ROSDEP_SOURCE_PATH="$tmp/sources" ROS_HOME="$tmp/home"
rosdep update >/dev/null 2>&1
for os in debian:bookworm ubuntu:jammy ubuntu:noble; do
  # shellcheck disable=SC2086
  if ! out="$(rosdep resolve $own_keys --os="$os" 2>&1)"; then
    echo "rosdep cannot resolve the package's own keys on $os:"; echo "$out"; status=1
  fi
done

# Online: the default sources too (skipped without network, as on CI).
unset ROSDISTRO_INDEX_URL
cp "$tmp/sources/30-stereo-terrain-mapping.list" "$tmp/sources/10-own.list"
echo "yaml https://raw.githubusercontent.com/ros/rosdistro/master/rosdep/base.yaml" > "$tmp/sources/20-default.list"
echo "yaml https://raw.githubusercontent.com/ros/rosdistro/master/rosdep/python.yaml" >> "$tmp/sources/20-default.list"
if ROS_DISTRO=noetic rosdep update --rosdistro=noetic --include-eol-distros >/dev/null 2>&1; then
  ROS_DISTRO=noetic rosdep install --simulate --from-paths "$STM_REPO" --ignore-src -r --os=debian:bookworm ||
    status=1
else
  echo "check_rosdep_keys: no network, upstream keys checked against the list in this script only"
fi
[ $status -eq 0 ] && echo "check_rosdep_keys: every package.xml key resolves (own source: $(echo $own_keys))"
exit $status
