# Controller nodelet /xystage/controller (xystage_control/ControllerNodelet), loaded into its private namespace
# by launch/controller.launch. SI units. The nominal plants come from config/plant.yaml and the travel and
# voltage limits from config/stage.yaml (both under /xystage).

# Default gains are DERIVED from the nominal plant (xystage_control/README.md, "Gain derivation"): a PI whose
# sampled open loop crosses 0 dB at crossover_frequency, with its zero placed as high as phase_margin allows.
# With Eqs. (37)-(38) this gives kp 1.239e7 V/m, ki 3.012e9 V/(m s) on X and kp 9.14e5 V/m, ki 3.871e8 V/(m s)
# on Y; gain margins 39.8 dB (X) and 27.3 dB (Y).
gain_design:
  crossover_frequency: 100.0   # Hz, about a third of the 340 Hz unloaded resonance (Table V)
  phase_margin: 65.0           # deg

# Per axis. kp / ki given here replace the derived ones (the log says which are in use). Live changes:
# rosrun xystage_bringup stage_client gains set x_kp=1.0e7 (or: rosrun dynamic_reconfigure dynparam set
# /xystage/controller x_kp 1.0e7); docs/tuning.md. Debian 12 has no rqt.
x:
  kd: 0.0                          # V s/m, on the measurement (no set-point kick); 0: the PI already has 65 deg
  derivative_filter_time: 0.0      # s, first-order filter of the derivative term
  anti_windup: conditional_integration   # or back_calculation (then tracking_time, s; 0 = Ti = kp/ki)
  tracking_time: 0.0               # s
  notch1: {frequency: 0.0, width: 50.0, depth: 0.0}   # Hz, Hz, gain at the centre; frequency 0 = off
  notch2: {frequency: 0.0, width: 50.0, depth: 0.0}
y:
  kd: 0.0
  derivative_filter_time: 0.0
  anti_windup: conditional_integration
  tracking_time: 0.0
  notch1: {frequency: 0.0, width: 50.0, depth: 0.0}
  notch2: {frequency: 0.0, width: 50.0, depth: 0.0}

# Goal validation and defaults of the Trajectory action (xystage_control/README.md, "Validation rules").
trajectory:
  voltage_headroom: 0.0          # V kept free at both ends of 0-10 V when checking the inverse-model voltage
  max_frequency: 200.0           # Hz, fundamental of SINE / TRIANGLE / CIRCLE
  max_harmonic_frequency: 2000.0 # Hz, highest harmonic the feedforward inverts
  max_duration: 60.0             # s, approach + trajectory (the move is sampled in memory: 32 B per sample)
  default_step_duration: 0.2     # s, STEP hold when duration = 0
  default_cycles: 5              # measured periods when cycles = 0 (added to the settling cycles)
  default_settling_cycles: 2     # periods excluded from the metrics when settling_cycles = 0 ...
  min_settling_time: 1.0         # s ... and at least this long (13 x the 79 ms slowest pole of Gxx)
  default_harmonics: 5           # TRIANGLE: odd harmonics 1, 3, 5, 7, 9 in the feedforward (Eq. 42)
  approach_speed: 1.0e-4         # m/s, mean speed of the smooth (quintic) approach to the first point
  min_approach_time: 0.05        # s
  step_pre_hold: 0.01            # s, STEP: hold before the step so that it starts from rest
  path_preview: 0.01             # s, PATH/RASTER: rest at the first point before the path (the inverse anticipates)
  path_postview: 0.01            # s, PATH/RASTER: rest at the last point after it (the inverse's tail)
  path_max_speed: 5.0e-3         # m/s per axis, PATH/RASTER
  path_max_acceleration: 50.0    # m/s^2 per axis, PATH/RASTER
  raster_turnaround: 0.1         # RASTER: default fraction of a trace spent in each rounded turnaround (<= 0.1)
  max_command_step: 1.0          # V, IDENTIFY: largest excitation change per sample; the driver's safety/slew_rate
                                 # (2e4 V/s) x Ts would slew-limit more, so such an excitation is refused (0 = off)
  max_following_error: 5.0e-6    # m: |reference - position| beyond this on a moving axis at two action feedbacks in a
                                 # row aborts the goal with FAULT (saturated amplifier, blocked actuator); 0 = off

# Hysteresis compensation (xystage_control/README.md, "Hysteresis compensation"): the Prandtl-Ishlinskii inverse in
# front of the plant, applied to the trajectories' feedforward, approach included (FEEDFORWARD and FF+FB; not IDENTIFY).
feedforward:
  hysteresis_file: ''            # absolute path of a hysteresis.yaml (xystage_identify_hysteresis); '' = off
  hysteresis_path: feedforward   # feedforward: the PID's output added after the inverse; whole_command: feedforward +
                                 # the PID's output through the inverse (FF+FB triangles 0.5-5 Hz track better, the
                                 # 10 Hz sine on X ~1 nm worse: docs/benchmarks.md "Compensation over rates and modes")

# Home: once attached, the controller takes the stage smoothly (a STEP of both axes in FEEDBACK, the default
# approach) from where the loop starts (0 V on both axes: their rails, where an axis is not regulated) to this
# position. It must be reachable without a rail: strictly inside DC gain x 0 .. 10 V (~37.1 um X, ~36.6 um Y).
# at_start false (launch arg home:=false) leaves the stage where the loop starts.
home:
  position: [18.0e-6, 18.0e-6]   # m, x y
  at_start: true

feedback_period: 0.1             # s (wall clock), action feedback rate
loop_timeout: 10.0               # s to wait for the driver's loop before reporting that it is missing

# Iterative learning control of repeated goals (Trajectory goal learning_passes > 0; xystage_control/README.md,
# "Learning"): c_{j+1} = Q (c_j + learning_gain / P_hat e_j), applied off-line between passes. A goal may set its
# own learning_gain; the rest are these.
learning:
  learning_gain: 0.5             # alpha in (0, 1]: fraction of the model-inverse step taken per pass
  q_bandwidth: 1000.0            # Hz, Q-filter: full weight below, rolled off to 0 at 1.25 x this
  model_uncertainty: 0.3         # relative plant error |Delta| the filter must tolerate (else the goal is refused)
  max_passes: 20                 # passes at most per goal
  stop_improvement: 0.02         # a pass improving the RMS error by less than this fraction has stopped falling ...
  patience: 2                    # ... and this many such passes in a row end the run
  rollback_growth: 0.05          # a pass whose RMS error exceeds the best by this fraction is rolled back
  max_correction: 3.0            # V, largest |correction| per sample
  pass_pause: 1.0                # s of loop time from a pass's last sample to the next pass's first: lockstep waits
                                 # there for the update (repeatable); realtime starts late if the update takes longer
  directory: ""                  # where corrections are saved (<key>.yaml + <key>.bin); "" = $ROS_HOME/xystage/learned
                                 # (~/.ros/xystage/learned without ROS_HOME)
