<!-- Adds the controller nodelet <ns>/controller (feedforward + PID, Trajectory action <ns>/trajectory) to the
     running driver's nodelet manager: the controller's law is called by the driver's 20 kHz loop. -->
<launch>
  <arg name="ns" default="xystage" doc="namespace of this stage" />
  <arg name="manager" default="/$(arg ns)/manager" doc="nodelet manager that runs the driver nodelet" />
  <arg name="loop" default="/$(arg ns)/driver" doc="name of the driver's sample loop in xystage_driver::LoopRegistry" />
  <arg name="config_dir" default="$(find xystage_bringup)/config" doc="folder of the YAML parameter files" />
  <arg name="config" default="$(arg config_dir)/controller.yaml" doc="gains, gain design and goal validation" />
  <arg name="plant" default="$(arg config_dir)/plant.yaml" doc="nominal identified plants (Eqs. 37-38, SI)" />
  <arg name="stage" default="$(arg config_dir)/stage.yaml" doc="travel and voltage limits" />
  <arg name="required" default="true" doc="false only in tests that must observe the stack losing its controller's loader" />
  <arg name="home" default="" doc="true: after attaching, go smoothly to home/position of the config; false: stay where the loop starts (on the 0 V rails); '' = home/at_start of the config (true as shipped)" />
  <arg name="hysteresis_file" default="" doc="absolute path of a hysteresis.yaml (xystage_identify_hysteresis) whose inverse the feedforward applies; '' = what controller.yaml says (off by default)" />

  <group ns="$(arg ns)">
    <rosparam command="load" file="$(arg plant)" />
    <param name="nominal_plant/config_file" value="$(arg plant)" />
    <rosparam command="load" file="$(arg stage)" />
    <param name="stage/config_file" value="$(arg stage)" />
    <!-- no bond, for the reason given in driver.launch -->
    <node pkg="nodelet" type="nodelet" name="controller"
          args="load xystage_control/ControllerNodelet $(arg manager) --no-bond" output="screen" required="$(arg required)">
      <rosparam command="load" file="$(arg config)" />
      <param name="config_file" value="$(arg config)" />
      <param name="loop" value="$(arg loop)" />
      <param if="$(eval home != '')" name="home/at_start" value="$(arg home)" />
      <param if="$(eval home != '')" name="config_overrides/home/at_start" value="$(dirname)/controller.launch arg home" />
      <rosparam param="config_overrides" subst_value="true">{loop: "$(dirname)/controller.launch arg loop"}</rosparam>
      <param if="$(eval hysteresis_file != '')" name="feedforward/hysteresis_file" value="$(arg hysteresis_file)" />
      <param if="$(eval hysteresis_file != '')" name="config_overrides/feedforward/hysteresis_file"
             value="$(dirname)/controller.launch arg hysteresis_file" />
    </node>
  </group>
</launch>
