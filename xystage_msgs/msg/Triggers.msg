# Trigger output lines the driver's loop writes, exact in sample index (a bitmask in SampleBlock.triggers and
# StageState.triggers). The same constants are used by the C++ core (xystage_driver/sample.h, trigger::).
# A board maps each line onto a digital output (driver ~comedi/triggers); the simulator records them.
uint32 NONE=0
uint32 GOAL_ACTIVE=1          # high while a trajectory goal plays
uint32 IN_POSITION=2          # high while the tracking error is within the goal's tolerance after a move
uint32 LINE_START=4           # high in the first sample of each RASTER line
uint32 FRAME_START=8          # high in the first sample of a RASTER frame
uint32 PIXEL_CLOCK=16         # toggles once per pixel (one edge per pixel)
uint32 lines
