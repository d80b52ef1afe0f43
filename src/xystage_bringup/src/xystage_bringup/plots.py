"""PNG figures in the style of the paper's Figs. 20, 21, 23, 24(a), 25, 26 and 27 and of the triangle of
Eq. 42: reference dashed, actual solid, every axis labelled with its unit (um, nm, ms, V on the plots; the
data are SI). File names say the figure and the experiment: the goal's label where it has one
(fig21_step_5um.png), else a name from the goal's content."""
import math
import os
from typing import Dict, List

import matplotlib
matplotlib.use("Agg")   # files only: no display needed
import matplotlib.ticker  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from xystage_bringup import metrics, paper  # noqa: E402
from xystage_bringup.report import (GoalAnalysis, circle_frequency, circle_speed, controller_of,  # noqa: E402
                                    learned, pass_errors, repeatability_of, sine_rows)

MAX_POINTS = 20000
MODE_FILE = {"FB": "fb", "FF+FB": "ffb", "FF": "ff", "OFF": "off", "ILC": "ilc"}
MODE_COLOUR = {"FB": "tab:orange", "FF+FB": "tab:blue", "FF": "tab:green", "OFF": "0.5", "ILC": "tab:purple"}
CONTROLLER_ORDER = {"FB": 0, "FF": 1, "FF+FB": 2, "ILC": 3}   # plot order within a figure
FIG26_ERROR_SHARE = 0.15     # Fig. 26: the magnified error takes about this fraction of the radius


def _thin(*arrays):
    """Every n-th point so that a line has at most MAX_POINTS (plots only; metrics use every sample)."""
    n = max(1, int(math.ceil(arrays[0].size / MAX_POINTS)))
    return [a[::n] for a in arrays]


class _Writer:
    """Saves figures into one directory under names that are unique within the run."""

    def __init__(self, directory: str):
        os.makedirs(directory, exist_ok=True)
        self.directory = directory
        self.written: List[str] = []

    def name_for(self, a: GoalAnalysis, fallback: str) -> str:
        name = a.label.replace("/", ".") if a.label and not a.guessed else fallback
        return self.unique(name)

    def unique(self, name: str) -> str:
        taken = {os.path.basename(p) for p in self.written}
        candidate, n = name, 2
        while candidate + ".png" in taken:
            candidate, n = f"{name}_{n}", n + 1
        return candidate

    def save(self, fig, name: str) -> None:
        path = os.path.join(self.directory, name + ".png")
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        self.written.append(path)


def _trace(ax, t, reference, position, scale, label_ref="reference", label_pos="actual", colour="tab:blue"):
    t, reference, position = _thin(t, reference, position)
    ax.plot(t, position * scale, "-", color=colour, lw=1.2, label=label_pos)
    ax.plot(t, reference * scale, "--", color="tab:red", lw=1.2, label=label_ref)
    ax.grid(True, alpha=0.3)


def _mode(a: GoalAnalysis) -> str:
    """FB, FF+FB, FF, or ILC for a learned goal."""
    return controller_of(a)


def _nice_factor(value: float) -> float:
    """The largest 1-2-5 number not above `value` (at least 1)."""
    if not value > 1.0:
        return 1.0
    decade = 10.0 ** math.floor(math.log10(value))
    return max(m * decade for m in (1.0, 2.0, 5.0) if m * decade <= value)


def write_plots(analyses: List[GoalAnalysis], directory: str) -> List[str]:
    out = _Writer(directory)
    ok = [a for a in analyses if a.window is not None]
    _staircases(out, ok)
    _steps(out, ok)
    _repeatability(out, ok)
    _cross_coupling(out, ok)
    _sines(out, ok)
    _triangles(out, ok)
    _circles(out, ok, analyses)
    _rasters(out, ok)
    _learning(out, ok)
    return out.written


