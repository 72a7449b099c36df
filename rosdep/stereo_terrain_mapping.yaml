# rosdep keys this package needs that ros/rosdistro's rosdep/base.yaml does not define (checked against
# base.yaml on 2026-12-17: every other system key in package.xml is there). Until they are merged upstream,
# add this file as a rosdep source (README.md, "In your own workspace"):
#   echo "yaml file://$PWD/rosdep/stereo_terrain_mapping.yaml" | \
#     sudo tee /etc/ros/rosdep/sources.list.d/30-stereo-terrain-mapping.list && rosdep update
# Google Highway, the SIMD library of the SAD matcher's and the terrain's kernels (find_package(hwy)).
libhwy-dev:
  arch: [highway]
  debian: [libhwy-dev]
  fedora: [highway-devel]
  ubuntu:
    '*': [libhwy-dev]
    focal: null
# Aravis' command-line tools (arv-tool-0.8: robot.launch's message says to list the cameras with it).
# base.yaml's `aravis` key would bring them, but it maps Debian to libaravis-0.6-0, which bookworm lacks.
aravis-tools:
  debian: [aravis-tools]
  ubuntu: [aravis-tools]
