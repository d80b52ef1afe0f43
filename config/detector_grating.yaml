# The simulator's detector on, reading a 1 um line grating, wired to one auxiliary input named "detector".
# Loaded into the driver's namespace after driver.yaml and simulator.yaml:
#   roslaunch xystage_bringup stage.launch aux_config:=$(rospack find xystage_bringup)/config/detector_grating.yaml
# On hardware, list the board's inputs under aux_inputs the same way (source is then ignored).
aux_inputs:
  - {name: detector, channel: 2, range: 0, scale: 1.0, offset: 0.0, unit: V, source: detector}
simulator:
  detector:
    enabled: true
    specimen:
      origin: [2.5e-7, 0.0]       # m: the lines 0.25 um off the whole micrometres (home, 18 um, mid-gap)
