# A contiguous run of full-rate loop samples, published so that a rosbag holds every 50 us sample.
# Sample k of the block has loop index first_index + k and time header.stamp + k * sample_period.
# Consecutive blocks are contiguous: next.first_index == this.first_index + count + next.lost_before +
# next.skipped_before. lost_before counts samples dropped on the way (a loss); skipped_before counts grid slots
# the real-time loop did not run after a late cycle (intended: the index stays on the wall-clock grid; the
# block's first sample then carries FaultFlags.SAMPLES_SKIPPED).
std_msgs/Header header        # stamp: loop time of the first sample in the block
uint64 first_index            # loop index of the first sample
float64 sample_period         # s
uint32 count                  # number of samples in every array below
uint64 lost_before            # samples dropped between the previous block and this one (0 when lossless)
uint64 skipped_before         # loop indices skipped (not run) right before this block's first sample (0 in lockstep)
float64[] reference_x         # m
float64[] reference_y         # m
float64[] position_x          # m, measured
float64[] position_y          # m, measured
float64[] command_x           # V, written to the amplifier input
float64[] command_y           # V
float64[] feedforward_x       # V, feedforward part of command_x
float64[] feedforward_y       # V
uint8[] mode_x                # ControllerMode per sample
uint8[] mode_y                # ControllerMode per sample
uint32[] flags                # FaultFlags bitmask per sample
string[] aux_names            # auxiliary analog inputs (driver ~aux_inputs), in the order of aux
string[] aux_units            # unit of each auxiliary input
float64[] aux                 # aux[k * len(aux_names) + j]: input j at sample k, in its unit
uint32[] triggers             # Triggers bitmask written per sample
