# diagnostic_aggregator analyzers: /diagnostics_agg groups the pipeline's health by stage, so
# rqt_robot_monitor (or rostopic echo /diagnostics_agg) shows it at a glance.
analyzers:
  capture:
    type: diagnostic_aggregator/GenericAnalyzer
    path: Capture
    contains: ['capture']
  ptu:
    type: diagnostic_aggregator/GenericAnalyzer
    path: PTU
    contains: ['ptu']
  stereo:
    type: diagnostic_aggregator/GenericAnalyzer
    path: Stereo
    contains: ['stereo']
  mapping:
    type: diagnostic_aggregator/GenericAnalyzer
    path: Mapping
    contains: ['kinfu']
  terrain:
    type: diagnostic_aggregator/GenericAnalyzer
    path: Terrain
    contains: ['terrain']
  calibration:
    type: diagnostic_aggregator/GenericAnalyzer
    path: Calibration
    contains: ['calibration']
