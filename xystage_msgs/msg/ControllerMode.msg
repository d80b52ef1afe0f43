# The control law active on an axis. Used by StageState, SampleBlock and the Trajectory action.
uint8 OFF=0                   # no control law: the loop holds the last voltage or follows open-loop commands
uint8 FEEDBACK=1              # PID feedback only (Eq. 44 without u_ff)
uint8 FEEDFORWARD_FEEDBACK=2  # inversion-based feedforward (Eqs. 39-42) plus PID (Eq. 44)
uint8 FEEDFORWARD=3           # feedforward only (open loop through the inverse model)
uint8 mode
