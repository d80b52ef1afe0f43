# The paper's experiments (Lai, Gu & Zhu 2012, Sec. V-VI): the ONE table that experiment_suite (Python,
# behind `bash src/scripts/run.sh`), control_bench and the tests (C++: xystage_control/testing/paper_experiments.h)
# read. Not a rosparam file: nothing loads it into the parameter server. SI units (m, s, Hz, m/s).
#
# One entry per experiment, in the order the suite runs them:
#   label       name of the experiment, [a-z0-9_]; every goal the suite sends carries it in
#               TrajectoryGoal.label ("<label>", "<label>/forward_3" for a repeatability pass,
#               "<label>/fallback_2" for a replacement), and the report finds the experiment by it
#   reproduces  the paper's figure or table, in words
#   report      what stage_report takes from it:
#                 setup           nothing (only the every-goal table): brings the stage somewhere first
#                 resolution      Fig. 20: level means and increments of a small staircase
#                 step            Fig. 21: step figures (time constant, rise, overshoot, settling)
#                 repeatability   Fig. 23 / Table V: one reading per level visit, over every pass
#                 sine            Table VI: MTE / RMSTE of the moving axis
#                 triangle        Eq. 42: tracking only (every-goal table, plot)
#                 circle          Figs. 26-27: tracking and contour error against speed
#                 cross_coupling  Table V: held axis range over moving axis range, 1 ms readings
#                 hysteresis      open-loop (ff) loop width of position against reference, % of the
#                                 range (metrics.loop_width); opt-in: experiment_suite --hysteresis
#   goal        every TrajectoryGoal field that is not 0 (xystage_msgs/action/Trajectory.action): type
#               (step|staircase|sine|triangle|circle), axes (x|y|xy), mode (fb|ff+fb|ff), target [x, y],
#               step_height, step_count, step_dwell, duration, offset [x, y], amplitude, frequency, speed,
#               direction, cycles, settling_cycles, harmonics, approach_time; learning: learning_passes,
#               learning_mode (zero|continue|play), save_learned (true|false), learning_gain
#               A goal with learning_passes > 0 (or learning_mode play) is an ILC row: the server plays it up to
#               learning_passes times, learning between passes; the result's metrics are the last pass's, and
#               pass_*_error the error per pass. ILC rows take minutes: experiment_suite runs them only with
#               --learning (also) or --learning-only (run.sh passes its arguments on); control_bench skips them.
#   fallbacks   (optional) goal fields that replace the goal's, tried in order when the server rejects the
#               goal as INVALID_GOAL (a path the 0-10 V amplifier cannot drive): the nearest feasible experiment
#   round_trips (repeatability only) forward passes (this goal) each followed by a backward pass from the last
#               level with step_height negated; experiment_suite --round-trips overrides it
experiments:
  # An axis left at 0 m sits against the 0 V end of its range: both axes to the middle of the travel first.
  - label: setup_centre
    reproduces: "set-up: both axes to the centre of the 41 um travel"
    report: setup
    goal: {type: step, axes: xy, mode: fb, target: [20.5e-6, 20.5e-6], duration: 0.5}

  # 3 nm = three times the 1 nm RMS sensor noise: resolved on the level means. 0.1 s levels: the report and
  # control_bench read the settled last half of each (1000 samples).
  - label: fig20_staircase_3nm
    reproduces: "Fig. 20 resolution: 3 nm staircase on X, feedback only"
    report: resolution
    goal: {type: staircase, axes: x, mode: fb, target: [20.5e-6, 20.5e-6], step_height: 3.0e-9, step_count: 10,
           step_dwell: 0.1}

  # The step's figures assume it starts from rest: 0.3 s at 10 um lets the approach's transient and creep settle.
  - label: fig21_step_hold
    reproduces: "Fig. 21 set-up: hold X at 10 um"
    report: setup
    goal: {type: step, axes: x, mode: fb, target: [10.0e-6, 20.5e-6], duration: 0.3}

  - label: fig21_step_5um
    reproduces: "Fig. 21: 5 um step on X, 10 -> 15 um"
    report: step
    goal: {type: step, axes: x, mode: fb, target: [15.0e-6, 20.5e-6], duration: 0.2}

  # 15 positions 2 um apart (5 .. 33 um), back and forth; the paper makes 20 round trips.
  - label: fig23_repeatability
    reproduces: "Fig. 23 repeatability: 15 positions along X, 2 um apart"
    report: repeatability
    goal: {type: staircase, axes: x, mode: fb, target: [5.0e-6, 20.5e-6], step_height: 2.0e-6, step_count: 14,
           step_dwell: 0.1}
    round_trips: 20

  # Table VI and Figs. 24-25: 5 um peak-to-peak around the travel centre. Every periodic experiment settles at
  # least 2 periods and 1 s (creep and the integrator), then measures 5 periods (cycles = settling + 5).
  - label: table6_sine_1hz_fb
    reproduces: "Table VI: 1 Hz sine, FB"
    report: sine
    goal: {type: sine, axes: x, mode: fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 1.0,
           cycles: 7, settling_cycles: 2}
  - label: table6_sine_1hz_ffb
    reproduces: "Table VI: 1 Hz sine, FF+FB"
    report: sine
    goal: {type: sine, axes: x, mode: ff+fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 1.0,
           cycles: 7, settling_cycles: 2}
  - label: table6_sine_10hz_fb
    reproduces: "Table VI: 10 Hz sine, FB"
    report: sine
    goal: {type: sine, axes: x, mode: fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 10.0,
           cycles: 15, settling_cycles: 10}
  - label: table6_sine_10hz_ffb
    reproduces: "Table VI: 10 Hz sine, FF+FB"
    report: sine
    goal: {type: sine, axes: x, mode: ff+fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 10.0,
           cycles: 15, settling_cycles: 10}

  # Eqs. 41-42: the triangle's feedforward from its first 9 odd harmonics.
  - label: eq42_triangle_5hz_fb
    reproduces: "Eq. 42: 5 um p-p 5 Hz triangle, FB"
    report: triangle
    goal: {type: triangle, axes: x, mode: fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 5.0,
           cycles: 10, settling_cycles: 5, harmonics: 9}
  - label: eq42_triangle_5hz_ffb
    reproduces: "Eq. 42: 5 um p-p 5 Hz triangle, FF+FB"
    report: triangle
    goal: {type: triangle, axes: x, mode: ff+fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 5.0,
           cycles: 10, settling_cycles: 5, harmonics: 9}

  # Figs. 26-27: 10 um circles at 1, 2, 4 and 8 Hz, centred where G(0) gives 5 V on each axis (18.6, 18.3 um):
  # the most room for the sine voltages, which is what limits a fast circle. Eq. (37)'s pole near 2 Hz makes
  # the 4 and 8 Hz circles need more than 0-10 V at 10 um; then the same frequency runs with the largest
  # radius the server accepts.
  - label: fig26_circle_62um_s
    reproduces: "Figs. 26-27: 10 um circle at 62.8 um/s"
    report: circle
    goal: {type: circle, axes: xy, mode: ff+fb, offset: [18.6e-6, 18.3e-6], amplitude: 10.0e-6, speed: 62.8e-6,
           cycles: 7, settling_cycles: 2}
  - label: fig26_circle_126um_s
    reproduces: "Figs. 26-27: 10 um circle at 125.6 um/s"
    report: circle
    goal: {type: circle, axes: xy, mode: ff+fb, offset: [18.6e-6, 18.3e-6], amplitude: 10.0e-6, speed: 125.6e-6,
           cycles: 7, settling_cycles: 2}
  - label: fig26_circle_251um_s
    reproduces: "Figs. 26-27: 10 um circle at 251.2 um/s"
    report: circle
    goal: {type: circle, axes: xy, mode: ff+fb, offset: [18.6e-6, 18.3e-6], amplitude: 10.0e-6, speed: 251.2e-6,
           cycles: 9, settling_cycles: 4}
    fallbacks:
      - {amplitude: 7.5e-6, speed: 0.0, frequency: 4.0}
      - {amplitude: 5.0e-6, speed: 0.0, frequency: 4.0}
      - {amplitude: 4.0e-6, speed: 0.0, frequency: 4.0}
      - {amplitude: 3.0e-6, speed: 0.0, frequency: 4.0}
      - {amplitude: 2.0e-6, speed: 0.0, frequency: 4.0}
  - label: fig26_circle_502um_s
    reproduces: "Figs. 26-27: 10 um circle at 502.4 um/s"
    report: circle
    goal: {type: circle, axes: xy, mode: ff+fb, offset: [18.6e-6, 18.3e-6], amplitude: 10.0e-6, speed: 502.4e-6,
           cycles: 13, settling_cycles: 8}
    fallbacks:
      - {amplitude: 7.5e-6, speed: 0.0, frequency: 8.0}
      - {amplitude: 5.0e-6, speed: 0.0, frequency: 8.0}
      - {amplitude: 4.0e-6, speed: 0.0, frequency: 8.0}
      - {amplitude: 3.0e-6, speed: 0.0, frequency: 8.0}
      - {amplitude: 2.0e-6, speed: 0.0, frequency: 8.0}

  # ILC rows (opt-in, see the header): the FF+FB goals above learned over passes, from a zero
  # correction, not saved (a suite run must not leave learned files behind). Each pass is the whole goal (its
  # settling periods too); the report reads the per-pass errors (pass_*_error) and recomputes the last pass from
  # the bag. Simulated time: 15 x 1.5 + 10 x 7 + 15 x 2 + 12 x 7 + 12 x 3.5 s = 249 s.
  - label: ilc_sine_10hz_ffb
    reproduces: "Table VI: 10 Hz sine, FF+FB with ILC"
    report: sine
    goal: {type: sine, axes: x, mode: ff+fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 10.0,
           cycles: 15, settling_cycles: 10, learning_passes: 15, learning_mode: zero, save_learned: false}
  - label: ilc_sine_1hz_ffb
    reproduces: "Table VI: 1 Hz sine, FF+FB with ILC"
    report: sine
    goal: {type: sine, axes: x, mode: ff+fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 1.0,
           cycles: 7, settling_cycles: 2, learning_passes: 10, learning_mode: zero, save_learned: false}
  - label: ilc_triangle_5hz_ffb
    reproduces: "Eq. 42: 5 um p-p 5 Hz triangle, FF+FB with ILC"
    report: triangle
    goal: {type: triangle, axes: x, mode: ff+fb, offset: [20.5e-6, 20.5e-6], amplitude: 2.5e-6, frequency: 5.0,
           cycles: 10, settling_cycles: 5, harmonics: 9, learning_passes: 15, learning_mode: zero,
           save_learned: false}
  - label: ilc_circle_62um_s
    reproduces: "Figs. 26-27: 10 um circle at 62.8 um/s (1 Hz), FF+FB with ILC"
    report: circle
    goal: {type: circle, axes: xy, mode: ff+fb, offset: [18.6e-6, 18.3e-6], amplitude: 10.0e-6, speed: 62.8e-6,
           cycles: 7, settling_cycles: 2, learning_passes: 12, learning_mode: zero, save_learned: false}
  - label: ilc_circle_126um_s
    reproduces: "Figs. 26-27: 10 um circle at 125.6 um/s (2 Hz), FF+FB with ILC"
    report: circle
    goal: {type: circle, axes: xy, mode: ff+fb, offset: [18.6e-6, 18.3e-6], amplitude: 10.0e-6, speed: 125.6e-6,
           cycles: 7, settling_cycles: 2, learning_passes: 12, learning_mode: zero, save_learned: false}

  # Open-loop hysteresis (opt-in: --hysteresis): a slow feedforward-only triangle over most of
  # the range (about 1-9 V), the loop width of position against reference. The issue's measurement is 0.01 Hz
  # (100 s a period); 0.1 Hz keeps it to 20 s simulated (the hysteresis is rate-independent, creep is not: checked
  # through ROS, 15.10 % -> 0.175 % at 0.1 Hz and 14.98 % -> 0.115 % at 0.01 Hz, docs/benchmarks.md). Measured with whatever the controller runs:
  # feedforward/hysteresis_file '' (the default) is "before"; a stack started on a config_dir whose controller.yaml
  # names a hysteresis.yaml (identified at 0.1 Hz, README step 4) is "after".
  - label: hyst_open_loop_triangle
    reproduces: "open-loop quasi-static hysteresis, X triangle 0.1 Hz over 32 um, FF only"
    report: hysteresis
    goal: {type: triangle, axes: x, mode: ff, offset: [18.6e-6, 18.3e-6], amplitude: 16.0e-6, frequency: 0.1,
           cycles: 2, settling_cycles: 1, harmonics: 9}

  # Table V / Fig. 24(a): X over 30 um (5.5 .. 35.5 um) while Y holds in closed loop. Slow (0.25 Hz): a 30 um
  # triangle's harmonics must stay inside 0-10 V through Eq. (37)'s 2 Hz pole.
  - label: table5_cross_coupling
    reproduces: "Table V cross coupling: X triangle over 30 um, Y held"
    report: cross_coupling
    goal: {type: triangle, axes: x, mode: fb, offset: [20.5e-6, 20.5e-6], amplitude: 15.0e-6, frequency: 0.25,
           cycles: 2, settling_cycles: 1, harmonics: 9}
