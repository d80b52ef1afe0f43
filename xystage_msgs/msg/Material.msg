# Isotropic linear-elastic material of the monolithic mechanism (paper: Aluminium 7075).
float64 youngs_modulus        # Pa (7075-T6: 7.17e10)
float64 poisson_ratio         # dimensionless (7075-T6: 0.33)
float64 density               # kg/m^3 (7075-T6: 2810)
float64 yield_strength        # Pa (7075-T6: 5.03e8)
