# Trigger output lines the driver's loop writes, exact in sample index (a bitmask in SampleBlock.triggers and
# StageState.triggers). The same constants are used by the C++ core (xystage_driver/sample.h, trigger::).
# A board maps each line onto a digital output (driver ~comedi/triggers); the simulator records them.
uint32 NONE=0
uint32 GOAL_ACTIVE=1          # high while a trajectory goal plays
uint32 IN_POSITION=2          # high while the tracking error has stayed within the goal's tolerance (in_position_tolerance, for in_position_dwell) at a reference at rest
uint32 LINE_START=4           # high in the first sample of each RASTER line
uint32 FRAME_START=8          # high in the first sample of a RASTER frame
uint32 PIXEL_CLOCK=16         # rises in the first sample of each pixel, high for its first half (one rising edge per pixel)
uint32 lines
