# The stage's identified plants, Eqs. (37)-(38) of Lai, Gu & Zhu (2012), in SI units: displacement (m) per
# amplifier input voltage (V). Coefficients highest power of s first. The paper prints them in um/V; the
# numerators here are the paper's times 1e-6. The controller tunes and inverts this nominal model; the
# simulator perturbs it (config/simulator.yaml) to make its "true" plant.
nominal_plant:
  sample_period: 5.0e-5          # s, Ts of the paper's xPC loop (20 kHz)
  x:                             # Gxx(s), Eq. (37); DC gain 3.715e-6 m/V
    numerator: [8.01e-6, -5.932e-1, 4.794e+4, 1.307e+9]
    denominator: [1.0, 3.206e+4, 4.279e+9, 2.773e+13, 3.518e+14]
  y:                             # Gyy(s), Eq. (38); DC gain 3.664e-6 m/V
    numerator: [-5.221e-4, 3.847e+1, -1.976e+6, 3.661e+10]
    denominator: [1.0, 4.749e+4, 4.701e+9, 6.341e+13, 9.992e+15]
  cross_coupling_db:             # dB of |G_cross| below the direct term (Fig. 18)
    yx: -50.0                    # Y motion caused by the X input, relative to Gxx
    xy: -45.0                    # X motion caused by the Y input, relative to Gyy
