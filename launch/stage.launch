<!-- The whole xystage stack: simulated (or comedi) driver and controller in one nodelet manager, the
     trajectory action server, model node, robot_state_publisher and rviz markers; optional rviz, recording and
     the live view web page. -->
<launch>
  <arg name="ns" default="xystage" doc="namespace of this stage (every node, topic, service and action is inside it)" />
  <arg name="pacing" default="realtime" doc="realtime (wall clock, for rviz and hardware) or lockstep (as fast as allowed, deterministic, publishes /clock; tests and batch runs)" />
  <arg name="backend" default="simulator" doc="simulator (the plant model of config/simulator.yaml) or comedi (NI-6221-class DAQ, config/driver.yaml ~comedi)" />
  <arg name="lockstep_max_speed" default="5.0" doc="lockstep only: at most this multiple of real time (0 = unbounded); bounds ROS and rosbag traffic" />
  <arg name="seed" default="" doc="simulator seed (the same seed repeats a lockstep run); '' = the seed in config_dir/simulator.yaml" />
  <arg name="simulator_plant" default="$(find xystage_bringup)/config/plant.yaml" doc="the simulated stage's plant before the mismatch of simulator.yaml: the shipped paper plant unless named (config_dir's plant.yaml is the controller's model, which identification replaces)"/>
  <arg name="lockstep_idle" default="" doc="lockstep only: pause (the loop stops while nothing asks for loop time, so the same seed and goals give the same samples) or run (the loop runs on between goals); '' = driver.yaml's (pause)" />
  <arg name="rviz" default="false" doc="start rviz with rviz/xystage.rviz" />
  <arg name="record" default="false" doc="record samples, state, tf and the action into a rosbag (launch/record.launch)" />
  <arg name="bag" default="$(env HOME)/xystage.bag" doc="bag file when record is true (absolute path)" />
  <arg name="model" default="true" doc="start the model node (compliance, modes, statics, design services)" />
  <arg name="viz" default="true" doc="start stage_viz (magnified path markers and error text for rviz)" />
  <arg name="magnification" default="1000.0" doc="stage_viz: path magnification about the stage centre (1000: 1 um drawn as 1 mm)" />
  <arg name="error_magnification" default="100.0" doc="stage_viz: extra magnification of the tracking error in the drawn actual path (1 = true scale)" />
  <arg name="trail" default="2.0" doc="stage_viz: s of path drawn in rviz (the last goal's path stays drawn until the next goal starts)" />
  <arg name="live_view" default="false" doc="serve the live view web page (scripts/live_view: plots, state, goal, gains, stop and reset; docs/security.md)" />
  <arg name="live_view_port" default="8090" doc="live view: TCP port of the page (0 = any free port, logged and set as ~url)" />
  <arg name="live_view_address" default="127.0.0.1" doc="live view: address the page is bound to (0.0.0.0 = every interface: anyone who reaches it can move the stage and change the gains)" />
  <arg name="tf_prefix" default="" doc="prefix of this stage's tf frames (set it when two stages share one tf tree)" />
  <arg name="open_loop" default="false" doc="true: the driver follows open-loop voltage_command messages (anyone on the network could then drive the piezo; docs/security.md)" />
  <arg name="fault_injection" default="false" doc="true: the driver advertises ~inject_fault (simulator only; tests)" />
  <arg name="controller_loss" default="hold" doc="hold or ramp (to rest) when the controller's law detaches while the stack runs" />
  <arg name="controller_loss_shutdown_after" default="5.0" doc="s after a controller loss until the driver shuts the stack down (0 = never)" />
  <arg name="guard" default="$(eval backend == 'comedi')" doc="comedi: start the guard process (rest voltage when the loop's heartbeat stops; xystage_driver README)" />
  <arg name="guard_timeout" default="0.1" doc="s of heartbeat silence after which the guard writes the rest voltage" />
  <arg name="master_loss_shutdown_after" default="3.0" doc="s (wall) after the ROS master is lost (killed, restarted) until the driver ends the stack with exit status 3; the loop holds meanwhile" />
  <arg name="config_dir" default="$(find xystage_bringup)/config" doc="folder of the YAML parameter files" />
  <arg name="aux_config" default="" doc="YAML with the driver's aux_inputs and the simulator's detector, loaded after the others (config/detector_grating.yaml: a detector over a 1 um grating); '' = none" />
  <arg name="home" default="" doc="true / false: the controller goes to home/position of controller.yaml after attaching, or stays where the loop starts (on the 0 V rails); '' = home/at_start of the config (true as shipped)" />
  <arg name="hysteresis_file" default="" doc="absolute path of a hysteresis.yaml (stage_identify --excitation triangle) whose inverse the feedforward applies; '' = what controller.yaml says (off by default)" />

  <!-- driver and controller share one process (the controller's law is called by the 20 kHz loop); under
       lockstep the driver owns /clock and every node runs on the loop's time -->
  <include file="$(find xystage_bringup)/launch/driver.launch">
    <arg name="ns" value="$(arg ns)" />
    <arg name="pacing" value="$(arg pacing)" />
    <arg name="backend" value="$(arg backend)" />
    <arg name="lockstep_max_speed" value="$(arg lockstep_max_speed)" />
    <arg name="seed" value="$(arg seed)" />
    <arg name="simulator_plant" value="$(arg simulator_plant)" />
    <arg name="lockstep_idle" value="$(arg lockstep_idle)" />
    <arg name="required" value="true" />
    <arg name="open_loop" value="$(arg open_loop)" />
    <arg name="fault_injection" value="$(arg fault_injection)" />
    <arg name="controller_loss" value="$(arg controller_loss)" />
    <arg name="controller_loss_shutdown_after" value="$(arg controller_loss_shutdown_after)" />
    <arg name="guard" value="$(arg guard)" />
    <arg name="guard_timeout" value="$(arg guard_timeout)" />
    <arg name="master_loss_shutdown_after" value="$(arg master_loss_shutdown_after)" />
    <arg name="config_dir" value="$(arg config_dir)" />
    <arg name="aux_config" value="$(arg aux_config)" />
  </include>
  <include file="$(find xystage_bringup)/launch/controller.launch">
    <arg name="ns" value="$(arg ns)" />
    <arg name="config_dir" value="$(arg config_dir)" />
    <arg name="hysteresis_file" value="$(arg hysteresis_file)" />
    <arg name="home" value="$(arg home)" />
  </include>
  <include if="$(arg model)" file="$(find xystage_bringup)/launch/model.launch">
    <arg name="ns" value="$(arg ns)" />
    <arg name="config_dir" value="$(arg config_dir)" />
  </include>

  <group ns="$(arg ns)">
    <param name="robot_description" textfile="$(find xystage_bringup)/urdf/xystage.urdf" />
    <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
      <param name="tf_prefix" value="$(arg tf_prefix)" />
      <param name="publish_frequency" value="50.0" />
    </node>
    <node if="$(arg viz)" pkg="xystage_bringup" type="stage_viz" name="viz">
      <param name="magnification" value="$(arg magnification)" />
      <param name="error_magnification" value="$(arg error_magnification)" />
      <param name="history" value="$(arg trail)" />
      <param if="$(eval tf_prefix != '')" name="frame_id" value="$(arg tf_prefix)/xystage_base" />
    </node>
    <node if="$(arg live_view)" pkg="xystage_bringup" type="live_view" name="live_view">
      <param name="port" value="$(arg live_view_port)" />
      <param name="address" value="$(arg live_view_address)" />
    </node>
  </group>

  <include if="$(arg record)" file="$(find xystage_bringup)/launch/record.launch">
    <arg name="ns" value="$(arg ns)" />
    <arg name="bag" value="$(arg bag)" />
  </include>
  <include if="$(arg rviz)" file="$(find xystage_bringup)/launch/rviz.launch">
    <arg name="ns" value="$(arg ns)" />
  </include>
</launch>
