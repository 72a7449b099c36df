#!/usr/bin/env bash
# Installs every dependency from Debian 12's own packages (ROS 1 at Noetic level lives under /usr).
set -euo pipefail
if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends \
  build-essential cmake catkin ros-base-dev rosbash libnodeletlib-dev libnodeletlib-tools \
  libpcl-ros-dev libpcl-conversions-dev libpcl-dev libtf2-ros-dev libtf2-eigen-dev \
  libcv-bridge-dev libimage-transport-dev libimage-geometry-dev libcamera-info-manager-dev \
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure \
  librostest-dev python3-rostest python3-rosbag librosbag-dev python3-sensor-msgs python3-yaml \
  liboctomap-dev libaravis-dev aravis-tools libopencv-dev libopencv-contrib-dev libeigen3-dev libgtest-dev \
  libyaml-cpp-dev libhwy-dev libdiagnostic-updater-dev libdiagnostic-aggregator-tools \
  ros-message-generation ros-message-runtime libvisualization-msgs-dev libstd-srvs-dev libnav-msgs-dev \
  libdiagnostic-aggregator-dev rviz xvfb x11-utils imagemagick libgl1-mesa-dri \
  ros-robot-state-publisher liburdf-dev catkin-lint python3-rosdep2 python3-matplotlib python3-diagnostic-msgs
