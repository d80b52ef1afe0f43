<library path="lib/libxystage_driver_nodelet">
  <class name="xystage_driver/DriverNodelet" type="xystage_driver::DriverNodelet" base_class_type="nodelet::Nodelet">
    <description>Owns the XY stage's device (simulator or comedi DAQ) and its 20 kHz sample loop; publishes
      state, full-rate samples, joint states, /clock (lockstep) and diagnostics.</description>
  </class>
</library>