def _learning(out: _Writer, ok: List[GoalAnalysis]) -> None:
    """Per learned goal, MTE and RMSTE per pass (log scale), the best pass marked."""
    for a in (a for a in ok if learned(a)):
        passes = pass_errors(a.record.result)
        if not passes:
            continue
        k = np.arange(1, len(passes) + 1)
        e = np.array(passes) * 1e9
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for axis in a.moving or [0]:
            colour = ("tab:blue", "tab:orange")[axis]
            ax.semilogy(k, e[:, 2 * axis], "o-", color=colour, lw=1.2, label=f"{'XY'[axis]} RMSTE")
            ax.semilogy(k, e[:, 2 * axis + 1], "s--", color=colour, lw=1.0, alpha=0.7, label=f"{'XY'[axis]} MTE")
        best = int(a.record.result.learning_best_pass)
        if best:
            ax.axvline(best, color="0.4", lw=0.8, ls=":", label=f"best pass {best}")
        ax.set_xlabel("pass")
        ax.set_ylabel("tracking error per pass (nm)")
        ax.set_xticks(k if k.size <= 20 else k[::2])
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"ILC {a.label or a.description}: {a.record.result.learning_status}", fontsize=9)
        fig.tight_layout()
        out.save(fig, out.name_for(a, "ilc") + "_passes")


def _rasters(out: _Writer, ok: List[GoalAnalysis]) -> None:
    """RASTER: per-line errors over the central 80 % of each trace, against the line number."""
    for a in (a for a in ok if a.kind == "raster" and a.lines):
        goal = a.record.goal
        fast = "XY"[goal.raster_fast_axis]
        length = goal.raster_size[goal.raster_fast_axis]
        line = np.arange(len(a.lines))
        fig, ax = plt.subplots(figsize=(7.0, 4.0))
        ax.plot(line, [l.rms * 1e9 for l in a.lines], "o-", ms=3, color="tab:blue", label=f"{fast} trace RMS error")
        ax.plot(line, [l.max * 1e9 for l in a.lines], "s:", ms=3, color="tab:orange", label=f"{fast} trace max |error|")
        ax.plot(line, [l.straightness * 1e9 for l in a.lines], "^--", ms=3, color="tab:green",
                label=f"{'XY'[1 - goal.raster_fast_axis]} (slow) straightness")
        worst = max(l.rms for l in a.lines)
        ax.set_xlabel("line")
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
        ax.set_ylabel("error (nm)")
        ax.set_title(f"Raster {length*1e6:.3g} um lines, {fast} fast at {goal.raster_line_rate:g} Hz, {_mode(a)}: worst "
                     f"RMS {worst*1e9:.2f} nm = {100*worst/length:.3f} % of the line", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=9)
        out.save(fig, out.name_for(a, f"raster_{fast.lower()}fast_{goal.raster_line_rate:g}hz"))


def _staircases(out: _Writer, ok: List[GoalAnalysis]) -> None:
    for a in (a for a in ok if a.kind == "resolution" and a.levels):
        axis = a.moving[0]
        base = a.window.reference[axis][0]
        height = a.record.goal.step_height
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        _trace(ax, a.window.t, a.window.reference[axis] - base, a.window.position[axis] - base, 1e9)
        ax.plot([], [], " ", label=f"level means: {np.mean(np.diff([l.mean for l in a.levels]))*1e9:+.2f} nm "
                                   "mean increment")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{'XY'[axis]} position - {base*1e6:.3f} um (nm)")
        ax.set_title(f"Fig. 20: {height*1e9:.0f} nm staircase on {'XY'[axis]}, {_mode(a)}")
        ax.legend(loc="upper left", fontsize=9)
        out.save(fig, out.name_for(a, f"fig20_staircase_{abs(height)*1e9:g}nm"))


