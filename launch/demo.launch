<launch>
  <!-- The pipeline on the embedded data; demo_report prints what was computed and ends the launch.
       headless:=true (make demo) runs without rviz. -->
  <arg name="headless" default="false"/>
  <!-- Unless headless: rviz with rviz_config (another view: e.g. rviz/tube_localization.rviz; rviz:=false:
       none, the launch still runs on), and slam_rviz:=true adds the SLAM's own view (rviz/stereo_slam.rviz
       on the /slam_demo tf tree). -->
  <arg name="rviz" default="true"/>
  <arg name="rviz_config" default="$(find planetary_perception)/rviz/suite.rviz"/>
  <arg name="slam_rviz" default="false"/>
  <!-- demo_report writes the SLAM's map files (keyframes, dense map, DEM, hillshade) here. -->
  <arg name="output_dir" default="/tmp/planetary_perception_demo"/>
  <arg name="dataset" default="$(find planetary_perception)/data/demo_depot"/>
  <arg name="skyline_data" default="$(find planetary_perception)/data/demo_skyline"/>
  <include file="$(find planetary_perception)/launch/pipeline.launch">
    <arg name="publish_map_frames" value="false"/>
    <!-- The demo's SLAM runs on its own sequence, under slam_demo (below). -->
    <arg name="slam" value="false"/>
    <!-- The skyline camera is skyline_query_publisher's (a query rendered on the synthetic
         mountain DEM, with its exact sky mask): not on the rover's tree. -->
    <arg name="skyline_camera" value="skyline_camera"/>
    <arg name="skyline_dem" value="$(arg skyline_data)/dem.tif"/>
    <arg name="skyline_database" value="$(arg skyline_data)/database.skydb"/>
    <arg name="skyline_segmentation" value="false"/>
    <arg name="skyline_sky_mask" value="skyline_camera/sky_mask"/>
  </include>
  <!-- The demo DEM is 8 km wide: the database must see as far as the images do (the node builds
       data/demo_skyline/database.skydb at its first start). -->
  <group ns="skyline_localization">
    <param name="render/view_horizon_m" value="12000"/>
    <!-- One localization every 5 s of images (each takes a second or two): CPU for the rest. -->
    <param name="min_period_s" value="5.0"/>
  </group>
  <include file="$(find planetary_perception)/launch/skyline_query_publisher.launch">
    <arg name="queries" value="$(arg skyline_data)/queries"/>
    <arg name="dem" value="$(arg skyline_data)/dem.tif"/>
    <arg name="camera" value="skyline_camera"/>
  </include>
  <include file="$(find planetary_perception)/launch/depot_publisher.launch">
    <arg name="dataset" value="$(arg dataset)"/>
  </include>
  <!-- The arm for the pipeline's toolpoint servo: a simulated one over a rock surface, with its own
       context camera (simulated_mast_camera, frame simulated_mast_camera_optical_frame: the rover's
       mast camera looks elsewhere); the toolpoint camera's mount from rover_frames. demo_report
       sends the servo one goal. -->
  <include file="$(find planetary_perception)/launch/simulated_arm.launch">
    <arg name="with_rover_frames" value="true"/>
    <arg name="context_camera" value="simulated_mast_camera"/>
  </include>
  <!-- Stereo SLAM on a short drive over the synthetic site (data/demo_sequence, rendered once by
       make demo): the bag replayed under /slam_demo, with a tf tree of its own (/slam_demo/tf:
       map -> odom -> base_link -> mast_link -> cameras) apart from the rover's; demo_report prints
       the odometry against the bag's ground truth. -->
  <arg name="slam_sequence" default="$(find planetary_perception)/data/demo_sequence/sequence.bag"/>
  <group ns="slam_demo">
    <remap from="/tf" to="/slam_demo/tf"/>
    <remap from="/tf_static" to="/slam_demo/tf_static"/>
    <include file="$(find planetary_perception)/launch/stereo_slam.launch"/>
    <node pkg="rosbag" type="play" name="player" args="--quiet --delay 5 --prefix /slam_demo $(arg slam_sequence)"/>
    <node if="$(eval slam_rviz and not headless)" pkg="rviz" type="rviz" name="rviz"
          args="-d $(find planetary_perception)/rviz/stereo_slam.rviz"/>
  </group>
  <!-- headless: the report ends the launch; with rviz, the launch runs on until Ctrl-C. -->
  <node pkg="planetary_perception" type="demo_report" name="demo_report" output="screen" required="$(arg headless)">
    <rosparam command="load" file="$(find planetary_perception)/config/demo_report.yaml"/>
    <param name="output_dir" value="$(arg output_dir)"/>
  </node>
  <node if="$(eval rviz and not headless)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(arg rviz_config)"/>
</launch>
