"""Full-rate samples of the driver's loop, concatenated from xystage_msgs/SampleBlock messages."""
from dataclasses import dataclass
from typing import Iterable, List, Tuple

import numpy as np

FIELDS = ("reference_x", "reference_y", "position_x", "position_y", "command_x", "command_y",
          "feedforward_x", "feedforward_y", "mode_x", "mode_y", "flags")


@dataclass
class Gap:
    """Missing samples: indices [first_missing, first_missing + count) are absent."""
    first_missing: int
    count: int
    reported_lost: int        # what the block after the gap said in lost_before
    reported_skipped: int = 0  # what it said in skipped_before (intended: the real-time loop's wall-clock grid)


@dataclass
class Skip:
    """Indices [first, first + count) that the real-time loop skipped on purpose (on_missed_deadline: skip): the
    block after them says so in skipped_before and its first sample carries FaultFlags.SAMPLES_SKIPPED."""
    first: int
    count: int


class AuxColumns:
    """The auxiliary inputs of SampleBlocks (aux_names, aux_units, aux sample-major) and the trigger lines, collected
    block by block; bags from before these fields read as no inputs and no triggers."""

    def __init__(self):
        self.names, self.units = None, []
        self.values, self.triggers = [], []

    def add(self, block, count: int):
        names = list(getattr(block, "aux_names", []) or [])
        if self.names is None:
            self.names, self.units = names, list(getattr(block, "aux_units", []) or [])
        elif names != self.names:
            raise ValueError(f"SampleBlock at index {block.first_index}: auxiliary inputs {names} differ from the "
                             f"earlier blocks' {self.names}")
        aux = np.asarray(getattr(block, "aux", []) or [], dtype=float)
        if aux.size != count * len(names):
            raise ValueError(f"SampleBlock at index {block.first_index}: aux has {aux.size} values, "
                             f"{count} samples x {len(names)} inputs expected")
        self.values.append(aux.reshape(count, len(names)))
        triggers = np.asarray(getattr(block, "triggers", []) or [], dtype=np.uint32)
        self.triggers.append(triggers if triggers.size == count else np.zeros(count, dtype=np.uint32))

    def arrays(self):
        """(names, units, aux as an (inputs, samples) array, triggers per sample)."""
        names = self.names or []
        units = (self.units + [""] * len(names))[:len(names)]
        if not self.values:
            return names, units, np.zeros((len(names), 0)), np.zeros(0, dtype=np.uint32)
        return names, units, np.concatenate(self.values).T.copy(), np.concatenate(self.triggers)


