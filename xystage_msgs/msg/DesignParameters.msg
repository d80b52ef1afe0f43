# Dimensions of the leaf hinges of the stage (Sec. IV.A of Lai, Gu & Zhu 2012). Paper optimum: l = 12 mm,
# b = 20 mm, t = 0.8 mm.
float64 hinge_length          # m, l: length of a leaf flexure
float64 hinge_width           # m, b: width (out-of-plane depth) of a leaf flexure
float64 hinge_thickness       # m, t: thickness of a leaf flexure
