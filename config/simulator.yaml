# The plant simulator behind the driver's default backend (~simulator of /xystage/driver). SI units.
# The "true" plant is the shipped plant.yaml's nominal Eqs. (37)-(38) (driver.launch arg simulator_plant; not
# config_dir's plant.yaml, the controller's model, which identification replaces) perturbed by `mismatch`, followed by the
# non-ideal effects below. Every effect can be switched off; with all off the simulator is Eqs. (37)-(38).
seed: 1                           # same seed => bit-identical run (mismatch draw and sensor noise)
initial_voltage: [0.0, 0.0]       # V the stage has rested at before the start

mismatch:                         # true plant vs the nominal model the controller is given
  enabled: true
  dc_gain: 0.03                   # relative bound: DC gain changed by 1.5..3 % (random sign, seeded)
  pole_shift: 0.03                # relative bound on each pole (pair) magnitude
  zero_shift: 0.05                # relative bound on each zero (pair) magnitude

cross_coupling:                   # Gyx, Gxy at nominal_plant/cross_coupling_db (-50, -45 dB; Fig. 18)
  enabled: true

hysteresis:                       # rate-independent Prandtl-Ishlinskii operator on the amplifier voltage
  enabled: true
  loop_width: 0.12                # open-loop major-loop width / stroke over 0..10 V (piezo: 10-15 %)
  operators: 16                   # play operators

creep:                            # logarithmic drift after a step
  enabled: true
  per_decade: 0.02                # fraction of the step per decade of time
  tau_min: 0.01                   # s, shortest creep time constant
  tau_max: 100.0                  # s, longest
  reference_time: 0.1             # s after a step at which the identified DC gain holds exactly

noise:
  enabled: true
  position_rms: 1.0e-9            # m, capacitive sensor noise (white)

quantisation:                     # NI-6221 16-bit converters over 0..10 V
  enabled: true
  dac_bits: 16
  adc_bits: 16
  dac_range: [0.0, 10.0]          # V
  adc_range: [0.0, 10.0]          # V of sensor output

saturation:
  voltage: true                   # amplifier input clamped to stage/voltage_min..max
  travel: true                    # displacement clamped to stage/travel_min..max (41 um)
