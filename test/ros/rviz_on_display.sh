#!/usr/bin/env bash
# Starts rviz on an X display once its server is up (the socket exists), software-rendered.
# Usage (from a .test): rviz_on_display.sh :97 CONFIG.rviz [roslaunch's __name/__log args]
set -euo pipefail
display=$1
config=$2
shift 2
socket=/tmp/.X11-unix/X${display#:}
for _ in $(seq 1 200); do [ -S "$socket" ] && break; sleep 0.05; done
[ -S "$socket" ] || { echo "rviz_on_display: no X server on $display" >&2; exit 1; }
export DISPLAY=$display LIBGL_ALWAYS_SOFTWARE=1
exec rosrun rviz rviz -d "$config" "$@"
