<launch>
  <!-- Stereo SLAM on a rectified pair: ~odometry, ~path, ~map_points, ~keyframes, tf map -> odom ->
       base_link; services ~reset and ~save. The dense map fused at keyframes: ~dense_points,
       ~octomap_points, ~octomap_markers, ~dem, ~hillshade; services ~save_dense_map, ~export_dem,
       ~clear_dense_map. -->
  <arg name="config" default="$(find planetary_perception)/config/stereo_slam.yaml"/>
  <!-- The stereo camera: <camera>/{left,right}/image_rect (or image_raw with input: raw) and
       <camera>/{left,right}/camera_info. -->
  <arg name="camera" default="fetch_camera"/>
  <!-- Features (akaze, the paper's; orb, the fast one) and the place-recognition vocabulary trained
       for them (models/README.md); vocabulary empty: the config's slam/loop/vocabulary. -->
  <arg name="features" default="akaze"/>
  <arg name="vocabulary" default="$(find planetary_perception)/models/stereo_slam_vocabulary_$(arg features).yml.gz"/>
  <!-- true: every pair processed in order (replays); false: the newest only (live cameras); empty: the config's. -->
  <arg name="deterministic" default=""/>
  <!-- false: no dense map (SLAM only); empty: the config's dense_map/enabled. -->
  <arg name="dense_map" default=""/>
  <arg name="name" default="stereo_slam"/>
  <!-- A <machine> of the launch that includes this one (pipeline.launch); empty: this computer. -->
  <arg name="machine" default=""/>
  <arg name="rviz" default="false"/>
  <node pkg="planetary_perception" type="stereo_slam" name="$(arg name)"
        machine="$(arg machine)" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="slam/features/type" value="$(arg features)"/>
    <param if="$(eval vocabulary != '')" name="slam/loop/vocabulary" value="$(arg vocabulary)"/>
    <param if="$(eval deterministic != '')" name="deterministic" value="$(arg deterministic)"/>
    <param if="$(eval dense_map != '')" name="dense_map/enabled" value="$(arg dense_map)"/>
    <remap from="left/image_rect" to="$(arg camera)/left/image_rect"/>
    <remap from="right/image_rect" to="$(arg camera)/right/image_rect"/>
    <remap from="left/image_raw" to="$(arg camera)/left/image_raw"/>
    <remap from="right/image_raw" to="$(arg camera)/right/image_raw"/>
    <remap from="left/camera_info" to="$(arg camera)/left/camera_info"/>
    <remap from="right/camera_info" to="$(arg camera)/right/camera_info"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz_stereo_slam"
        args="-d $(find planetary_perception)/rviz/stereo_slam.rviz"/>
</launch>
