# diagnostic_aggregator (launch/pipeline.launch, diagnostics:=true): /diagnostics_agg groups the
# suite's statuses per capability, for rqt_robot_monitor or `rostopic echo /diagnostics_agg`.
# A status is named "<node name>: <task>"; each node's task name is matched whatever its namespace.
# timeout: a node silent this long is shown stale (the nodes report every second).
pub_rate: 1.0
analyzers:
  perception:
    type: diagnostic_aggregator/AnalyzerGroup
    path: Perception
    analyzers:
      segmentation:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Segmentation
        contains: [': segmentation']
        timeout: 5.0
      tube_localization:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Tube localization
        contains: [': tube localization']
        timeout: 5.0
      skyline_localization:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Skyline localization
        contains: [': skyline localization']
        timeout: 5.0
      toolpoint_servo:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Toolpoint servo
        contains: [': toolpoint servo']
        timeout: 5.0
      stereo_slam:
        type: diagnostic_aggregator/GenericAnalyzer
        path: Stereo SLAM
        contains: [': stereo slam']
        timeout: 5.0
