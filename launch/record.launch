<launch>
  <!-- rosbag record of what a replay (replay.launch) or a report needs: the cameras' images and
       camera_info, the IMU and tf as inputs; the nodes' results, the SLAM's trajectory and
       diagnostics as outputs (not the dense clouds, which the node saves as files: ~save_dense_map).
       Bags are named <prefix>_<date>.bag, LZ4-compressed, split at split_mb. -->
  <arg name="prefix" default="$(env HOME)/.ros/planetary_perception"/>
  <arg name="inputs" default="true"/>
  <arg name="outputs" default="true"/>
  <arg name="split_mb" default="2048"/>
  <arg name="stereo_camera" default="fetch_camera"/>
  <arg name="mast_camera" default="mast_camera"/>
  <arg name="toolpoint_camera" default="toolpoint_camera"/>
  <arg name="imu" default="imu/data"/>
  <!-- More topics to record, space-separated. -->
  <arg name="extra_topics" default=""/>
  <arg name="s" value="/$(arg stereo_camera)"/>
  <arg name="input_topics" value="/tf /tf_static /$(arg imu)
       $(arg s)/left/image_rect $(arg s)/left/camera_info $(arg s)/right/image_rect $(arg s)/right/camera_info
       /$(arg mast_camera)/image /$(arg mast_camera)/camera_info
       /$(arg toolpoint_camera)/image_raw /$(arg toolpoint_camera)/camera_info"/>
  <arg name="output_topics" value="/tube_localization/result /tube_localization/tube_pose
       /skyline_localization/fix /skyline_localization/pose /skyline_localization/score_map
       /toolpoint_servo/registration /toolpoint_servo/error /toolpoint_servo/servo_to_target/goal
       /toolpoint_servo/servo_to_target/result /toolpoint_servo/servo_to_target/feedback
       /stereo_slam/odometry /stereo_slam/path /stereo_slam/keyframes /stereo_slam/dem
       /diagnostics /diagnostics_agg /rosout_agg"/>
  <arg name="topics" value="$(eval (input_topics if inputs else '') + ' ' + (output_topics if outputs else '') + ' ' + extra_topics)"/>
  <node pkg="rosbag" type="record" name="recorder" output="screen"
        args="-o $(arg prefix) --lz4 --split --size=$(arg split_mb) $(arg topics)"/>
</launch>
