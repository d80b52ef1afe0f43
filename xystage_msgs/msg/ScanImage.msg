# An image formed from a scan goal (a RASTER or PATH Trajectory goal that asks for an image): one auxiliary input's
# full-rate samples averaged into pixels by the stage's measured position (BINNING_MEASURED: where the stage was) or
# by its reference (BINNING_REFERENCE: where it was told to be), trace and retrace apart. Published as it builds
# (after each line) and once complete. Row 0 of `image` is the lowest y; column 0 the lowest x. SI units.
std_msgs/Header header           # stamp: when it was published; frame_id: the stage's base frame
string goal_id                   # the Trajectory goal that made it
uint8 TRACE=0
uint8 RETRACE=1
uint8 part                       # TRACE (a PATH's only image) or RETRACE
uint8 BINNING_MEASURED=0
uint8 BINNING_REFERENCE=1
uint8 binning
string input_name                # the auxiliary input (driver ~aux_inputs)
string input_unit
float64[2] origin                # m, x and y of the corner of pixel (0, 0)
float64[2] pixel_size            # m, along x and y
bool complete                    # every sample of the scan is in
sensor_msgs/Image image          # 32FC1: mean per pixel in input_unit, NaN where no sample fell
sensor_msgs/Image counts         # 32SC1: samples per pixel
