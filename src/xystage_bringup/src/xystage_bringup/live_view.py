"""The ROS-free core of the live view (scripts/live_view): full-rate samples decimated into buckets with their
min/max envelope, and the check of a gain change from the page before it is offered to dynamic_reconfigure.
SI units throughout (the page converts to um / nm for its labelled axes)."""
import math
from typing import Dict, List, Tuple

import numpy as np

# Per bucket and axis: mean reference and position, the envelope (min, max) of position and of the tracking
# error (reference - position) over every full-rate sample of the bucket, and the mean error.
SERIES = ("ref", "pos", "pos_min", "pos_max", "err", "err_min", "err_max")
# Per bucket and auxiliary input j: its mean and full-rate envelope, as 'aux_<j>', 'aux_min_<j>', 'aux_max_<j>'
# (in the input's own unit).
AUX_SERIES = ("aux", "aux_min", "aux_max")


class EnvelopeDecimator:
    """Turns contiguous full-rate blocks into buckets of `bucket_samples` loop samples each. A bucket keeps the
    extremes of its samples, so a one-sample nm spike stays visible in the drawn envelope although the page
    draws ~100 points per second of loop time. Blocks may split a bucket; a gap in the loop indices (lost
    samples) drops the unfinished bucket and starts again at the next block."""

    def __init__(self, bucket_samples: int):
        if bucket_samples < 1:
            raise ValueError(f"bucket_samples must be >= 1, got {bucket_samples}")
        self.bucket_samples = int(bucket_samples)
        self._pending = None      # (first_index, reference (2, k), position (2, k), aux (m, k)), k < bucket_samples
        self.gaps = 0             # discontinuities seen (each drops an unfinished bucket)

    def add(self, first_index: int, period: float, reference, position, aux=None) -> Dict[str, list]:
        """reference, position: (2, n) arrays in m (row 0 = X) of samples first_index .. first_index + n - 1;
        aux: (m, n), the auxiliary inputs (none when omitted).
        Returns the finished buckets as columns: t (s, loop time of each bucket's first sample), n (samples),
        for axis a in x, y the SERIES as '<series>_<a>' (m), and for input j the AUX_SERIES as '<series>_<j>'."""
        reference = np.asarray(reference, dtype=float).reshape(2, -1)
        position = np.asarray(position, dtype=float).reshape(2, -1)
        aux = np.zeros((0, reference.shape[1])) if aux is None else np.asarray(aux, dtype=float)
        aux = aux.reshape(-1, reference.shape[1])
        if self._pending is not None:
            start, ref_p, pos_p, aux_p = self._pending
            if start + ref_p.shape[1] == first_index and aux_p.shape[0] == aux.shape[0]:
                reference = np.hstack([ref_p, reference])
                position = np.hstack([pos_p, position])
                aux = np.hstack([aux_p, aux])
                first_index = start
            else:
                self.gaps += 1
        whole = reference.shape[1] // self.bucket_samples
        used = whole * self.bucket_samples
        rest = reference.shape[1] - used
        self._pending = (first_index + used, reference[:, used:], position[:, used:], aux[:, used:]) if rest else None
        out = self._buckets(first_index, period, reference[:, :used], position[:, :used], whole)
        for j in range(aux.shape[0]):
            values = aux[j, :used].reshape(whole, self.bucket_samples)
            for name, column in zip(AUX_SERIES, (values.mean(axis=1), values.min(axis=1), values.max(axis=1))):
                out[f"{name}_{j}"] = [finite_or_none(v) for v in column]
        return out

    def _buckets(self, first_index, period, reference, position, whole) -> Dict[str, list]:
        out = {"t": [(first_index + k * self.bucket_samples) * period for k in range(whole)],
               "n": [self.bucket_samples] * whole}
        if whole == 0:
            for axis in "xy":
                for name in SERIES:
                    out[f"{name}_{axis}"] = []
            return out
        for a, axis in enumerate("xy"):
            ref = reference[a].reshape(whole, self.bucket_samples)
            pos = position[a].reshape(whole, self.bucket_samples)
            err = ref - pos
            columns = {"ref": ref.mean(axis=1), "pos": pos.mean(axis=1), "pos_min": pos.min(axis=1),
                       "pos_max": pos.max(axis=1), "err": err.mean(axis=1), "err_min": err.min(axis=1),
                       "err_max": err.max(axis=1)}
            for name in SERIES:
                out[f"{name}_{axis}"] = [finite_or_none(v) for v in columns[name]]
        return out


def finite_or_none(value):
    """JSON has no NaN/inf: a sensor fault's NaN is sent as null (drawn as a break in the line)."""
    value = float(value)
    return value if math.isfinite(value) else None


def check_gain_changes(texts: Dict[str, str], descriptions: Dict[str, dict]) -> Tuple[dict, List[str]]:
    """The page's edits {name: text} -> ({name: number}, problems). Checked as dynamic_reconfigure's own
    ranges and types would be (the name is a parameter of the server, the value a finite number in the
    description's [min, max], an integer where the type is int), but refused with a reason instead of clamped.
    The controller then checks its gain table and the loop margins, and may still refuse the set."""
    changes, problems = {}, []
    if not texts:
        problems.append("no gain was changed")
    for name, text in texts.items():
        d = descriptions.get(name)
        if d is None:
            problems.append(f"{name} is not a gain of the controller")
            continue
        try:
            value = float(str(text).strip())
        except ValueError:
            problems.append(f"{name}: '{text}' is not a number")
            continue
        if not math.isfinite(value) or not d["min"] <= value <= d["max"]:
            problems.append(f"{name} {value:g} is not a finite value in [{d['min']:g}, {d['max']:g}]")
        elif d["type"] == "int":
            if value != int(value):
                problems.append(f"{name} must be an integer, got {value:g}")
            else:
                changes[name] = int(value)
        else:
            changes[name] = value
    return changes, problems


def not_taken(changes: dict, applied: dict) -> List[str]:
    """The changes that the configuration echoed by the server does not hold (the controller refused them)."""
    return [f"{n} is {applied.get(n)!r}, not {v:g}" for n, v in changes.items()
            if not isinstance(applied.get(n), (int, float))
            or not math.isclose(applied[n], v, rel_tol=1e-12, abs_tol=0.0)]
