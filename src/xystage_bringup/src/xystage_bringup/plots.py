"""PNG figures in the style of the paper's Figs. 20, 21, 23, 24, 25, 26 and 27: reference dashed, actual
solid, positions in um (nm for the 3 nm staircase), time in s."""
import math
import os
from typing import List

import matplotlib
matplotlib.use("Agg")   # files only: no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from xystage_bringup import metrics  # noqa: E402
from xystage_bringup.report import MODE_NAMES, GoalAnalysis, _circle_speed, repeatability_of, sine_rows  # noqa: E402

MAX_POINTS = 20000


def _thin(*arrays):
    """Every n-th point so that a line has at most MAX_POINTS (plots only; metrics use every sample)."""
    n = max(1, int(math.ceil(arrays[0].size / MAX_POINTS)))
    return [a[::n] for a in arrays]


def _save(fig, directory: str, name: str, written: List[str]) -> None:
    path = os.path.join(directory, name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)


def _trace(ax, t, reference, position, scale, label_ref="reference", label_pos="actual"):
    t, reference, position = _thin(t, reference, position)
    ax.plot(t, position * scale, "-", color="tab:blue", lw=1.2, label=label_pos)
    ax.plot(t, reference * scale, "--", color="tab:red", lw=1.2, label=label_ref)
    ax.grid(True, alpha=0.3)


