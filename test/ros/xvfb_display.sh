#!/usr/bin/env bash
# A virtual X server for the rviz test: Xvfb DISPLAY with GLX (Mesa's llvmpipe renders), no TCP.
# Usage (from a .test): xvfb_display.sh :97
exec Xvfb "${1:-:97}" -screen 0 1280x800x24 +extension GLX -nolisten tcp
