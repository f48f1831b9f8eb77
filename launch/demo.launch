<launch>
  <!-- The pipeline on the embedded data; demo_report prints what was computed and ends the launch.
       headless:=true (make demo) runs without rviz. -->
  <arg name="headless" default="false"/>
  <arg name="dataset" default="$(find planetary_perception)/data/demo_depot"/>
  <include file="$(find planetary_perception)/launch/pipeline.launch">
    <arg name="publish_map_frames" value="false"/>
  </include>
  <include file="$(find planetary_perception)/launch/depot_publisher.launch">
    <arg name="dataset" value="$(arg dataset)"/>
  </include>
  <!-- headless: the report ends the launch; with rviz, the launch runs on until Ctrl-C. -->
  <node pkg="planetary_perception" type="demo_report" name="demo_report" output="screen" required="$(arg headless)">
    <rosparam command="load" file="$(find planetary_perception)/config/demo_report.yaml"/>
  </node>
  <node unless="$(arg headless)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find planetary_perception)/rviz/suite.rviz"/>
</launch>