def _steps(out: _Writer, ok: List[GoalAnalysis]) -> None:
    """Fig. 21: position and the amplifier command, so that a rise spent on a rail (a ramp) is seen;
    a time constant only where the command was not at a limit."""
    for a in (a for a in ok if a.kind == "step" and a.step_response is not None):
        axis, t, position, reference, command = a.step_response
        s, limit = a.step[axis], a.rise_limit[axis]
        shown = 0.1 if not math.isfinite(s.settling_time) else max(0.1, 2.0 * s.settling_time)   # s, as Fig. 21
        stop = min(t.size, max(10, int(np.searchsorted(t, shown))))
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True,
                                          gridspec_kw={"height_ratios": [3, 2]})
        _trace(top, t[:stop] * 1e3, reference[:stop], position[:stop], 1e6)
        top.set_ylabel(f"{'XY'[axis]} position (um)")
        start = position[0]
        if limit is not None and limit.limited:
            figure_text = limit.describe()
            headline = "slew-limited"
        else:
            figure_text = f"time constant {s.time_constant*1e3:.2f} ms (paper: < {paper.STEP_TIME_CONSTANT_MAX*1e3:.0f} ms)"
            headline = f"tau = {s.time_constant*1e3:.2f} ms"
        top.set_title(f"Fig. 21: {s.height*1e6:.1f} um step on {'XY'[axis]} ({start*1e6:.1f} -> "
                      f"{reference[-1]*1e6:.1f} um), {_mode(a)}: {headline}", fontsize=10)
        top.text(0.98, 0.05, f"{figure_text}\nrise 10-90 % {s.rise_time*1e3:.2f} ms, overshoot "
                             f"{100*s.overshoot:.1f} %, 2 % settling {s.settling_time*1e3:.1f} ms",
                 transform=top.transAxes, ha="right", va="bottom", fontsize=8,
                 bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "0.8"})
        top.legend(loc="center right", fontsize=9)
        tc, cc = _thin(t[:stop] * 1e3, command[:stop])
        bottom.plot(tc, cc, "-", color="tab:green", lw=1.2, label="amplifier command")
        low, high = limit.rails if limit is not None else (0.0, 10.0)
        for rail in (low, high):
            bottom.axhline(rail, ls=":", color="0.3", lw=1.0)
        bottom.plot([], [], ":", color="0.3", label=f"{low:g} V / {high:g} V rails")
        bottom.set_ylim(low - 0.08 * (high - low), high + 0.08 * (high - low))
        bottom.set_ylabel(f"{'XY'[axis]} command (V)")
        bottom.set_xlabel("time from the step (ms)")
        bottom.grid(True, alpha=0.3)
        bottom.legend(loc="center right", fontsize=9)
        fig.tight_layout()
        out.save(fig, out.name_for(a, f"fig21_step_{abs(s.height)*1e6:g}um_{'xy'[axis]}"))


