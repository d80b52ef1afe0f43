<!-- Starts the nodelet manager <ns>/manager and the driver nodelet <ns>/driver (simulated stage by default).
     launch/stage.launch includes it; on its own it is the bare driver for tests and bring-up. -->
<launch>
  <arg name="ns" default="xystage" doc="namespace of this stage"/>
  <arg name="pacing" default="lockstep" doc="lockstep (deterministic, publishes /clock) or realtime (wall clock)"/>
  <arg name="backend" default="simulator" doc="simulator or comedi"/>
  <arg name="lockstep_max_speed" default="5.0" doc="multiple of real time lockstep may run at (0 = unbounded)"/>
  <arg name="seed" default="" doc="simulator seed; '' = the seed of simulator_config (config/simulator.yaml)"/>
  <arg name="lockstep_idle" default="" doc="lockstep: pause or run while nothing asks for loop time; '' = lockstep_idle of driver_config (pause as shipped)"/>
  <arg name="start_manager" default="true" doc="false when an including launch file starts &lt;ns&gt;/manager"/>
  <arg name="required" default="false" doc="true: roslaunch stops everything when the manager or the driver dies (stage.launch)"/>
  <arg name="use_sim_time" default="$(eval pacing == 'lockstep')" doc="true under lockstep, where the driver owns /clock"/>
  <arg name="open_loop" default="false" doc="true: follow open-loop voltage_command messages (otherwise refused and counted; docs/security.md)"/>
  <arg name="fault_injection" default="false" doc="true: advertise ~inject_fault (simulator faults, for tests)"/>
  <arg name="controller_loss" default="hold" doc="hold or ramp (to rest) when the controller's law detaches while the driver runs"/>
  <arg name="controller_loss_shutdown_after" default="5.0" doc="s without a law after a controller loss until the driver shuts the stack down (0 = never)"/>
  <arg name="guard" default="$(eval backend == 'comedi')" doc="comedi: start the guard process &lt;ns&gt;/guard, which writes the rest voltage when the loop's heartbeat stops (xystage_driver README)"/>
  <arg name="guard_timeout" default="0.1" doc="s of heartbeat silence after which the guard writes stop/rest_voltage"/>
  <arg name="master_loss_shutdown_after" default="3.0" doc="s (wall) after the ROS master is lost (the loop holds meanwhile) until the driver ends the stack, unless the master lists it again"/>
  <arg name="config_dir" default="$(find xystage_bringup)/config" doc="folder of the YAML parameter files"/>
  <arg name="driver_config" default="$(arg config_dir)/driver.yaml"/>
  <arg name="simulator_config" default="$(arg config_dir)/simulator.yaml"/>
  <arg name="simulator_plant" default="$(find xystage_bringup)/config/plant.yaml" doc="the simulated stage's plant before simulator_config's mismatch: the shipped paper plant, not config_dir's plant.yaml (which identification replaces); name your plant.yaml here to rehearse your own stage"/>
  <arg name="aux_config" default="" doc="YAML loaded into the driver's namespace after the others: its aux_inputs and simulator/detector (config/detector_grating.yaml); '' = none"/>

  <!-- First, at parse time (roslaunch runs a command parameter while it reads the file, before it writes any
       parameter or starts any node): refuse to start when a running stack uses this namespace, instead of
       taking over its node names (the master would shut the running stack down) and overwriting its
       parameters. Exit 1 with "namespace /<ns> is in use by <node> at <uri>" (scripts/namespace_guard). -->
  <group if="$(arg start_manager)" ns="$(arg ns)">
    <param name="namespace_guard" command="$(find xystage_bringup)/scripts/namespace_guard $(arg ns)"/>
  </group>
  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <!-- Beside each rosparam load, `config_file` records the file (roslaunch does not), and `config_overrides`
       the launch arguments that replace file values, so that a refused parameter is named with its source
       (xystage_params/param_tree.h). -->
  <group ns="$(arg ns)">
    <rosparam file="$(arg config_dir)/plant.yaml" command="load"/>
    <param name="nominal_plant/config_file" value="$(arg config_dir)/plant.yaml"/>
    <rosparam file="$(arg config_dir)/stage.yaml" command="load"/>
    <param name="stage/config_file" value="$(arg config_dir)/stage.yaml"/>
    <node if="$(arg start_manager)" pkg="nodelet" type="nodelet" name="manager" args="manager" output="screen"
          required="$(arg required)">
      <param name="num_worker_threads" value="4"/>
    </node>
    <!-- no bond: its heartbeat runs on ROS time, which lockstep advances 5x faster than the wall, so a busy
         machine "broke" it and unloaded the driver mid-run (roslaunch's shutdown still unloads the nodelet
         through its loader) -->
    <node pkg="nodelet" type="nodelet" name="driver" args="load xystage_driver/DriverNodelet manager --no-bond"
          output="screen" required="$(arg required)">
      <rosparam file="$(arg driver_config)" command="load"/>
      <param name="config_file" value="$(arg driver_config)"/>
      <rosparam file="$(arg simulator_config)" command="load" ns="simulator"/>
      <param name="simulator/config_file" value="$(arg simulator_config)"/>
      <rosparam file="$(arg simulator_plant)" command="load" ns="simulator/plant"/>
      <param name="simulator/plant/nominal_plant/config_file" value="$(arg simulator_plant)"/>
      <rosparam if="$(eval aux_config != '')" file="$(arg aux_config)" command="load"/>
      <param name="backend" value="$(arg backend)"/>
      <param name="pacing" value="$(arg pacing)"/>
      <param name="lockstep_max_speed" value="$(arg lockstep_max_speed)" type="double"/>
      <!-- the seed stays the file's unless the launch argument names one -->
      <param if="$(eval seed != '')" name="simulator/seed" value="$(arg seed)" type="int"/>
      <param if="$(eval lockstep_idle != '')" name="lockstep_idle" value="$(arg lockstep_idle)" type="str"/>
      <rosparam param="config_overrides" subst_value="true">
        {backend: "$(dirname)/driver.launch arg backend", pacing: "$(dirname)/driver.launch arg pacing",
         lockstep_max_speed: "$(dirname)/driver.launch arg lockstep_max_speed"}
      </rosparam>
      <rosparam if="$(eval seed != '')" param="config_overrides" subst_value="true">
        {simulator: {seed: "$(dirname)/driver.launch arg seed"}}
      </rosparam>
      <rosparam if="$(eval lockstep_idle != '')" param="config_overrides" subst_value="true">
        {lockstep_idle: "$(dirname)/driver.launch arg lockstep_idle"}
      </rosparam>
      <param name="open_loop/enabled" value="$(arg open_loop)" type="bool"/>
      <param name="fault_injection/enabled" value="$(arg fault_injection)" type="bool"/>
      <param name="controller_loss/action" value="$(arg controller_loss)" type="str"/>
      <param name="controller_loss/shutdown_after" value="$(arg controller_loss_shutdown_after)" type="double"/>
      <param name="master_loss/shutdown_after" value="$(arg master_loss_shutdown_after)" type="double"/>
    </node>
    <!-- a separate process: it outlives a killed manager and then writes the rest voltage itself -->
    <node if="$(arg guard)" pkg="xystage_driver" type="comedi_guard" name="guard" output="screen">
      <param name="timeout" value="$(arg guard_timeout)" type="double"/>
    </node>
  </group>
</launch>
