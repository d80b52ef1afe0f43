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

detector:                         # a specimen under the stage's true position and a detector looking at it; the driver's
  enabled: false                  #   aux_inputs with source 'detector' read it (config/detector_grating.yaml turns it on)
  gain: 1.0                       # V per unit of the specimen's field (dark (1-contrast)/2 .. bright (1+contrast)/2)
  offset: 0.0                     # V added to the output
  noise_rms: 1.0e-3               # V, white Gaussian noise (seeded with seed: lockstep runs repeat)
  bandwidth: 2.0e+3               # Hz, first-order low-pass, exact at the sample period (0 = unlimited)
  output_range: [-10.0, 10.0]     # V the output is clamped to
  specimen:
    kind: grating                 # grating | checkerboard | emitters | image (only the chosen kind's section is read)
    origin: [0.0, 0.0]            # m, the pattern's origin in stage coordinates
    contrast: 0.8                 # Michelson contrast between the bright and the dark level
    grating:
      pitch: 1.0e-6               # m, period across the lines
      duty: 0.5                   # bright fraction of a period
      angle: 0.0                  # rad, grating vector from the x axis (0: lines parallel to y, the field varies along x)
    checkerboard:
      square: 2.0e-6              # m, side of one square (the square at the origin is bright)
      angle: 0.0                  # rad
    emitters:
      positions: [1.0e-5, 1.0e-5, 2.0e-5, 1.5e-5]  # m, x0, y0, x1, y1, ... (at most 64 emitters), from the origin
      sigma: 2.0e-7               # m, Gaussian spot standard deviation (FWHM 2.355 sigma); peak = contrast
    image:                        # a grey-scale PNG (8 or 16 bit), upright (row 0 at the highest y), its bottom-left
      file: ""                    #   corner at origin; grey 0..1 -> dark..bright; outside it dark. Absolute path
      pixel_size: 1.0e-7          # m, side of one pixel on the specimen
