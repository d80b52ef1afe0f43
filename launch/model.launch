<!-- Starts the stiffness-matrix model node /xystage/model with the stage geometry and model parameters. -->
<launch>
  <arg name="geometry" default="$(find xystage_bringup)/config/stage_geometry.yaml" doc="mechanism as data" />
  <arg name="model_config" default="$(find xystage_bringup)/config/model.yaml" doc="material, design, checks, optimiser" />
  <arg name="output" default="screen" />
  <group ns="xystage">
    <node name="model" pkg="xystage_model" type="model_node" output="$(arg output)" required="true">
      <rosparam command="load" file="$(arg geometry)" />
      <rosparam command="load" file="$(arg model_config)" />
    </node>
  </group>
</launch>
