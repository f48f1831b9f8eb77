<launch>
  <!-- The rover's fixed sensor and arm mounts as static tf. -->
  <arg name="config" default="$(find planetary_perception)/config/rover_frames.yaml"/>
  <node pkg="planetary_perception" type="rover_frames" name="rover_frames" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
  </node>
  <arg name="rviz" default="false"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz_rover_frames" args="-d $(find planetary_perception)/rviz/rover_frames.rviz"/>
</launch>
