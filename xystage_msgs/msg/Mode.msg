# One natural mode of the mechanism (Eqs. 31-32).
float64 frequency             # Hz
string dominant_motion        # end-effector's dominant motion: "x", "y", "z", "theta_x", "theta_y", "theta_z"
float64[6] end_effector_shape # mode shape of the end-effector, [x y z (m) theta_x theta_y theta_z (rad)],
                              # mass-normalised over the whole mechanism
