# Parameters of the driver nodelet /xystage/driver (private namespace). SI units. Loaded by
# launch/driver.launch; config/simulator.yaml goes under ~simulator, config/plant.yaml and config/stage.yaml
# into the parent namespace (nominal_plant, stage). Every key is required: a missing or malformed one
# stops the driver with a message naming it.
backend: simulator                # simulator | comedi (NI-6221-class DAQ, see ~comedi)
pacing: lockstep                  # realtime (wall clock, SCHED_FIFO when permitted) | lockstep (as fast as allowed, publishes /clock)
sample_period: 5.0e-5             # s, 20 kHz like the paper's xPC loop
lockstep_max_speed: 5.0           # multiple of real time the lockstep loop may run at (0 = unbounded); bounds ROS traffic
lockstep_idle: pause              # lockstep while nothing asks for loop time: pause (the loop and /clock stop, so a run
                                  #   is a function of seed, configuration and goals; docs/workflow.md) | run (runs on:
                                  #   a goal's start then depends on how long the client took). Realtime always runs.
                                  #   Asking for time: a move playing or waiting, a request to the loop (attach, reset),
                                  #   a new open-loop command, an injected fault, ~advance (std_msgs/Float64, s)
lockstep_idle_tail: 0             # samples the pausing loop runs after the last busy one (0: goals start where it paused)
ring_capacity: 65536              # samples buffered between the loop and the publishing thread
lockstep_start_on_subscriber: false  # lockstep: stay at sample 0 until ~/../samples has a subscriber (a recorder gets every sample)
lockstep_recorder:                # lockstep: back-pressure from the recorder (~/../recorder/written_end), so that a slow
  max_lead: 10.0                  #   recorder on a busy machine loses nothing: s of loop time the loop may run ahead of
  stall_timeout: 5.0              #   what it wrote (0 = do not follow); s (wall) without progress after which it runs on
initial_voltage: [0.0, 0.0]       # V, output until a command or a controller says otherwise

open_loop:
  enabled: false                  # follow ~/../voltage_command (V) while no law is attached; off: refused, warned, counted (docs/security.md)
fault_injection:
  enabled: false                  # advertise ~inject_fault (simulator only); on only in the test launch files that inject faults
controller_loss:                  # the control law detached while the driver runs (controller nodelet unloaded)
  action: hold                    # hold (the last command) | ramp (to stop/rest_voltage over stop/ramp_time)
  shutdown_after: 5.0             # s (wall clock) with no law attached again, then the driver shuts its manager (the stack) down; 0 = never
master_loss:                      # the ROS master killed, restarted (it then no longer lists this node) or unreachable
  check_period: 0.2               # s (wall) between checks: ros::master::check() and lookupNode of this node (URI compared)
  check_timeout: 1.0              # s (wall): a check unanswered this long counts as a lost master; >= check_period
  shutdown_after: 3.0             # s (wall) after the loss: MASTER_LOST holds the loop meanwhile; unless the master lists
                                  # this node again by then, outputs to rest and the manager exits with status 3

stop:                             # when the driver stops (node shutdown, Ctrl-C of roslaunch)
  ramp_time: 0.5                  # s: ramp both outputs from the last command to rest_voltage, controller detached; 0 = hold the last command
  rest_voltage: [0.0, 0.0]        # V the amplifier inputs are left at (0 V: the PZTs unloaded)

realtime:
  sched_fifo: true                # ask for SCHED_FIFO (a warning says so when refused)
  priority: 80                    # 1..99
  lock_memory: true               # mlockall (a warning says so when refused)
  cpu: -1                         # pin the loop thread to this CPU; -1 = no pinning
  spin_margin: 3.0e-5             # s: sleep until this long before each deadline, spin the rest
  on_missed_deadline: skip        # after a cycle that ended > 1 period late: skip (the index jumps to the wall-clock grid
                                  # slot of now; the reference advances with it; skipped slots counted and flagged
                                  # SAMPLES_SKIPPED) | contiguous (index + 1: loop time falls behind wall time)

