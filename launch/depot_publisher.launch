<launch>
  <!-- A synthetic depot from a capture dataset: reference cameras and tube as static tf, one
       capture as the Fetch stereo pair. -->
  <arg name="dataset" default="$(find planetary_perception)/data/demo_depot"/>
  <arg name="config" default="$(find planetary_perception)/config/depot_publisher.yaml"/>
  <arg name="fetch_capture" default=""/>
  <node pkg="planetary_perception" type="depot_publisher" name="depot_publisher" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="dataset" value="$(arg dataset)"/>
    <param if="$(eval fetch_capture != '')" name="fetch_capture" value="$(arg fetch_capture)"/>
  </node>
  <arg name="rviz" default="false"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz_depot_publisher" args="-d $(find planetary_perception)/rviz/depot_publisher.rviz"/>
</launch>