def _repeatability(out: _Writer, ok: List[GoalAnalysis]) -> None:
    rep = repeatability_of(ok)
    if rep is None or not rep.points:
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    targets = np.array([p.target for p in rep.points]) * 1e6
    ax.errorbar(targets, [p.deviation * 1e9 for p in rep.points],
                yerr=[p.repeatability * 1e9 for p in rep.points], fmt="o-", capsize=3,
                label=f"mean deviation, +- repeatability ({rep.points[0].passes} passes)")
    ax.axhline(0.0, ls="--", color="tab:red", lw=1.0, label="commanded")
    low, high = ax.get_ylim()
    ax.set_ylim(low, high + 0.3 * (high - low))   # room for the legend
    ax.set_xlabel("commanded X position (um)")
    ax.set_ylabel("deviation from the commanded position (nm)")
    ax.set_title(f"Fig. 23: repeatability +-{rep.repeatability*1e9:.1f} nm, max deviation "
                 f"{rep.max_deviation*1e9:.1f} nm (paper: +-{paper.REPEATABILITY*1e9:.0f} nm, "
                 f"{paper.DEVIATION*1e9:.0f} nm)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
    out.save(fig, out.unique("fig23_repeatability"))


def _cross_coupling(out: _Writer, ok: List[GoalAnalysis]) -> None:
    for a in (a for a in ok if a.kind == "cross_coupling"):
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        x, y = _thin(a.window.position[0], a.window.position[1])
        ax.plot(x * 1e6, (y - np.mean(y)) * 1e9, "-", lw=0.5, color="0.7", label="every sample")
        reading = 20   # 1 ms at 20 kHz, as the report's readings
        xs, ys = _thin(metrics.moving_average(a.window.position[0], reading),
                       metrics.moving_average(a.window.position[1], reading))
        ax.plot(xs * 1e6, (ys - np.mean(ys)) * 1e9, "-", lw=1.0, color="tab:blue", label="1 ms readings")
        ax.legend(loc="upper right", fontsize=9)
        ax.set_xlabel("X position (um)")
        ax.set_ylabel("Y deviation from its mean (nm)")
        ax.set_title(f"Fig. 24(a): X -> Y cross coupling {100*a.coupling:.3f} % "
                     f"(paper: {100*paper.CROSS_COUPLING:.1f} %)", fontsize=10)
        ax.grid(True, alpha=0.3)
        out.save(fig, out.unique("fig24a_cross_coupling"))


def _tracking_pair(fig_axes, runs: List[GoalAnalysis], periods: float) -> None:
    """Top: reference and each run's position; bottom: each run's error (nm). The first `periods` periods."""
    top, bottom = fig_axes
    axis = runs[0].moving[0] if runs[0].moving else 0
    for n, a in enumerate(runs):
        w = a.window
        stop = min(len(w), int(np.searchsorted(w.t, periods / a.record.goal.frequency)))
        mode = _mode(a)
        t, r, p = _thin(w.t[:stop], w.reference[axis][:stop], w.position[axis][:stop])
        width = 1.0 if n == 0 else 0.8
        if n == 0:
            top.plot(t, r * 1e6, "--", color="tab:red", lw=1.4, label="reference", zorder=3)
        top.plot(t, p * 1e6, "-", color=MODE_COLOUR.get(mode, "k"), lw=1.0, label=f"actual, {mode}")
        e = a.tracking[axis]
        bottom.plot(t, (r - p) * 1e9, "-", color=MODE_COLOUR.get(mode, "k"), lw=width, alpha=0.85,
                    label=f"{mode}: MTE {e.mte*1e9:.1f} nm, RMSTE {e.rmste*1e9:.2f} nm")
    top.set_ylabel(f"{'XY'[axis]} position (um)")
    bottom.set_ylabel(f"{'XY'[axis]} tracking error (nm)")
    bottom.set_xlabel("time (s)")
    for ax, room, columns in ((top, 0.3, 3), (bottom, 0.25 + 0.2 * len(runs), 1)):   # room for the legend
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + room * (high - low))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=columns)


def _sines(out: _Writer, ok: List[GoalAnalysis]) -> None:
    """Fig. 25 / Table VI: one column per frequency, FB and FF+FB together, position above, error below."""
    table6 = sine_rows(ok)
    if not table6:
        return
    frequencies = sorted({f for f, _ in table6})
    fig, axes = plt.subplots(2, len(frequencies), figsize=(5.6 * len(frequencies), 6.4), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 2]})
    for column, frequency in enumerate(frequencies):
        runs = [table6[key] for key in sorted(table6) if key[0] == frequency]
        runs.sort(key=lambda a: CONTROLLER_ORDER.get(_mode(a), 9))
        _tracking_pair((axes[0][column], axes[1][column]), runs, 2.0)
        axes[0][column].set_title(f"{frequency:g} Hz, 5 um p-p (first 2 periods of the measured "
                                  f"{runs[0].record.goal.cycles - runs[0].record.goal.settling_cycles})",
                                  fontsize=10)
    fig.suptitle("Fig. 25 / Table VI: sine tracking, feedback (FB) against feedforward + feedback (FF+FB)"
                 + (" and FF+FB with learning (ILC, last pass)" if any(k[1] == "ILC" for k in table6) else ""))
    fig.tight_layout()
    out.save(fig, out.unique("fig25_sine_5um_fb_vs_ffb"))


