<launch>
  <!-- Global position and heading on a DEM from the skyline of a camera image. With
       segmentation:=true (the default) a segmentation node with the sky / terrain model makes the
       sky mask from the same image, so that this one launch goes from image to fix. -->
  <arg name="config" default="$(find planetary_perception)/config/skyline_localization.yaml"/>
  <arg name="dem" default="$(find planetary_perception)/data/demo_skyline/dem.tif"/>
  <arg name="database" default="$(find planetary_perception)/data/demo_skyline/database.skydb"/>
  <arg name="camera" default="mast_camera"/>
  <arg name="image" default="$(arg camera)/image"/>
  <arg name="camera_info" default="$(arg camera)/camera_info"/>
  <arg name="segmentation" default="true"/>
  <arg name="sky_model" default="$(find planetary_perception)/models/sky_terrain.onnx"/>
  <!-- The sky mask (mono8, nonzero = sky; or labels with mask_type: labels): segmentation's by default. -->
  <arg name="sky_mask" default="$(arg camera)/segmentation/mask_sky"/>
  <!-- The IMU (sensor_msgs/Imu with orientation), for orientation_source: imu. -->
  <arg name="imu" default="imu/data"/>
  <!-- A <machine> of the launch that includes this one (pipeline.launch); empty: this computer. -->
  <arg name="machine" default=""/>
  <arg name="rviz" default="false"/>
  <include if="$(arg segmentation)" file="$(find planetary_perception)/launch/segmentation.launch">
    <arg name="model" value="$(arg sky_model)"/>
    <arg name="config" value="$(find planetary_perception)/config/segmentation_sky.yaml"/>
    <arg name="image" value="$(arg image)"/>
    <arg name="ns" value="$(arg camera)/segmentation"/>
    <arg name="machine" value="$(arg machine)"/>
  </include>
  <node pkg="planetary_perception" type="skyline_localization" name="skyline_localization"
        machine="$(arg machine)" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="dem" value="$(arg dem)"/>
    <param name="database" value="$(arg database)"/>
    <remap from="image" to="$(arg image)"/>
    <remap from="camera_info" to="$(arg camera_info)"/>
    <remap from="sky_mask" to="$(arg sky_mask)"/>
    <remap from="imu" to="$(arg imu)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz_skyline_localization"
        args="-d $(find planetary_perception)/rviz/skyline_localization.rviz"/>
</launch>
