# Material, design point, design checks and optimiser of the stiffness-matrix model (xystage_model),
# Sec. III-IV of Lai, Gu & Zhu (2012). Loaded into the model node's private namespace (/xystage/model).
# SI units. Write every real number with a decimal point and a signed exponent (rosparam reads
# 1e-6 and 7.17e10 as strings; 1.0e-6 and 7.17e+10 are numbers).
material:                       # Aluminium 7075-T6 (Sec. V.A)
  youngs_modulus: 7.17e+10      # Pa
  poisson_ratio: 0.33           # 1; G = E / (2 (1 + nu)) = 26.95 GPa
  density: 2810.0               # kg/m^3
  yield_strength: 5.03e+8       # Pa; / safety factor 2.5 = the paper's 200 MPa allowable stress
design:                         # the paper's optimum (Sec. IV.A)
  hinge_length: 0.012           # m, l
  hinge_width: 0.020            # m, b (= plate thickness of the monolithic stage)
  hinge_thickness: 0.0008       # m, t
shear_terms: true               # include the l/(G b t) terms of Eq. (19)
design_checks:
  actuator:                     # PI P-840.30 (Sec. V.A), datasheet values
    stiffness: 1.9e+7           # N/m, K_p of Eq. (34)
    nominal_stroke: 4.5e-5      # m, Delta L_nom
    preload: 0.0                # N, F_pre (not considered in the design, Sec. IV.A)
    push_force: 1000.0          # N, push force capacity
  safety_factor: 2.5            # n of Eq. (33)
  stress_concentration_factor: 2.0  # K of Eq. (33), zero corner radius (conservative)
  min_workspace: 4.0e-5         # m, Table I: > 40 um x 40 um
  max_force_fraction: 0.1       # max driving force <= 1/10 of the push force (100 N)
  min_frequency_ratio: 2.0      # rotational / translational natural frequency
  min_length_over_thickness: 15.0  # l >= 15 t
  min_translational_frequency: 250.0  # Hz, Table I
  min_end_effector_energy_fraction: 0.25  # modes with less end-effector kinetic energy are local limb modes
  lower_bound: {hinge_length: 0.008, hinge_width: 0.018, hinge_thickness: 0.0006}   # m, Sec. IV.A (5)
  upper_bound: {hinge_length: 0.020, hinge_width: 0.025, hinge_thickness: 0.0015}
optimization:
  algorithm: LD_SLSQP           # NLopt, finite-difference gradients; also LN_COBYLA, LD_MMA, LD_CCSAQ
  relative_tolerance: 1.0e-6    # on the variables scaled to [0, 1] between the bounds
  max_evaluations: 1500
  constraint_tolerance: 1.0e-7
  active_tolerance: 2.0e-3      # a constraint within this (normalised) of its bound is reported active
  time_budget: 30.0             # s of wall time per optimize_design call (NLopt maxtime; the reply says if it ran out)
  start_points:
    - {hinge_length: 0.012, hinge_width: 0.020, hinge_thickness: 0.0008}
    - {hinge_length: 0.018, hinge_width: 0.024, hinge_thickness: 0.0010}
    - {hinge_length: 0.010, hinge_width: 0.019, hinge_thickness: 0.0006}
    - {hinge_length: 0.016, hinge_width: 0.022, hinge_thickness: 0.0007}