def _triangles(out: _Writer, ok: List[GoalAnalysis]) -> None:
    """Eq. 42: per triangle (frequency, amplitude), FB against FF+FB, position above, error below."""
    groups: Dict[tuple, List[GoalAnalysis]] = {}
    for a in (a for a in ok if a.kind == "triangle"):
        g = a.record.goal
        groups.setdefault((float(g.frequency), float(g.amplitude), tuple(a.moving)), []).append(a)
    for (frequency, amplitude, _), runs in sorted(groups.items()):
        runs.sort(key=lambda a: CONTROLLER_ORDER.get(_mode(a), 9))
        modes = [_mode(a) for a in runs]
        fig, axes = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
        _tracking_pair(axes, runs, 2.0)
        axes[0].set_title(f"Eq. 42: {2*amplitude*1e6:g} um p-p {frequency:g} Hz triangle "
                          f"({runs[0].record.goal.harmonics} odd harmonics), {' vs '.join(modes)}", fontsize=10)
        fig.tight_layout()
        stem = "eq42_triangle" if all(a.label.startswith("eq42") for a in runs) else "triangle"
        out.save(fig, out.unique(f"{stem}_{2*amplitude*1e6:g}um_{frequency:g}hz_"
                                 + "_vs_".join(MODE_FILE.get(m, m.lower()) for m in modes)))


def _is_paper_circle(a: GoalAnalysis) -> bool:
    return abs(a.record.goal.amplitude - paper.CIRCLE_RADIUS) < 1e-9


def _circle_name(a: GoalAnalysis) -> str:
    g = a.record.goal
    return f"r = {g.amplitude*1e6:g} um, {circle_frequency(g):.2f} Hz ({circle_speed(g)*1e6:.1f} um/s)"


