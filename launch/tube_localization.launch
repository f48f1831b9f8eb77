<launch>
  <!-- The Fetch camera and the depot's tubes located against a depot map from rock features. -->
  <arg name="depot_map" default="$(find planetary_perception)/data/demo_depot_map"/>
  <arg name="config" default="$(find planetary_perception)/config/tube_localization.yaml"/>
  <arg name="model" default="$(find planetary_perception)/models/rock_sand_tube.onnx"/>
  <arg name="camera" default="fetch_camera"/>
  <arg name="publish_map_frames" default="true"/>
  <!-- Rock masks (mask_source: topics), e.g. from one segmentation node per camera. -->
  <arg name="mask_left" default="$(arg camera)/left/segmentation/mask_rock"/>
  <arg name="mask_right" default="$(arg camera)/right/segmentation/mask_rock"/>
  <!-- A <machine> of the launch that includes this one (pipeline.launch); empty: this computer. -->
  <arg name="machine" default=""/>
  <arg name="rviz" default="false"/>
  <node pkg="planetary_perception" type="tube_localization" name="tube_localization"
        machine="$(arg machine)" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="depot_map" value="$(arg depot_map)"/>
    <param name="segmentation_model" value="$(arg model)"/>
    <param name="publish_map_frames" value="$(arg publish_map_frames)"/>
    <remap from="left/image_rect" to="$(arg camera)/left/image_rect"/>
    <remap from="right/image_rect" to="$(arg camera)/right/image_rect"/>
    <remap from="left/camera_info" to="$(arg camera)/left/camera_info"/>
    <remap from="right/camera_info" to="$(arg camera)/right/camera_info"/>
    <remap from="left/mask_rock" to="$(arg mask_left)"/>
    <remap from="right/mask_rock" to="$(arg mask_right)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz_tube_localization" args="-d $(find planetary_perception)/rviz/tube_localization.rviz"/>
</launch>
