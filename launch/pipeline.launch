<launch>
  <!-- The suite on a rover: its static tf and the perception nodes, parameters from config/.
       Each node issue adds its node here. -->
  <arg name="rover_frames_config" default="$(find planetary_perception)/config/rover_frames.yaml"/>
  <arg name="depot_map" default="$(find planetary_perception)/data/demo_depot_map"/>
  <!-- false when something else (depot_publisher in the demo) publishes the depot map's frames. -->
  <arg name="publish_map_frames" default="true"/>
  <include file="$(find planetary_perception)/launch/rover_frames.launch">
    <arg name="config" value="$(arg rover_frames_config)"/>
  </include>
  <!-- Rock / sand / tube classes of the Fetch left camera (masks for the tube localizer). -->
  <include file="$(find planetary_perception)/launch/segmentation.launch"/>
  <!-- The Fetch camera and the tubes against the depot map (segments both images itself). -->
  <include file="$(find planetary_perception)/launch/tube_localization.launch">
    <arg name="depot_map" value="$(arg depot_map)"/>
    <arg name="publish_map_frames" value="$(arg publish_map_frames)"/>
  </include>
</launch>
