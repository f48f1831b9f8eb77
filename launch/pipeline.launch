<launch>
  <!-- The suite on a rover: its static tf and the perception nodes, parameters from config/.
       Each node issue adds its node here. -->
  <arg name="rover_frames_config" default="$(find planetary_perception)/config/rover_frames.yaml"/>
  <arg name="depot_map" default="$(find planetary_perception)/data/demo_depot_map"/>
  <!-- false when something else (depot_publisher in the demo) publishes the depot map's frames. -->
  <arg name="publish_map_frames" default="true"/>
  <!-- Skyline localization of the mast camera on a DEM; its pitch and roll from tf base_footprint
       (gravity-aligned, e.g. from the IMU) -> mast_camera_optical_frame. -->
  <arg name="skyline" default="true"/>
  <arg name="skyline_camera" default="mast_camera"/>
  <arg name="skyline_dem" default="$(find planetary_perception)/data/demo_skyline/dem.tif"/>
  <arg name="skyline_database" default="$(find planetary_perception)/data/demo_skyline/database.skydb"/>
  <!-- The sky mask: from a segmentation node with the sky / terrain model on the same image, or
       (skyline_segmentation:=false) from skyline_sky_mask (the demo's query publisher gives it). -->
  <arg name="skyline_segmentation" default="true"/>
  <arg name="skyline_sky_mask" default="$(arg skyline_camera)/segmentation/mask_sky"/>
  <!-- Toolpoint servoing of the arm's toolpoint camera onto targets chosen in mast camera images
       (action /toolpoint_servo/servo_to_target; the arm driver takes toolpoint_setpoint or toolpoint_twist). -->
  <arg name="servo" default="true"/>
  <arg name="servo_command_type" default=""/>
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
  <!-- Global position and heading of the mast camera on the DEM from its skyline (sky masks from
       the sky / terrain model). -->
  <include if="$(arg skyline)" file="$(find planetary_perception)/launch/skyline_localization.launch">
    <arg name="camera" value="$(arg skyline_camera)"/>
    <arg name="dem" value="$(arg skyline_dem)"/>
    <arg name="database" value="$(arg skyline_database)"/>
    <arg name="segmentation" value="$(arg skyline_segmentation)"/>
    <arg name="sky_mask" value="$(arg skyline_sky_mask)"/>
  </include>
  <include if="$(arg servo)" file="$(find planetary_perception)/launch/toolpoint_servo.launch">
    <arg name="command_type" value="$(arg servo_command_type)"/>
  </include>
</launch>
