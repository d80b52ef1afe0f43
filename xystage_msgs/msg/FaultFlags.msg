# Bit flags describing why the loop is (or was) in its safe state. A bitmask in StageState.fault_flags
# and SampleBlock.flags. The same constants are used by the C++ core (xystage_driver/sample.h).
uint32 NONE=0
uint32 SENSOR_NAN=1            # a position reading was NaN or infinite
uint32 SENSOR_RANGE=2          # a position reading was outside the sensor's measuring range
uint32 SENSOR_STUCK=4          # a position reading did not change for too long while the command did
uint32 CONTROLLER_STALLED=8    # the attached control law returned a non-finite output or overran
uint32 COMMAND_NAN=16          # a commanded voltage was not finite (replaced by the last safe value)
uint32 DEVICE_ERROR=32         # the device reported a read or write error
uint32 OSCILLATION=64          # the command reversed by a large swing too often (an unstable loop's chatter)
uint32 MASTER_LOST=128         # the ROS master stopped answering or no longer knows the driver's node (restarted);
                              # latched by the driver (~master_loss), which shuts the stack down unless it returns
uint32 SATURATED_X=256         # X command at the controller's output limit, or clamped by the driver to the voltage
                              # range, this sample (not a fault; also while holding at 0 V)
uint32 SATURATED_Y=512         # Y command likewise (not a fault)
uint32 SLEW_LIMITED=1024       # a command was slew-rate limited this sample (not a fault)
uint32 DEADLINE_MISSED=2048    # this sample's deadline was missed (real-time pacing only; not a fault)
uint32 CONTROLLER_LOST=4096    # StageState only: the control law that was attached went away (controller unloaded);
                              # the driver holds or ramps to rest (driver ~controller_loss; not a fault)
uint32 SAMPLES_SKIPPED=8192    # the first sample after the loop index jumped to the wall-clock grid (real-time pacing,
                              # driver ~realtime/on_missed_deadline: skip): SampleBlock.skipped_before slots were not
                              # run; an intended gap, not a loss (not a fault)
uint32 ESTOP=16384             # the e-stop input is asserted (driver ~estop); latched; reset refused while asserted
uint32 SCAN_BACKLOG=32768      # hardware-timed sampling: this sample came from a backlog of board scans after a late
                              # cycle (not a fault; SampleBlock.skipped_before counts scans not run)
uint32 SAFE_STATE=65536        # output held in the safe state until a reset is requested
uint32 ACQUISITION_OVERRUN=131072  # hardware-timed sampling: the board's acquisition buffer overflowed (scans lost)
uint32 flags
