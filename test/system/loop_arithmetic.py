"""The system tests' own loop-width arithmetic (not the project's metrics.loop_width, which they check against
the stack): shared by stage_identify_short.py and hysteresis_compensation_system.py."""
import numpy as np


def loop_width(x, y, bins=100):
    """Widest gap between the rising-x and falling-x means of y in `bins` bins of x, over y's range."""
    rising = np.diff(x) > 0
    x, y = x[1:], y[1:]
    which = np.minimum(((x - x.min()) / np.ptp(x) * bins).astype(int), bins - 1)
    gaps = [abs(y[(which == b) & rising].mean() - y[(which == b) & ~rising].mean()) for b in range(bins)
            if np.any((which == b) & rising) and np.any((which == b) & ~rising)]
    return max(gaps) / np.ptp(y)