class SampleSeries:
    """Every recorded sample as numpy arrays indexed by position; `index` holds the loop index. `gaps` are indices
    missing without being reported as skipped (lost samples, or a broken recording); `skips` the intended ones.
    `aux[j]` holds auxiliary input j (named aux_names[j], in aux_units[j]); `triggers` the trigger lines."""

    def __init__(self, index: np.ndarray, period: float, arrays: dict, gaps: List[Gap], duplicates: int,
                 skips: List[Skip] = None, aux: AuxColumns = None):
        self.index = index
        self.period = period
        self.gaps = gaps
        self.skips = skips or []
        self.duplicates = duplicates
        for name in FIELDS:
            setattr(self, name, arrays[name])
        self.aux_names, self.aux_units, self.aux, self.triggers = (aux or AuxColumns()).arrays()
        if self.triggers.size != index.size:
            self.triggers = np.zeros(index.size, dtype=np.uint32)

    @classmethod
    def from_blocks(cls, blocks: Iterable) -> "SampleSeries":
        """Blocks in recording order. Overlapping or repeated blocks are counted in `duplicates` and dropped."""
        chunks = {name: [] for name in FIELDS}
        aux = AuxColumns()
        indices = []
        gaps = []
        skips = []
        duplicates = 0
        period = None
        expected = None
        for block in blocks:
            count = int(block.count)
            first = int(block.first_index)
            if count == 0:
                continue
            for name in FIELDS:
                if len(getattr(block, name)) != count:
                    raise ValueError(f"SampleBlock at index {first}: field {name} has "
                                     f"{len(getattr(block, name))} entries, count says {count}")
            if period is None:
                period = float(block.sample_period)
            if expected is not None and first < expected:
                duplicates += 1
                continue
            skipped = int(getattr(block, "skipped_before", 0))   # absent in bags from before the field
            if expected is not None and first > expected:
                # The skipped indices are the last ones before the block (a dropped sample hands its skip on).
                intended = min(skipped, first - expected)
                if intended:
                    skips.append(Skip(first - intended, intended))
                if first - expected > intended:
                    gaps.append(Gap(expected, first - expected - intended, int(block.lost_before), skipped))
            elif expected is None and skipped:
                skips.append(Skip(first - skipped, skipped))
            expected = first + count
            aux.add(block, count)
            indices.append(np.arange(first, first + count, dtype=np.int64))
            for name in FIELDS:
                values = getattr(block, name)
                if isinstance(values, (bytes, bytearray)):   # rospy gives uint8[] as bytes
                    values = np.frombuffer(values, dtype=np.uint8)
                chunks[name].append(np.asarray(values))
        if not indices:
            return cls(np.zeros(0, dtype=np.int64), period or 0.0,
                       {name: np.zeros(0) for name in FIELDS}, gaps, duplicates, skips, aux)
        arrays = {name: np.concatenate(chunks[name]) for name in FIELDS}
        return cls(np.concatenate(indices), period, arrays, gaps, duplicates, skips, aux)

    @property
    def skipped(self) -> int:
        """Indices the loop skipped on purpose (wall-clock grid)."""
        return sum(s.count for s in self.skips)

    def skipped_within(self, first: int, last: int) -> int:
        """How many of the indices first..last inclusive were skipped on purpose."""
        return sum(max(0, min(last + 1, s.first + s.count) - max(first, s.first)) for s in self.skips)

    def __len__(self) -> int:
        return int(self.index.size)

    @property
    def first_index(self) -> int:
        return int(self.index[0]) if self.index.size else 0

    @property
    def last_index(self) -> int:
        return int(self.index[-1]) if self.index.size else -1

    def span(self, first: int, last: int) -> Tuple[int, int]:
        """Array positions [start, stop) of loop indices first..last inclusive; raises when not recorded. Indices
        the loop skipped on purpose are not missing (the window's time axis is the index: wall time)."""
        if self.index.size == 0 or first < self.first_index or last > self.last_index or last < first:
            raise ValueError(f"samples {first}..{last} are not in the recording "
                             f"({self.first_index}..{self.last_index})")
        start = int(np.searchsorted(self.index, first))
        stop = int(np.searchsorted(self.index, last, side="right"))
        missing = last - first + 1 - (stop - start)
        if missing and missing != self.skipped_within(first, last):
            raise ValueError(f"samples {first}..{last} have {missing - self.skipped_within(first, last)} missing")
        return start, stop

    def window(self, first: int, last: int) -> "SampleWindow":
        start, stop = self.span(first, last)
        return SampleWindow(self, start, stop)


class SampleWindow:
    """A contiguous slice of a SampleSeries with time t (s) relative to its first sample."""

    def __init__(self, series: SampleSeries, start: int, stop: int):
        self.index = series.index[start:stop]
        self.t = (self.index - self.index[0]) * series.period
        self.reference = np.vstack([series.reference_x[start:stop], series.reference_y[start:stop]])
        self.position = np.vstack([series.position_x[start:stop], series.position_y[start:stop]])
        self.command = np.vstack([series.command_x[start:stop], series.command_y[start:stop]])
        self.feedforward = np.vstack([series.feedforward_x[start:stop], series.feedforward_y[start:stop]])
        self.flags = series.flags[start:stop]
        self.aux_names, self.aux_units = series.aux_names, series.aux_units
        self.aux = series.aux[:, start:stop]
        self.triggers = series.triggers[start:stop]

    def __len__(self) -> int:
        return int(self.index.size)
