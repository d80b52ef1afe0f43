# Everything Sec. IV.A checks for one design point.
xystage_msgs/DesignParameters design
float64[6] output_stiffness   # end-effector condensed stiffness diagonal: x y z (N/m), theta_x theta_y theta_z (N*m/rad)
float64[4] input_output_compliance  # Eq. (35), row-major 2x2: end-effector [x y] per PZT force [F1 F2], m/N
float64[] natural_frequencies # Hz, lowest first
float64 translational_frequency     # Hz, lowest x/y mode
float64 rotational_frequency        # Hz, lowest rotational mode
float64 max_stress            # Pa, Eq. (33) including the stress concentration factor
float64 nominal_stress        # Pa, Eq. (33) without stress concentration
float64 workspace             # m, Eq. (34): stroke of one axis with the PZT's stiffness and stroke
float64 max_driving_force     # N, force the PZT needs for the full workspace
xystage_msgs/DesignConstraint[] constraints
bool feasible                 # all constraints satisfied
