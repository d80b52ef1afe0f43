<!-- Adds the controller nodelet (feedforward + PID, Trajectory action /xystage/trajectory) to the running driver's nodelet manager. -->
<launch>
  <arg name="manager" default="/xystage/manager" doc="nodelet manager that runs the driver nodelet" />
  <arg name="loop" default="/xystage/driver" doc="name of the driver's sample loop in xystage_driver::LoopRegistry" />
  <arg name="config" default="$(find xystage_bringup)/config/controller.yaml" doc="gains, gain design and goal validation" />
  <arg name="plant" default="$(find xystage_bringup)/config/plant.yaml" doc="nominal identified plants (Eqs. 37-38, SI)" />
  <arg name="stage" default="$(find xystage_bringup)/config/stage.yaml" doc="travel and voltage limits" />

  <group ns="xystage">
    <rosparam command="load" file="$(arg plant)" />
    <rosparam command="load" file="$(arg stage)" />
    <node pkg="nodelet" type="nodelet" name="controller" args="load xystage_control/ControllerNodelet $(arg manager)"
          output="screen" required="true">
      <rosparam command="load" file="$(arg config)" />
      <param name="loop" value="$(arg loop)" />
    </node>
  </group>
</launch>
