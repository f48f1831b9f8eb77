<launch>
  <!-- A simulated arm with a toolpoint camera over a rock surface, and a context (mast) camera
       looking down at it, for the toolpoint servo: takes `setpoint` (PoseStamped) and `twist`
       (TwistStamped) commands, publishes <camera>/image_raw + camera_info, <context_camera>/image_raw
       + camera_info (latched), tf arm_base -> toolpoint and the true camera pose. -->
  <arg name="config" default="$(find planetary_perception)/config/simulated_arm.yaml"/>
  <arg name="ns" default="/"/>
  <arg name="camera" default="toolpoint_camera"/>
  <arg name="context_camera" default="mast_camera"/>
  <arg name="setpoint" default="toolpoint_setpoint"/>
  <arg name="twist" default="toolpoint_twist"/>
  <!-- ideal | changed; visible | albedo; empty: the config's. -->
  <arg name="light" default=""/>
  <arg name="modality" default=""/>
  <!-- With rover_frames running (pipeline.launch): the toolpoint camera's mount comes from tf and
       the simulated context camera needs a frame of its own (rover_frames has the mast camera's). -->
  <arg name="with_rover_frames" default="false"/>
  <arg name="context_frame" default="simulated_mast_camera_optical_frame"/>
  <arg name="rviz" default="false"/>
  <group ns="$(arg ns)">
    <node pkg="planetary_perception" type="simulated_arm" name="simulated_arm" output="screen" required="true">
      <rosparam command="load" file="$(arg config)"/>
      <param if="$(eval light != '')" name="light" value="$(arg light)"/>
      <param if="$(eval modality != '')" name="modality" value="$(arg modality)"/>
      <param if="$(arg with_rover_frames)" name="camera_mount_source" value="tf"/>
      <param if="$(arg with_rover_frames)" name="frames/context_camera" value="$(arg context_frame)"/>
      <remap from="toolpoint_camera/image_raw" to="$(arg camera)/image_raw"/>
      <remap from="toolpoint_camera/camera_info" to="$(arg camera)/camera_info"/>
      <remap from="mast_camera/image_raw" to="$(arg context_camera)/image_raw"/>
      <remap from="mast_camera/camera_info" to="$(arg context_camera)/camera_info"/>
      <remap from="toolpoint_setpoint" to="$(arg setpoint)"/>
      <remap from="toolpoint_twist" to="$(arg twist)"/>
    </node>
  </group>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz_simulated_arm"
        args="-d $(find planetary_perception)/rviz/toolpoint_servo.rviz"/>
</launch>
