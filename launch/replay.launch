<launch>
  <!-- A recorded bag replayed into the suite: rosbag play with clock, every node on use_sim_time.
       roslaunch planetary_perception replay.launch bag:=/path/to/drive.bag
       The bag's camera topics are remapped onto the pipeline's (bag_camera -> camera); its /tf and
       /tf_static (the rover's mounts as recorded, e.g. by record.launch) are played, so the rover's
       own static tf stays off unless rover_frames:=true. By default the SLAM and the segmentation
       run; tube:=true, skyline:=true, servo:=true add the others (they need their depot map, DEM
       and arm). -->
  <arg name="bag"/>
  <arg name="rate" default="1.0"/>
  <!-- Seconds into the bag to start from, and to wait before playing (the nodes subscribe first). -->
  <arg name="start_s" default="0"/>
  <arg name="delay_s" default="3"/>
  <arg name="loop" default="false"/>
  <!-- The stereo camera's namespace in the bag and in the pipeline. -->
  <arg name="bag_camera" default="fetch_camera"/>
  <arg name="camera" default="fetch_camera"/>
  <!-- false: the bag carries no rover tf; the rover's static tf (rover_frames) is published instead. -->
  <arg name="bag_tf" default="true"/>
  <arg name="segmentation" default="true"/>
  <arg name="slam" default="true"/>
  <arg name="slam_features" default="orb"/>
  <arg name="tube" default="false"/>
  <arg name="depot_map" default="$(find planetary_perception)/data/demo_depot_map"/>
  <arg name="skyline" default="false"/>
  <arg name="servo" default="false"/>
  <arg name="diagnostics" default="true"/>
  <arg name="rviz" default="false"/>
  <param name="use_sim_time" value="true"/>

  <include file="$(find planetary_perception)/launch/pipeline.launch">
    <arg name="replay" value="true"/>
    <arg name="rover_frames" value="$(eval not bag_tf)"/>
    <arg name="segmentation" value="$(arg segmentation)"/>
    <arg name="segmentation_camera" value="$(arg camera)"/>
    <arg name="tube" value="$(arg tube)"/>
    <arg name="depot_map" value="$(arg depot_map)"/>
    <arg name="skyline" value="$(arg skyline)"/>
    <arg name="servo" value="$(arg servo)"/>
    <arg name="slam" value="$(arg slam)"/>
    <arg name="slam_camera" value="$(arg camera)"/>
    <arg name="slam_features" value="$(arg slam_features)"/>
    <arg name="diagnostics" value="$(arg diagnostics)"/>
  </include>

  <arg name="loop_flag" value="$(eval '--loop' if loop else '')"/>
  <node pkg="rosbag" type="play" name="player"
        args="--clock --quiet --delay $(arg delay_s) --rate $(arg rate) --start $(arg start_s) $(arg loop_flag) $(arg bag)">
    <remap from="/$(arg bag_camera)/left/image_rect" to="/$(arg camera)/left/image_rect"/>
    <remap from="/$(arg bag_camera)/right/image_rect" to="/$(arg camera)/right/image_rect"/>
    <remap from="/$(arg bag_camera)/left/camera_info" to="/$(arg camera)/left/camera_info"/>
    <remap from="/$(arg bag_camera)/right/camera_info" to="/$(arg camera)/right/camera_info"/>
    <remap unless="$(arg bag_tf)" from="/tf" to="/replay/bag_tf"/>
    <remap unless="$(arg bag_tf)" from="/tf_static" to="/replay/bag_tf_static"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find planetary_perception)/rviz/stereo_slam.rviz"/>
</launch>
