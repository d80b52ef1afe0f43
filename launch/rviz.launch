<!-- rviz with the stage's saved view: model, magnified reference/actual paths, errors as text. -->
<launch>
  <arg name="ns" default="xystage" doc="namespace of the stage to look at" />
  <arg name="config" default="$(find xystage_bringup)/rviz/xystage.rviz" doc="rviz config file" />
  <group ns="$(arg ns)">
    <!-- relative names in the config (robot_description, markers) resolve inside the stage's namespace -->
    <node name="rviz" pkg="rviz" type="rviz" args="-d $(arg config)" required="false" />
  </group>
</launch>