def write_plots(analyses: List[GoalAnalysis], directory: str) -> List[str]:
    os.makedirs(directory, exist_ok=True)
    written = []
    ok = [a for a in analyses if a.window is not None]

    for n, a in enumerate(a for a in ok if a.kind == "resolution" and a.levels):
        axis = a.moving[0]
        base = a.window.reference[axis][0]
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        _trace(ax, a.window.t, a.window.reference[axis] - base, a.window.position[axis] - base, 1e9)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{'XY'[axis]} position - {base*1e6:.3f} um (nm)")
        ax.set_title(f"Fig. 20 analogue: {a.record.goal.step_height*1e9:.0f} nm staircase")
        ax.legend(loc="upper left")
        _save(fig, directory, f"fig20_staircase{n or ''}.png", written)

    for n, a in enumerate(a for a in ok if a.kind == "step" and a.step_response is not None):
        axis, t, position, reference = a.step_response
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        limit = min(t.size, max(10, int(np.searchsorted(t, 0.1))))     # the first 100 ms, as in Fig. 21
        _trace(ax, t[:limit], reference[:limit], position[:limit], 1e6)
        if a.record.goal.approach_time > 0:
            ax.text(0.02, 0.95, "reference reached through the approach ramp", transform=ax.transAxes,
                    fontsize=8, va="top")
        s = a.step[axis]
        ax.set_title(f"Fig. 21 analogue: {s.height*1e6:.1f} um step on {'XY'[axis]}, "
                     f"tau = {s.time_constant*1e3:.2f} ms, overshoot {100*s.overshoot:.1f} %")
        ax.set_xlabel("time from the step (s)")
        ax.set_ylabel(f"{'XY'[axis]} position (um)")
        ax.legend(loc="lower right")
        _save(fig, directory, f"fig21_step{n or ''}.png", written)

    rep = repeatability_of(ok)
    if rep is not None and rep.points:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        targets = np.array([p.target for p in rep.points]) * 1e6
        ax.errorbar(targets, [p.deviation * 1e9 for p in rep.points],
                    yerr=[p.repeatability * 1e9 for p in rep.points], fmt="o-", capsize=3,
                    label="mean deviation, +- repeatability")
        ax.axhline(0.0, ls="--", color="tab:red", lw=1.0, label="commanded")
        ax.set_xlabel("commanded X position (um)")
        ax.set_ylabel("deviation (nm)")
        ax.set_title(f"Fig. 23 analogue: repeatability +-{rep.repeatability*1e9:.1f} nm, "
                     f"max deviation {rep.max_deviation*1e9:.1f} nm")
        ax.grid(True, alpha=0.3)
        ax.legend()
        _save(fig, directory, "fig23_repeatability.png", written)

    for n, a in enumerate(a for a in ok if a.kind == "cross_coupling"):
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        x, y = _thin(a.window.position[0], a.window.position[1])
        ax.plot(x * 1e6, (y - np.mean(y)) * 1e9, "-", lw=0.5, color="0.7", label="every sample")
        reading = 20   # 1 ms at 20 kHz, as the report's readings
        xs, ys = _thin(metrics.moving_average(a.window.position[0], reading),
                       metrics.moving_average(a.window.position[1], reading))
        ax.plot(xs * 1e6, (ys - np.mean(ys)) * 1e9, "-", lw=1.0, color="tab:blue", label="1 ms readings")
        ax.legend(loc="upper right")
        ax.set_xlabel("X position (um)")
        ax.set_ylabel("Y deviation from its mean (nm)")
        ax.set_title(f"Fig. 24(a) analogue: X->Y cross coupling {100*a.coupling:.3f} %")
        ax.grid(True, alpha=0.3)
        _save(fig, directory, f"fig24_cross_coupling{n or ''}.png", written)

    table6 = sine_rows(ok)
    if table6:
        keys = sorted(table6)
        columns = 2
        rows = int(math.ceil(len(keys) / columns))
        fig, axes = plt.subplots(rows, columns, figsize=(11, 3.6 * rows), squeeze=False)
        for ax, key in zip(axes.flat, keys):
            a = table6[key]
            axis = a.moving[0] if a.moving else 0
            _trace(ax, a.window.t, a.window.reference[axis], a.window.position[axis], 1e6)
            e = a.tracking[axis]
            error_axis = ax.twinx()   # the error is invisible at the trajectory's scale
            t, error = _thin(a.window.t, a.window.reference[axis] - a.window.position[axis])
            error_axis.plot(t, error * 1e9, "-", color="0.6", lw=0.6)
            error_axis.set_ylabel("error (nm, grey)", color="0.4")
            ax.set_zorder(error_axis.get_zorder() + 1)
            ax.patch.set_visible(False)
            ax.set_title(f"{key[0]:g} Hz {key[1]}: MTE {e.mte*1e6:.4f} um, RMSTE {e.rmste*1e6:.5f} um",
                         fontsize=10)
            ax.set_xlabel("time (s)")
            ax.set_ylabel(f"{'XY'[axis]} position (um)")
        for ax in list(axes.flat)[len(keys):]:
            ax.axis("off")
        axes.flat[0].legend(loc="upper right")
        fig.suptitle("Fig. 25 analogue: 5 um p-p sine tracking (dashed reference, solid actual)")
        _save(fig, directory, "fig25_sine_tracking.png", written)

    for n, a in enumerate(a for a in ok if a.kind == "triangle"):
        axis = a.moving[0] if a.moving else 0
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        _trace(ax, a.window.t, a.window.reference[axis], a.window.position[axis], 1e6)
        ax.set_title(f"triangle tracking: {a.description}", fontsize=10)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{'XY'[axis]} position (um)")
        ax.legend(loc="upper right")
        _save(fig, directory, f"triangle{n or ''}.png", written)

    circles = sorted((a for a in ok if a.kind == "circle"), key=lambda a: _circle_speed(a.record.goal))
    if circles:
        columns = min(4, len(circles))
        rows = int(math.ceil(len(circles) / columns))
        fig, axes = plt.subplots(rows, columns, figsize=(3.6 * columns, 3.8 * rows), squeeze=False)
        for ax, a in zip(axes.flat, circles):
            x, y, rx, ry = _thin(a.window.position[0], a.window.position[1], a.window.reference[0],
                                 a.window.reference[1])
            ax.plot(x * 1e6, y * 1e6, "-", color="tab:blue", lw=1.0, label="actual")
            ax.plot(rx * 1e6, ry * 1e6, "--", color="tab:red", lw=1.0, label="reference")
            ax.set_aspect("equal")
            ax.set_title(f"{_circle_speed(a.record.goal)*1e6:.1f} um/s, r = {a.record.goal.amplitude*1e6:g} um", fontsize=10)
            ax.set_xlabel("X (um)")
            ax.set_ylabel("Y (um)")
            ax.grid(True, alpha=0.3)
        for ax in list(axes.flat)[len(circles):]:
            ax.axis("off")
        axes.flat[0].legend(loc="lower left", fontsize=8)
        fig.suptitle("Fig. 26 analogue: circular contouring (dashed reference, solid actual)")
        _save(fig, directory, "fig26_circles.png", written)

        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        speeds = [_circle_speed(a.record.goal) * 1e6 for a in circles]
        for values, style, label in (
                ([max(a.tracking[0].mte, a.tracking[1].mte) for a in circles], "o-", "MTE (worse axis)"),
                ([math.hypot(a.tracking[0].rmste, a.tracking[1].rmste) for a in circles], "s-",
                 "RMSTE (both axes)"),
                ([a.contour.max for a in circles], "^--", "max contour error"),
                ([a.contour.rms for a in circles], "v--", "rms contour error")):
            ax.plot(speeds, np.array(values) * 1e9, style, label=label)
        for a, speed in zip(circles, speeds):   # name the radius where the voltage range forced a smaller one
            if abs(a.record.goal.amplitude - 10e-6) > 1e-9:
                ax.annotate(f"r = {a.record.goal.amplitude*1e6:g} um", (speed, a.contour.max * 1e9),
                            textcoords="offset points", xytext=(-50, 8), fontsize=8)
        ax.set_xlabel("speed (um/s)")
        ax.set_ylabel("error (nm)")
        ax.set_title("Fig. 27 analogue: circular errors versus speed "
                     f"({', '.join(sorted({MODE_NAMES.get(a.record.goal.mode, '?') for a in circles}))})")
        ax.grid(True, alpha=0.3)
        ax.legend()
        _save(fig, directory, "fig27_circle_errors.png", written)
    return written
