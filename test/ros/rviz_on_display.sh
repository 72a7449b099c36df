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
# rviz aborts now and then in its OpenGL set-up under llvmpipe (SIGABRT right after "Forcing OpenGl version
# 0", 1 run in 6 here): a start that dies within 20 s is retried, twice at most. A later exit is rviz's own.
child=""
trap '[ -n "$child" ] && kill -INT "$child" 2>/dev/null; wait "$child" 2>/dev/null; exit 0' INT TERM
for attempt in 1 2 3; do
  started=$(date +%s)
  rosrun rviz rviz -d "$config" "$@" &
  child=$!
  set +e
  wait "$child"
  rc=$?
  set -e
  if [ $rc -eq 0 ] || [ $(( $(date +%s) - started )) -ge 20 ]; then exit $rc; fi
  echo "rviz_on_display: rviz exited with $rc after $(( $(date +%s) - started )) s (attempt $attempt); starting it again" >&2
done
exit $rc
