<library path="lib/libxystage_controller_nodelet">
  <class name="xystage_control/ControllerNodelet" type="xystage_control::ControllerNodelet" base_class_type="nodelet::Nodelet">
    <description>Feedforward + PID control law for the XY stage's 20 kHz loop (attached in-process to the driver
      nodelet's LoopHost), the Trajectory action server /xystage/trajectory and dynamic_reconfigure gains.</description>
  </class>
</library>
