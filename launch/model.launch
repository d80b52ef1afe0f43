<!-- Starts the stiffness-matrix model node <ns>/model with the stage geometry and model parameters. -->
<launch>
  <arg name="ns" default="xystage" doc="namespace of this stage" />
  <arg name="config_dir" default="$(find xystage_bringup)/config" doc="folder of the YAML parameter files" />
  <arg name="geometry" default="$(arg config_dir)/stage_geometry.yaml" doc="mechanism as data" />
  <arg name="model_config" default="$(arg config_dir)/model.yaml" doc="material, design, checks, optimiser" />
  <arg name="output" default="screen" />
  <group ns="$(arg ns)">
    <node name="model" pkg="xystage_model" type="model_node" output="$(arg output)" required="true">
      <!-- config_file beside each load: errors name the file (xystage_params/param_tree.h) -->
      <rosparam command="load" file="$(arg geometry)" />
      <param name="stage_geometry/config_file" value="$(arg geometry)" />
      <rosparam command="load" file="$(arg model_config)" />
      <param name="config_file" value="$(arg model_config)" />
    </node>
  </group>
</launch>
