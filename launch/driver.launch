<!-- Starts the /xystage/manager nodelet manager and the /xystage/driver nodelet (simulated stage by default). -->
<launch>
  <arg name="pacing" default="lockstep" doc="lockstep (deterministic, publishes /clock) or realtime (wall clock)"/>
  <arg name="backend" default="simulator" doc="simulator or comedi"/>
  <arg name="lockstep_max_speed" default="5.0" doc="multiple of real time lockstep may run at (0 = unbounded)"/>
  <arg name="seed" default="1" doc="simulator seed"/>
  <arg name="start_manager" default="true" doc="false when an including launch file starts /xystage/manager"/>
  <arg name="use_sim_time" default="$(eval pacing == 'lockstep')" doc="true under lockstep, where the driver owns /clock"/>
  <arg name="driver_config" default="$(find xystage_bringup)/config/driver.yaml"/>
  <arg name="simulator_config" default="$(find xystage_bringup)/config/simulator.yaml"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <group ns="xystage">
    <rosparam file="$(find xystage_bringup)/config/plant.yaml" command="load"/>
    <rosparam file="$(find xystage_bringup)/config/stage.yaml" command="load"/>
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="manager" args="manager" output="screen">
      <param name="num_worker_threads" value="4"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="driver" args="load xystage_driver/DriverNodelet manager" output="screen">
      <rosparam file="$(arg driver_config)" command="load"/>
      <rosparam file="$(arg simulator_config)" command="load" ns="simulator"/>
      <param name="backend" value="$(arg backend)"/>
      <param name="pacing" value="$(arg pacing)"/>
      <param name="lockstep_max_speed" value="$(arg lockstep_max_speed)" type="double"/>
      <param name="simulator/seed" value="$(arg seed)" type="int"/>
    </node>
  </group>
</launch>