def _circles(out: _Writer, ok: List[GoalAnalysis], analyses: List[GoalAnalysis]) -> None:
    circles = sorted((a for a in ok if a.kind == "circle"),
                     key=lambda a: (not _is_paper_circle(a), circle_speed(a.record.goal)))
    if not circles:
        return
    # Fig. 26: reference and reference + k x error, k per panel, so that nm errors show on a 10 um circle
    columns = int(math.ceil(math.sqrt(len(circles))))
    rows = int(math.ceil(len(circles) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(4.8 * columns, 4.6 * rows), squeeze=False)
    for ax, a in zip(axes.flat, circles):
        w, g = a.window, a.record.goal
        error = w.position - w.reference
        k = _nice_factor(FIG26_ERROR_SHARE * g.amplitude / max(np.max(np.hypot(error[0], error[1])), 1e-15))
        rx, ry, ex, ey = _thin(w.reference[0], w.reference[1], error[0], error[1])
        ax.plot((rx + k * ex) * 1e6, (ry + k * ey) * 1e6, "-", color="tab:blue", lw=0.8,
                label=f"reference + {k:g} x error")
        ax.plot(rx * 1e6, ry * 1e6, "--", color="tab:red", lw=1.2, label="reference")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(("" if _is_paper_circle(a) else "smaller circle: ") + _circle_name(a) + f", {_mode(a)}", fontsize=9)
        ax.set_xlabel("X (um)")
        ax.set_ylabel("Y (um)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="center", fontsize=8, frameon=False)   # inside the circle: nothing is drawn there
        ax.text(0.5, 0.62, f"max contour error {a.contour.max*1e9:.1f} nm", transform=ax.transAxes,
                ha="center", va="center", fontsize=8, color="0.3")
    for ax in list(axes.flat)[len(circles):]:
        ax.axis("off")
    fig.suptitle(f"Fig. 26: circular contouring, {'/'.join(sorted({_mode(a) for a in circles}))} "
                 "(error magnified k times about the reference, k in each legend)")
    fig.tight_layout()
    out.save(fig, out.unique("fig26_circles"))
    _circle_errors(out, circles, [a for a in analyses if a.kind == "circle" and a.window is None])


def _error_values(a: GoalAnalysis):
    return [max(a.tracking[0].mte, a.tracking[1].mte), math.hypot(a.tracking[0].rmste, a.tracking[1].rmste),
            a.contour.max, a.contour.rms]


ERROR_NAMES = ("MTE (worse axis)", "RMSTE (both axes)", "max contour error", "rms contour error")
ERROR_STYLES = ("o-", "s-", "^--", "v--")


def _circle_errors(out: _Writer, circles: List[GoalAnalysis], not_run: List[GoalAnalysis]) -> None:
    """Fig. 27: the paper's 10 um circles against speed; circles of another radius (and so another
    frequency: what the 0-10 V range allowed) in their own panel, each named by radius and frequency."""
    paper_circles = [a for a in circles if _is_paper_circle(a)]
    others = [a for a in circles if not _is_paper_circle(a)]
    panels = int(bool(paper_circles)) + int(bool(others))
    fig, axes = plt.subplots(1, panels, figsize=(6.0 * panels, 4.6), squeeze=False)
    axes = list(axes.flat)
    if paper_circles:
        ax = axes.pop(0)
        top = 0.0
        # one curve set per controller (FF+FB; ILC, the learned circles, hollow markers) so speeds do not interleave
        for controller in sorted({_mode(a) for a in paper_circles}, key=lambda c: CONTROLLER_ORDER.get(c, 9)):
            runs = [a for a in paper_circles if _mode(a) == controller]
            speeds = [circle_speed(a.record.goal) * 1e6 for a in runs]
            values = np.array([_error_values(a) for a in runs]) * 1e9
            top = max(top, float(np.max(values)))
            hollow = {"markerfacecolor": "none", "alpha": 0.8} if controller == "ILC" else {}
            for column, (name, style) in enumerate(zip(ERROR_NAMES, ERROR_STYLES)):
                ax.plot(speeds, values[:, column], style, color=f"C{column}", label=f"{name}, {controller}", **hollow)
        skipped = sorted({circle_speed(a.record.goal) * 1e6 for a in not_run if _is_paper_circle(a)})
        if skipped:
            ax.text(0.02, 0.97, "not run at r = 10 um (outside 0-10 V): "
                    + ", ".join(f"{s:.1f}" for s in skipped) + " um/s", transform=ax.transAxes,
                    va="top", fontsize=8)
        ax.set_xlabel("tangential speed (um/s)")
        ax.set_ylabel("error (nm)")
        # headroom above the curves for the legend (two columns under the note): inside the data it hid the ILC
        # curves, which lie along the bottom
        ax.set_ylim(bottom=0.0, top=1.9 * top)
        ax.set_title(f"Fig. 27: r = {paper.CIRCLE_RADIUS*1e6:g} um circles against speed", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.92), ncol=2, fontsize=8)
    if others:
        ax = axes.pop(0)
        values = np.array([_error_values(a) for a in others]) * 1e9
        positions = np.arange(len(others))
        width = 0.2
        for column, name in enumerate(ERROR_NAMES):
            ax.bar(positions + (column - 1.5) * width, values[:, column], width, label=name)
        ax.set_xticks(positions)
        ax.set_xticklabels([_circle_name(a).replace(", ", "\n", 1).replace(" (", "\n(") for a in others],
                           fontsize=8)
        ax.set_ylabel("error (nm)")
        ax.set_title("smaller circles where r = 10 um needs more than 0-10 V\n(other radius and frequency: "
                     "not points of the speed curve)", fontsize=10)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    out.save(fig, out.unique("fig27_circle_errors"))
