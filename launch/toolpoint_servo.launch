<launch>
  <!-- Toolpoint registration servoing: action ~servo_to_target moves the arm's toolpoint camera
       onto a region chosen in a context (mast) camera image, commanding the arm on `setpoint`
       (command_type pose) or `twist` (command_type twist). -->
  <arg name="config" default="$(find planetary_perception)/config/toolpoint_servo.yaml"/>
  <!-- A YAML loaded over config, e.g. $(find planetary_perception)/config/toolpoint_servo_changed_light.yaml. -->
  <arg name="overrides" default=""/>
  <arg name="ns" default="/"/>
  <!-- The toolpoint camera: <camera>/image_raw and <camera>/camera_info. -->
  <arg name="camera" default="toolpoint_camera"/>
  <arg name="setpoint" default="toolpoint_setpoint"/>
  <arg name="twist" default="toolpoint_twist"/>
  <!-- pose | twist; empty: the config's. -->
  <arg name="command_type" default=""/>
  <!-- A <machine> of the launch that includes this one (pipeline.launch); empty: this computer. -->
  <arg name="machine" default=""/>
  <arg name="rviz" default="false"/>
  <group ns="$(arg ns)">
    <node pkg="planetary_perception" type="toolpoint_servo" name="toolpoint_servo"
          machine="$(arg machine)" output="screen" required="true">
      <rosparam command="load" file="$(arg config)"/>
      <rosparam if="$(eval overrides != '')" command="load" file="$(arg overrides)"/>
      <param if="$(eval command_type != '')" name="command_type" value="$(arg command_type)"/>
      <remap from="toolpoint_camera/image_raw" to="$(arg camera)/image_raw"/>
      <remap from="toolpoint_setpoint" to="$(arg setpoint)"/>
      <remap from="toolpoint_twist" to="$(arg twist)"/>
    </node>
  </group>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz_toolpoint_servo"
        args="-d $(find planetary_perception)/rviz/toolpoint_servo.rviz"/>
</launch>
