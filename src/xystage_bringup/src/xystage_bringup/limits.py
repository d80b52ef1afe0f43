"""The amplifier command's limits (0-10 V rails, slew rate) and whether a recorded step rise was bounded by
them: a rise spent on a rail or at the slew limit is a ramp set by the amplifier, not by the loop's
dynamics, so a time constant read off it says nothing about the controller (Fig. 21)."""
import os
from dataclasses import dataclass
from typing import Optional

import numpy as np

# A sample is "at a limit" within these of it: the safety layer clamps exactly, the recording is float64.
RAIL_TOLERANCE = 1e-6          # V
SLEW_TOLERANCE = 1e-3          # fraction of the largest change per sample
# A rise is limited when at least this fraction of its samples sit at a rail or change at the slew limit.
LIMITED_FRACTION = 0.1


@dataclass
class CommandLimits:
    """Per-axis voltage range (V) and the largest command change (V/s, 0 = no slew limit)."""
    voltage_min: tuple = (0.0, 0.0)
    voltage_max: tuple = (10.0, 10.0)
    slew_rate: float = 0.0
    source: str = "defaults (0-10 V, no slew limit)"


def load_limits(config_dir: Optional[str] = None) -> CommandLimits:
    """From config/stage.yaml (stage/voltage_min, voltage_max) and config/driver.yaml (safety/slew_rate) of
    xystage_bringup, the files the stack runs with; the defaults when they cannot be read."""
    import yaml
    try:
        if config_dir is None:
            import rospkg
            config_dir = os.path.join(rospkg.RosPack().get_path("xystage_bringup"), "config")
        with open(os.path.join(config_dir, "stage.yaml")) as f:
            stage = yaml.safe_load(f)["stage"]
        with open(os.path.join(config_dir, "driver.yaml")) as f:
            driver = yaml.safe_load(f)
        return CommandLimits(tuple(float(v) for v in stage["voltage_min"]),
                             tuple(float(v) for v in stage["voltage_max"]),
                             float(driver["safety"]["slew_rate"]), f"{config_dir}/stage.yaml, driver.yaml")
    except Exception:   # noqa: BLE001 - any unreadable config: the report still runs, and says which limits
        return CommandLimits()


@dataclass
class RiseLimit:
    """How much of a step's rise (edge to 90 %) the command spent at a limit."""
    samples: int = 0             # samples in the rise
    at_rail: int = 0             # of them, command within RAIL_TOLERANCE of a rail
    at_slew: int = 0             # of them, command changed by the slew limit
    rails: tuple = (0.0, 10.0)   # V, the axis' voltage range it was judged against

    @property
    def limited(self) -> bool:
        return self.samples > 0 and (self.at_rail + self.at_slew) >= LIMITED_FRACTION * self.samples

    def describe(self) -> str:
        if not self.limited:
            return ""
        parts = []
        if self.at_rail:
            parts.append(f"at a rail {100.0 * self.at_rail / self.samples:.0f} %")
        if self.at_slew:
            parts.append(f"at the slew limit {100.0 * self.at_slew / self.samples:.0f} %")
        return "slew-limited (command " + ", ".join(parts) + " of the rise)"


def limit_of_rise(command: np.ndarray, period: float, axis: int, limits: CommandLimits) -> RiseLimit:
    """`command` (V) from the step edge to the 90 % crossing."""
    command = np.asarray(command, dtype=float)
    if command.size == 0:
        return RiseLimit(rails=(limits.voltage_min[axis], limits.voltage_max[axis]))
    at_rail = (np.abs(command - limits.voltage_min[axis]) <= RAIL_TOLERANCE) | \
              (np.abs(command - limits.voltage_max[axis]) <= RAIL_TOLERANCE)
    at_slew = np.zeros(command.size, dtype=bool)
    if limits.slew_rate > 0 and command.size > 1:
        largest = limits.slew_rate * period
        at_slew[1:] = np.abs(np.diff(command)) >= largest * (1.0 - SLEW_TOLERANCE)
        at_slew &= ~at_rail
    return RiseLimit(int(command.size), int(np.count_nonzero(at_rail)), int(np.count_nonzero(at_slew)),
                     (limits.voltage_min[axis], limits.voltage_max[axis]))
