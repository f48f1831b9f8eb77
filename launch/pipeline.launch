<launch>
  <!-- The suite on a rover: its static tf, the five perception nodes and the diagnostics aggregator,
       parameters from config/. Each node can be left out (<node>:=false) and placed on another
       computer of the rover's network (<node>_machine:=compute with compute_address; README "More
       than one computer"). -->

  <!-- The rover's fixed mounts as static tf; false when they come from elsewhere (a bag's /tf_static). -->
  <arg name="rover_frames" default="true"/>
  <arg name="rover_frames_config" default="$(find planetary_perception)/config/rover_frames.yaml"/>
  <!-- true under a replay (replay.launch): the SLAM processes every pair in order. -->
  <arg name="replay" default="false"/>

  <!-- Rock / sand / tube classes of the Fetch left camera (labels, masks, overlay while subscribed). -->
  <arg name="segmentation" default="true"/>
  <arg name="segmentation_camera" default="fetch_camera"/>
  <!-- The Fetch camera and the tubes against the depot map (it segments both images itself). -->
  <arg name="tube" default="true"/>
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
  <!-- Stereo SLAM and the dense map on the Fetch stereo pair. With the tube localizer, which owns
       map -> odom against the depot map, the SLAM is the rover's odometry (odom -> base_link) and
       keeps its own map frame, slam_map. ORB features by default: real time on one core. -->
  <arg name="slam" default="true"/>
  <arg name="slam_camera" default="fetch_camera"/>
  <arg name="slam_features" default="orb"/>
  <arg name="slam_dense_map" default=""/>
  <!-- The diagnostics aggregator: /diagnostics_agg grouped per node (config/diagnostics/aggregator.yaml). -->
  <arg name="diagnostics" default="true"/>

  <!-- More than one computer: a second computer, "compute", reached by ssh (its host key in
       ~/.ssh/known_hosts); the env-loader is a path on that computer (the same checkout and build
       there). Empty address: everything runs here. -->
  <arg name="compute_address" default=""/>
  <arg name="compute_user" default=""/>
  <arg name="compute_env_loader" default="$(find planetary_perception)/scripts/env_loader.sh"/>
  <machine if="$(eval compute_address != '' and compute_user == '')" name="compute"
           address="$(arg compute_address)" env-loader="$(arg compute_env_loader)" timeout="30" default="never"/>
  <machine if="$(eval compute_address != '' and compute_user != '')" name="compute"
           address="$(arg compute_address)" user="$(arg compute_user)" env-loader="$(arg compute_env_loader)"
           timeout="30" default="never"/>
  <!-- Where each node runs: a <machine> name (compute, or one a wrapping launch file defines); empty: here. -->
  <arg name="segmentation_machine" default=""/>
  <arg name="tube_machine" default=""/>
  <arg name="skyline_machine" default=""/>
  <arg name="servo_machine" default=""/>
  <arg name="slam_machine" default=""/>

  <include if="$(arg rover_frames)" file="$(find planetary_perception)/launch/rover_frames.launch">
    <arg name="config" value="$(arg rover_frames_config)"/>
  </include>
  <include if="$(arg segmentation)" file="$(find planetary_perception)/launch/segmentation.launch">
    <arg name="image" value="$(arg segmentation_camera)/left/image_rect"/>
    <arg name="ns" value="$(arg segmentation_camera)/left/segmentation"/>
    <arg name="machine" value="$(arg segmentation_machine)"/>
  </include>
  <include if="$(arg tube)" file="$(find planetary_perception)/launch/tube_localization.launch">
    <arg name="depot_map" value="$(arg depot_map)"/>
    <arg name="publish_map_frames" value="$(arg publish_map_frames)"/>
    <arg name="machine" value="$(arg tube_machine)"/>
  </include>
  <include if="$(arg skyline)" file="$(find planetary_perception)/launch/skyline_localization.launch">
    <arg name="camera" value="$(arg skyline_camera)"/>
    <arg name="dem" value="$(arg skyline_dem)"/>
    <arg name="database" value="$(arg skyline_database)"/>
    <arg name="segmentation" value="$(arg skyline_segmentation)"/>
    <arg name="sky_mask" value="$(arg skyline_sky_mask)"/>
    <arg name="machine" value="$(arg skyline_machine)"/>
  </include>
  <include if="$(arg servo)" file="$(find planetary_perception)/launch/toolpoint_servo.launch">
    <arg name="command_type" value="$(arg servo_command_type)"/>
    <arg name="machine" value="$(arg servo_machine)"/>
  </include>
  <include if="$(arg slam)" file="$(find planetary_perception)/launch/stereo_slam.launch">
    <arg name="camera" value="$(arg slam_camera)"/>
    <arg name="features" value="$(arg slam_features)"/>
    <arg name="dense_map" value="$(arg slam_dense_map)"/>
    <arg name="deterministic" value="$(arg replay)"/>
    <arg name="machine" value="$(arg slam_machine)"/>
  </include>
  <group if="$(eval slam and tube)" ns="stereo_slam">
    <param name="frames/map" value="slam_map"/>
    <param name="publish_map_tf" value="false"/>
  </group>
  <node if="$(arg diagnostics)" pkg="diagnostic_aggregator" type="aggregator_node" name="diagnostic_aggregator">
    <rosparam command="load" file="$(find planetary_perception)/config/diagnostics/aggregator.yaml"/>
  </node>
</launch>