safety:
  slew_rate: 2.0e+4               # V/s largest command change (1 V per sample); 0 = off
  position_margin: 2.0e-6         # m beyond the travel (stage/travel_min..max) at which a reading is a sensor fault
  stuck_samples: 400              # identical readings in a row (20 ms) ...
  stuck_command_change: 0.2       # ... while the command moved more than this (V) = stuck sensor
  controller_timeout: 0.0         # s a control law's update may take (real-time pacing); 0 = off
  oscillation_swing: 5.0          # V a command reversal must swing to count as large (0 = oscillation detector off)
  oscillation_reversals: 10       # large reversals on one axis ...
  oscillation_window: 0.05        # ... within this many s = OSCILLATION fault (1 kHz 0-10 V chatter: 5 ms)
  estop_action: hold              # the e-stop input asserted (ESTOP latched in that sample): hold (the last command)
                                  # | ramp (to stop/rest_voltage over stop/ramp_time, then hold there until reset_fault)

# Auxiliary analog inputs (a detector, a photodiode, a lock-in output) sampled in every cycle with the sensors,
# recorded at full rate in ~/../samples (SampleBlock.aux) and at state rate in ~/../state. At most 4 entries:
#   - {name: detector, channel: 2, range: 0, scale: 1.0, offset: 0.0, unit: V, source: detector}
# name (unique) and channel (board AI channel, not a sensor's) are required; range (comedi range index, default 0),
# scale (unit per V, default 1), offset (unit at 0 V, default 0) and unit (default V) are optional: value = scale *
# volts + offset. source is read by the simulator only: detector (its detector model, ~simulator/detector, which
# must then be enabled) or ground (0 V). config/detector_grating.yaml is an example.
aux_inputs: []

calibration:                      # position = sensor_gain * sensor_voltage + sensor_offset; dac = output_gain * command + output_offset
  x: {sensor_gain: 5.0e-6, sensor_offset: -5.0e-6, output_gain: 1.0, output_offset: 0.0}   # m/V, m, V/V, V
  y: {sensor_gain: 5.0e-6, sensor_offset: -5.0e-6, output_gain: 1.0, output_offset: 0.0}

publish:
  state_rate: 200.0               # Hz of loop time, xystage_msgs/StageState on ~/../state
  joint_state_rate: 100.0         # Hz of loop time, sensor_msgs/JointState (0 = off)
  samples_per_block: 200          # samples per xystage_msgs/SampleBlock (every sample is published)
  clock_period: 1.0e-2            # s of sim time between /clock messages (lockstep only); every sim-time node handles each one
  diagnostic_period: 1.0          # s (wall clock) between /diagnostics updates

comedi:                           # only read when backend is comedi
  device_file: /dev/comedi0
  ai_subdevice: -1                # -1 = first analog-input subdevice
  ao_subdevice: -1                # -1 = first analog-output subdevice
  ai_channels: [0, 1]             # E-509 sensor outputs of X and Y
  ao_channels: [0, 1]             # E-503 amplifier inputs of X and Y
  ai_range: -1                    # comedi range index; -1 = narrowest covering ai_span (the 6221: +-10 V)
  ao_range: -1                    # -1 = narrowest covering stage/voltage_min..max (the 6221: +-10 V)
  ai_span: [0.0, 10.0]            # V the sensor outputs span
  ai_aref: diff                   # ground | common | diff | other
  ao_aref: ground
  calibration: auto               # auto (softcal if the board is soft-calibrated, else hardcal) | softcal | hardcal | none
  calibration_file: ""            # softcal file; "" = comedilib's default path (written by comedi_soft_calibrate)
  timing: software                # software (each cycle samples when it reads) | hardware (the board's scan clock samples at sample_period and paces the loop)
  # trigger:: lines on DIO lines (written with the outputs, in the same list); -1 = not wired. E.g. {subdevice: -1,
  # goal_active: 0, in_position: 1, line_start: 2, frame_start: 3, pixel_clock: 4}
  triggers: {subdevice: -1, goal_active: -1, in_position: -1, line_start: -1, frame_start: -1, pixel_clock: -1}
  # e-stop input read every cycle: none | digital (DIO line `channel`, active_low: asserted at 0 V) | analog (AI
  # `channel` >= threshold V, or <= with active_low)
  estop: {source: none, subdevice: -1, channel: 0, active_low: true, threshold: 2.5}
  io: insn_list                   # insn_list (a cycle's reads in one comedi_do_insnlist, its writes in another) | per_channel (one call per channel)
