# Limits of the physical stage (Table V, Sec. V), shared by the driver's safety layer and the controller's
# goal validation. SI units.
stage:
  frame_id: xystage_base          # tf frame of the stage base (REP 103: x forward, y left, z up)
  end_effector_frame: xystage_platform
  travel_min: [0.0, 0.0]          # m, X and Y
  travel_max: [4.1e-5, 4.1e-5]    # m, 41 um x 41 um travel (Table V)
  voltage_min: [0.0, 0.0]         # V, amplifier input range used by the paper (E-503 input, NI-6221 AO)
  voltage_max: [10.0, 10.0]       # V
