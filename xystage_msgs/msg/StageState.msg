# Decimated state of the XY stage (published at >= 100 Hz) for rviz, rqt_plot and humans.
# Index 0 of every 2-element array is the X axis, index 1 the Y axis. SI units throughout.
std_msgs/Header header        # stamp: loop time of the sample (sim time under lockstep pacing); frame_id: stage base frame
uint64 sample_index           # loop index of the sample this state was taken from
float64 sample_period         # s, nominal loop period (5e-5 for the paper's 20 kHz loop)
float64[2] reference          # m, desired end-effector position
float64[2] position           # m, measured end-effector position (capacitive sensors)
float64[2] error              # m, reference - position
float64[2] command            # V, total voltage written to the amplifier input (0..10 V)
float64[2] feedforward        # V, feedforward part of command
uint8[2] mode                 # ControllerMode constant per axis
bool[2] saturated             # command at the controller's output limit or clamped to the voltage range in this sample
uint32 fault_flags            # FaultFlags bitmask; SAFE_STATE set while the output is held safe
uint64 missed_deadlines       # since the loop started
uint64 lost_samples           # samples that could not be handed to the publisher (real-time pacing) since start
uint64 skipped_samples        # loop indices skipped to stay on the wall-clock grid after late cycles, since start
string active_goal            # id of the trajectory goal being executed, empty when idle
string[] aux_names            # auxiliary analog inputs, in the order of aux
float64[] aux                 # latest value of each auxiliary input, in its unit (SampleBlock.aux_units)
uint32 triggers               # Triggers bitmask written in this sample
