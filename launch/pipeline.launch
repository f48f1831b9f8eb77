<launch>
  <!-- The suite on a rover: its static tf and the perception nodes, parameters from config/.
       Each node issue adds its node here. -->
  <arg name="rover_frames_config" default="$(find planetary_perception)/config/rover_frames.yaml"/>
  <include file="$(find planetary_perception)/launch/rover_frames.launch">
    <arg name="config" value="$(arg rover_frames_config)"/>
  </include>
  <!-- Rock / sand / tube classes of the Fetch left camera (masks for the tube localizer). -->
  <include file="$(find planetary_perception)/launch/segmentation.launch"/>
</launch>
