"""The paper's published numbers (Lai, Gu & Zhu, Rev. Sci. Instrum. 83, 045105 (2012)), SI units."""

# Table VI: 5 um peak-to-peak sine tracking, (frequency Hz, controller) -> (MTE m, RMSTE m)
TABLE_VI = {
    (1.0, "FB"): (0.097e-6, 0.0024e-6),
    (1.0, "FF+FB"): (0.041e-6, 0.000767e-6),
    (10.0, "FB"): (0.251e-6, 0.074e-6),
    (10.0, "FF+FB"): (0.096e-6, 0.021e-6),
}
# Sec. VI.B.2: at 10 Hz FF+FB cuts MTE and RMSTE "by above 70 %" against feedback only.
FF_REDUCTION_AT_10HZ = 0.70
SINE_AMPLITUDE = 2.5e-6          # m, half of the 5 um peak-to-peak

# Table V and Sec. VI.B.1
RESOLUTION = 3e-9                # m, closed-loop positioning resolution (Fig. 20)
STEP_HEIGHT = 5e-6               # m, Fig. 21
STEP_TIME_CONSTANT_MAX = 15e-3   # s, "the time constant is less than 15 ms"
REPEATABILITY = 19e-9            # m, +-19 nm (Fig. 23)
DEVIATION = 50e-9                # m, maximum deviation over 30 um (Fig. 23)
CROSS_COUPLING = 0.015           # closed-loop X -> Y cross coupling over 30 um (Fig. 24, Table V)
REPEATABILITY_POSITIONS = 15     # measurement positions along X
REPEATABILITY_STEP = 2e-6        # m
REPEATABILITY_ROUND_TRIPS = 20

# Figs. 26-27: 10 um radius circles at four tangential speeds (m/s); the errors are given only as a
# figure ("they do not increase significantly as the speed increases").
CIRCLE_RADIUS = 10e-6
CIRCLE_SPEEDS = (62.8e-6, 125.6e-6, 251.2e-6, 502.4e-6)
