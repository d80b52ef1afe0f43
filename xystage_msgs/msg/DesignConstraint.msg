# One design constraint of Sec. IV.A evaluated at a design point: satisfied when value <= limit
# (constraints of the form value >= limit are stated as -value <= -limit by the model).
string name                   # e.g. "max_stress", "workspace", "frequency_ratio", "l_over_t"
float64 value                 # in the unit given by 'unit'
float64 limit                 # same unit
string unit                   # SI unit of value and limit, e.g. "Pa", "m", "1"
bool satisfied
bool active                   # at the bound (within tolerance) at an optimum
