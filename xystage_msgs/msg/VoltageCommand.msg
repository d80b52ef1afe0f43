# Open-loop voltage command for the amplifier inputs, followed by the loop while no controller is
# attached or the controller mode is OFF (identification experiments such as the paper's square wave).
std_msgs/Header header
float64[2] voltage            # V, X and Y amplifier input voltage (clamped to the configured 0..10 V)
