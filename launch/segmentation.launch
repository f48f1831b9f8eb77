<launch>
  <!-- Per-pixel classes of `image` from a trained network: labels, masks, overlay. -->
  <arg name="model" default="$(find planetary_perception)/models/rock_sand_tube.onnx"/>
  <arg name="config" default="$(find planetary_perception)/config/segmentation.yaml"/>
  <arg name="image" default="fetch_camera/left/image_rect"/>
  <arg name="ns" default="fetch_camera/left/segmentation"/>
  <!-- A <machine> of the launch that includes this one (pipeline.launch); empty: this computer. -->
  <arg name="machine" default=""/>
  <arg name="rviz" default="false"/>
  <node pkg="planetary_perception" type="segmentation" name="segmentation"
        machine="$(arg machine)" ns="$(arg ns)" output="screen" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="model" value="$(arg model)"/>
    <remap from="image" to="/$(arg image)"/>
  </node>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz_segmentation" args="-d $(find planetary_perception)/rviz/segmentation.rviz"/>
</launch>
