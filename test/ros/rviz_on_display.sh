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
# The socket can exist before the server answers; rviz once hung in its OpenGL set-up here (1 run in 4,
# under load). Wait until the server answers a query too.
for _ in $(seq 1 200); do xdpyinfo -display "$display" >/dev/null 2>&1 && break; sleep 0.05; done
xdpyinfo -display "$display" >/dev/null 2>&1 || { echo "rviz_on_display: X server on $display does not answer" >&2; exit 1; }
export DISPLAY=$display LIBGL_ALWAYS_SOFTWARE=1
exec rosrun rviz rviz -d "$config" "$@"
