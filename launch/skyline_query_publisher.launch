<launch>
  <!-- A skyline query set as a camera for skyline_localization: one query's image, camera_info and
       exact sky mask on <camera>/..., its pitch and roll as tf base_footprint ->
       <camera>_optical_frame, its true pose as tf dem -> <camera>_ground_truth. -->
  <arg name="queries" default="$(find planetary_perception)/data/demo_skyline/queries"/>
  <arg name="dem" default="$(find planetary_perception)/data/demo_skyline/dem.tif"/>
  <arg name="config" default="$(find planetary_perception)/config/skyline_query_publisher.yaml"/>
  <arg name="camera" default="skyline_camera"/>
  <arg name="index" default="0"/>
  <arg name="cycle" default="false"/>
  <node pkg="planetary_perception" type="skyline_query_publisher" name="skyline_query_publisher" output="screen"
        required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="queries" value="$(arg queries)"/>
    <param name="dem" value="$(arg dem)"/>
    <param name="camera" value="$(arg camera)"/>
    <param name="index" value="$(arg index)"/>
    <param name="cycle" value="$(arg cycle)"/>
  </node>
</launch>
