"""Figures of the estimator comparison: trajectories, errors over time, network activity, the
grid-Kalman fusion's heading-offset and DVL-scale estimates.

Rendering uses :class:`matplotlib.figure.Figure` with the Agg canvas directly: no pyplot,
no global backend selection, no display needed, and no figure stays registered anywhere
after a function returns. Every function creates the parent folders of `path`, renders into
a temporary file beside it that is renamed into place (a failed write leaves any previous
figure as it was), and returns the path written (str).

Positions are world ENU metres (x east, y north); times are seconds. Inputs holding NaN/Inf
raise ValueError naming the input (a broken estimate must not be drawn as a silent gap).

Estimators have fixed colours (see :data:`ESTIMATOR_STYLES`), so figures of different
scenarios read alike: grid cells blue, EKF red, dead reckoning green, reference dashed black.
"""
from __future__ import annotations

import importlib.util
import math
import os
import textwrap
import warnings
from typing import Mapping, Optional, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from .outputs import atomic_path, display_path

#: name -> (legend label, colour) of the estimators; keys as in the metrics document.
ESTIMATOR_STYLES = {
    "grid": ("grid cells", "#1f77b4"),
    "ekf": ("EKF", "#d62728"),
    "dead_reckoning": ("dead reckoning", "#2ca02c"),
    "fusion": ("grid-Kalman fusion", "#9467bd"),
    "smoothed": ("smoother (RTS)", "#17becf"),
}
#: Position fixes on the trajectory plot: category -> (legend label, marker, colour, size pt).
FIX_STYLES = {
    "accepted": ("fix accepted", "D", "#000000", 6.5),
    "rejected": ("fix rejected", "X", "#d62728", 8.0),
    "not used": ("fix not used", "P", "0.45", 7.0),
    "withheld": ("fix withheld (reference)", "^", "#ff7f0e", 3.5),
}
#: Line style of each estimator's path (width pt, dash pattern, zorder): overlapping paths stay
#: visible, the wide solid ones underneath, the thin dashed ones on top.
ESTIMATOR_LINES = {
    "grid": (3.2, "-", 3.1),
    "ekf": (1.3, (0, (5, 2)), 3.5),
    "dead_reckoning": (1.6, "-", 3.0),
    "fusion": (1.8, (0, (8, 2, 1.5, 2)), 3.3),
    "smoothed": (1.3, (0, (1.2, 1.6)), 3.7),
}
#: Rug of fix times on the time-series plots: kind -> (colour, height in axes fraction, width pt,
#: alpha); the ticks stand on the bottom edge of the axes.
FIX_RUG_STYLES = {"used": ("0.1", 0.05, 1.1, 0.9), "withheld": ("#ff7f0e", 0.022, 0.4, 0.3)}
FIX_RUG_COLOURS = {k: v[0] for k, v in FIX_RUG_STYLES.items()}
#: Percentiles of each path that set the trajectory plot's limits (outliers stay out of view).
ROBUST_PERCENTILES = (0.5, 99.5)
#: Colours for series whose names are not estimators, in order of appearance.
OTHER_COLOURS = ("#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
#: Reference (truth) line style.
REFERENCE_COLOUR = "black"
#: Height / width of the twisted-torus sheet (x in [0, 1), y in [0, sqrt(3)/2)).
SHEET_HEIGHT = math.sqrt(3.0) / 2.0

_ALIASES = {
    "grid": "grid", "grid_cells": "grid", "grid_cell": "grid", "gridcells": "grid",
    "ekf": "ekf",
    "dead_reckoning": "dead_reckoning", "dr": "dead_reckoning", "deadreckoning": "dead_reckoning",
    "fusion": "fusion", "grid_kalman_fusion": "fusion",
    "smoothed": "smoothed", "smoother": "smoothed", "rts": "smoothed",
}
_DPI = 110


# --------------------------------------------------------------------------- helpers
def _text(text) -> str:
    """Text safe to draw: bytes of a file name that are not UTF-8 (surrogate escapes, which
    the font renderer rejects) are shown as \\xNN."""
    return display_path(str(text))


def _canonical(name: str) -> str:
    return str(name).strip().lower().replace("-", "_").replace(" ", "_")


def estimator_key(name: str) -> Optional[str]:
    """The estimator key ("grid", "ekf", "dead_reckoning") a series name refers to, or None.

    Accepts the document keys and common spellings ("grid cells", "DR", "dead-reckoning").
    A comparison name such as "grid vs dead reckoning" maps to its first estimator.
    """
    key = _canonical(name)
    if key in _ALIASES:
        return _ALIASES[key]
    head = key.split("_vs_")[0]
    return _ALIASES.get(head) if head != key else None


def _styles(names: Sequence[str]) -> dict:
    """name -> (label, colour): estimators get their fixed style, others the next free colour."""
    out = {}
    others = iter(OTHER_COLOURS * (1 + len(names) // len(OTHER_COLOURS)))
    for name in names:
        key = _canonical(name)
        if key in _ALIASES:
            out[name] = ESTIMATOR_STYLES[_ALIASES[key]]
        elif estimator_key(name) is not None:
            out[name] = (str(name), ESTIMATOR_STYLES[estimator_key(name)][1])
        else:
            out[name] = (str(name), next(others))
    return out


def _finite(name: str, values, shape_desc: str, ndim: int) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != ndim:
        raise ValueError(f"{name} must have shape {shape_desc}, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty; at least 1 sample is required")
    bad = np.flatnonzero(~np.isfinite(arr.reshape(len(arr), -1)).all(axis=1))
    if bad.size:
        raise ValueError(f"{name} contains NaN/Inf at index {int(bad[0])} "
                         f"({bad.size} of {len(arr)} samples); values must be finite")
    return arr


def _xy(name: str, values, n: Optional[int] = None) -> np.ndarray:
    xy = _finite(name, values, "(n, 2) [m]", 2)
    if xy.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2) [m], got shape {xy.shape}")
    if n is not None and len(xy) != n:
        raise ValueError(f"{name} has {len(xy)} rows but its times have {n} samples")
    return xy


def _new_figure(width_in: float, height_in: float, layout: str = "constrained") -> Figure:
    fig = Figure(figsize=(width_in, height_in), dpi=_DPI,
                 layout=None if layout == "none" else layout)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path, *, tight: bool = False) -> str:
    path = os.fspath(path)
    try:
        with atomic_path(path) as tmp:  # a failed write leaves any previous figure as it was
            if tight:
                fig.savefig(tmp, format="png", dpi=_DPI, bbox_inches="tight", pad_inches=0.08)
            else:
                fig.savefig(tmp, format="png", dpi=_DPI)
    finally:
        fig.clear()  # release artists now; the Figure is not registered with pyplot
    return path


def _check_tank(tank) -> tuple:
    try:
        xmin, xmax, ymin, ymax = (float(v) for v in tank)
    except (TypeError, ValueError):
        raise ValueError(f"tank must be (xmin, xmax, ymin, ymax) in metres, got {tank!r}") from None
    if not all(math.isfinite(v) for v in (xmin, xmax, ymin, ymax)) or xmin >= xmax or ymin >= ymax:
        raise ValueError("tank must be finite (xmin, xmax, ymin, ymax) [m] with xmin < xmax and "
                         f"ymin < ymax, got {tank!r}")
    return xmin, xmax, ymin, ymax


def _wrap(title, width: int) -> str:
    """Title text safe to draw, wrapped at `width` characters so that it fits the figure."""
    return "\n".join(textwrap.wrap(_text(title), width)) or _text(title)


def _line_style(name: str) -> tuple:
    """(width pt, dash pattern, zorder) of a path: estimators by ESTIMATOR_LINES, others thin solid."""
    key = estimator_key(name)
    return ESTIMATOR_LINES.get(key, (1.4, "-", 3.2)) if key else (1.4, "-", 3.2)


def _break_jumps(xy: np.ndarray) -> tuple:
    """(rows to draw, number of jumps): a step much longer than the path's usual step (an EKF's
    re-localisation, a reset) is not drawn as a straight line across the figure: a NaN row
    between its ends breaks the line there (drawing only; the estimate is unchanged)."""
    if len(xy) < 3:
        return xy, 0
    step = np.hypot(*np.diff(xy, axis=0).T)
    moving = step[step > 0]
    if not moving.size:
        return xy, 0
    span = float(np.max(np.ptp(xy, axis=0)))
    jump = step > max(25.0 * float(np.median(moving)), 0.05 * span, 1e-9)
    if not np.any(jump):
        return xy, 0
    at = np.flatnonzero(jump) + 1
    return np.insert(xy, at, np.nan, axis=0), int(at.size)


def _robust_limits(paths, pad: float = 0.06) -> tuple:
    """((x0, x1), (y0, y1)) m: the union over paths of each one's ROBUST_PERCENTILES range,
    padded, the shorter side widened to half the longer one; a few outlying samples (a jump,
    a wild fix) do not set the view."""
    lo = np.min([np.percentile(p, ROBUST_PERCENTILES[0], axis=0) for p in paths], axis=0)
    hi = np.max([np.percentile(p, ROBUST_PERCENTILES[1], axis=0) for p in paths], axis=0)
    size = max(float(np.max(hi - lo)), 1.0)
    lo, hi = lo - pad * size, hi + pad * size
    # Neither side under half the other: the equal-aspect axes box stays a readable shape.
    half = 0.5 * np.maximum(hi - lo, 0.5 * (size + 2 * pad * size))
    mid = 0.5 * (lo + hi)
    return tuple((float(m - h), float(m + h)) for m, h in zip(mid, half))


# --------------------------------------------------------------------------- trajectories
def plot_trajectories(path, t_ref, xy_ref, estimates: Mapping[str, np.ndarray], tank=None,
                      title: str = "", *, reference_label: str = "truth",
                      fixes: Optional[Mapping[str, np.ndarray]] = None, fixes_by: str = "") -> str:
    """Top view of the reference and the estimated paths, equal aspect.

    t_ref: (k,) s and xy_ref: (k, 2) m world ENU, or both None when there is no reference
    (t_ref is only checked against xy_ref). estimates: name -> (n, 2) m; names "grid",
    "ekf", "dead_reckoning" (or "grid cells", "EKF", "DR" ...) get their fixed colours.
    tank: optional (xmin, xmax, ymin, ymax) m drawn as a grey rectangle.
    fixes: optional category ("accepted", "rejected", "not used", "withheld"; see FIX_STYLES)
    -> (m, 2) m positions of position fixes, drawn as markers under the paths; fixes_by names
    the estimator whose decisions the categories are (legend). Start of every path: circle;
    end: square. Returns `path`.
    """
    if (t_ref is None) != (xy_ref is None):
        raise ValueError("t_ref and xy_ref must be given together (or both None)")
    ref = None
    if xy_ref is not None:
        t_ref = _finite("t_ref", t_ref, "(k,) [s]", 1)
        ref = _xy("xy_ref", xy_ref, n=len(t_ref))
    if not estimates and ref is None:
        raise ValueError("nothing to plot: estimates is empty and there is no reference")
    series = {name: _xy(f"estimates[{name!r}]", xy) for name, xy in estimates.items()}
    styles = _styles(list(series))
    marks = {}
    for category, xy in (fixes or {}).items():
        if category not in FIX_STYLES:
            raise ValueError(f"fixes[{category!r}]: unknown category; accepted: {', '.join(FIX_STYLES)}")
        arr = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(arr):
            marks[category] = _xy(f"fixes[{category!r}]", arr)

    lines = {name: _break_jumps(xy) for name, xy in series.items()}
    paths = list(series.values()) + ([ref] if ref is not None else [])
    (x0, x1), (y0, y1) = _robust_limits(paths)
    aspect = (y1 - y0) / (x1 - x0)  # in [0.5, 2]: a wide view gets a lower figure
    fig = _new_figure(7.5, min(6.0, max(4.2, 4.6 * aspect + 1.2)))
    ax = fig.add_subplot()
    outside = 0
    for category in ("withheld", "not used", "accepted", "rejected"):  # the rarer on top
        if category not in marks:
            continue
        xy = marks[category]
        label, marker, colour, size = FIX_STYLES[category]
        if fixes_by and category in ("accepted", "rejected", "not used"):
            label += f" ({fixes_by})"
        # Fixes beyond the view are drawn on its edge (the same marker, hollow).
        clamped = np.column_stack([np.clip(xy[:, 0], x0, x1), np.clip(xy[:, 1], y0, y1)])
        beyond = np.any(clamped != xy, axis=1)
        outside += int(np.count_nonzero(beyond))
        rare = category != "withheld"
        ax.plot(clamped[~beyond, 0], clamped[~beyond, 1], linestyle="", marker=marker, color=colour,
                markersize=size, markeredgecolor="white" if rare else colour,
                markeredgewidth=0.7 if rare else 0.0, alpha=0.95 if rare else 0.45,
                label=_text(f"{label} [{len(xy)}]"), zorder=7 if rare else 2)
        if np.any(beyond):
            ax.plot(clamped[beyond, 0], clamped[beyond, 1], linestyle="", marker=marker,
                    markerfacecolor="none", markeredgecolor=colour, markersize=size,
                    markeredgewidth=1.0, clip_on=False, zorder=7)
    if tank is not None:
        xmin, xmax, ymin, ymax = _check_tank(tank)
        ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, fill=False,
                               edgecolor="0.45", linewidth=1.5, label="tank", zorder=1))
    if ref is not None:
        ax.plot(ref[:, 0], ref[:, 1], linestyle="--", color=REFERENCE_COLOUR, linewidth=1.6,
                label=_text(reference_label), zorder=4)
        ax.plot(*ref[0], marker="o", color=REFERENCE_COLOUR, markersize=7, zorder=5)
        ax.plot(*ref[-1], marker="s", color=REFERENCE_COLOUR, markersize=7, zorder=5)
    for name, xy in series.items():
        label, colour = styles[name]
        width, dashes, z = _line_style(name)
        drawn, jumps = lines[name]
        if jumps:
            label += f" ({jumps} jump{'s' if jumps > 1 else ''} not joined)"
        ax.plot(drawn[:, 0], drawn[:, 1], color=colour, linewidth=width, linestyle=dashes,
                label=_text(label), zorder=z, gid=f"path:{name}")
        ax.plot(*xy[0], marker="o", color=colour, markeredgecolor="white", markersize=7, zorder=6)
        ax.plot(*xy[-1], marker="s", color=colour, markeredgecolor="white", markersize=7, zorder=6)
    handles, _ = ax.get_legend_handles_labels()
    handles += [Line2D([], [], marker="o", linestyle="", color="0.35", label="start"),
                Line2D([], [], marker="s", linestyle="", color="0.35", label="end")]
    if outside:
        handles.append(Line2D([], [], marker="o", linestyle="", markerfacecolor="none",
                              markeredgecolor="0.35", label=f"fix beyond the view, at its edge [{outside}]"))
    # A figure legend "outside": the layout engine makes room for it (an axes legend placed
    # beside the axes could run off the figure's right edge).
    fig.legend(handles=handles, loc="outside center right", frameon=False, fontsize=9)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal", adjustable="box")  # the limits stay exact: edge markers are on the edge
    ax.set_xlabel("x (east) [m]")
    ax.set_ylabel("y (north) [m]")
    ax.grid(True, color="0.9", linewidth=0.8)
    ax.set_axisbelow(True)
    if title:
        # A figure title (centred on the figure, wrapped), not an axes title: the legend to the
        # right of the axes would push an axes title off the figure's left edge.
        fig.suptitle(_wrap(title, 84), fontsize=11)
    return _save(fig, path, tight=True)  # crops the margin an equal-aspect axes box leaves


# --------------------------------------------------------------------------- time series
def _time_series(name: str, t, values: Mapping) -> dict:
    """name -> (t_i, v_i); a value may be (n,) on the common `t` or a (t_i, v_i) pair."""
    common = None if t is None else _finite("t", t, "(n,) [s]", 1)
    out = {}
    for key, value in values.items():
        if isinstance(value, tuple) and len(value) == 2:
            ti = _finite(f"{name}[{key!r}] times", value[0], "(n,) [s]", 1)
            vi = _finite(f"{name}[{key!r}]", value[1], "(n,)", 1)
        else:
            if common is None:
                raise ValueError(f"{name}[{key!r}] is a bare array but t is None; pass t or "
                                 "a (t, values) pair")
            ti = common
            vi = _finite(f"{name}[{key!r}]", value, "(n,)", 1)
        if len(ti) != len(vi):
            raise ValueError(f"{name}[{key!r}] has {len(vi)} samples but its times have {len(ti)}")
        out[key] = (ti, vi)
    if not out:
        raise ValueError(f"{name} is empty; give at least one series")
    return out


def _fix_rug(ax, fix_times, span=None) -> list:
    """Thin ticks standing on the bottom edge of ax at the fix times ({"used"|"withheld": (m,) s},
    styles FIX_RUG_STYLES; used fixes taller, darker and on top of the many withheld ones);
    legend handles. span: (t0, t1) s, the x limits the ticks must not stretch (ticks outside
    are not drawn); the x limits are kept as they were."""
    handles = []
    xlim = ax.get_xlim()
    for kind in sorted(fix_times or {}, key=lambda k: k == "used"):  # used fixes drawn last
        ti = np.asarray(fix_times[kind], dtype=float).reshape(-1)
        ti = ti[np.isfinite(ti)]
        if span is not None:
            ti = ti[(ti >= span[0]) & (ti <= span[1])]
        if not ti.size:
            continue
        colour, height, width, alpha = FIX_RUG_STYLES.get(kind, FIX_RUG_STYLES["used"])
        ax.vlines(ti, 0.0, height, transform=ax.get_xaxis_transform(), colors=colour,
                  linewidth=width, alpha=alpha, zorder=4 if kind == "used" else 1,
                  gid=f"fix rug:{kind}")
        handles.append(Line2D([], [], color=colour, linewidth=max(width, 1.0), alpha=max(alpha, 0.6),
                              label=f"fix times ({kind}) [{ti.size}]"))
    ax.set_xlim(xlim)
    return handles


def _from_start(t0) -> tuple:
    """(offset s, x-axis label): times are drawn as t - t0, in seconds from the start, when t0 is given."""
    if t0 is None:
        return 0.0, "time [s]"
    t0 = float(t0)
    if not math.isfinite(t0):
        raise ValueError(f"t0 must be a finite time [s], got {t0!r}")
    return t0, "time from start [s]"


def _shift_fix_times(fix_times, t0: float):
    return None if fix_times is None else {k: np.asarray(v, dtype=float) - t0 for k, v in fix_times.items()}


def _plot_series(path, series: dict, ylabel: str, title: str, distance_m, fix_times=None,
                 clip_spikes: bool = False, t0=None, envelopes: Optional[dict] = None,
                 cdf_label: str = "") -> str:
    styles = _styles(list(series))
    offset, xlabel = _from_start(t0)
    fix_times = _shift_fix_times(fix_times, offset)
    if cdf_label:
        fig = _new_figure(10.0, 4.4)
        ax, cdf_ax = fig.subplots(1, 2, width_ratios=(3.0, 1.15))
    else:
        fig = _new_figure(8.0, 4.2)
        ax, cdf_ax = fig.add_subplot(), None
    for key, (ti, vi) in series.items():
        label, colour = styles[key]
        width, dashes, z = _line_style(key)
        ax.plot(ti - offset, vi, color=colour, linewidth=min(width, 2.4), linestyle=dashes,
                label=_text(label), zorder=z, gid=f"series:{key}")
    for key, (ti, vi) in (envelopes or {}).items():
        ax.plot(ti - offset, vi, color=styles[key][1], linewidth=0.9, linestyle=(0, (1, 1.5)),
                alpha=0.85, zorder=2, gid=f"2-sigma:{key}")
    t_lo = min(float(ti[0]) for ti, _ in series.values()) - offset
    t_hi = max(float(ti[-1]) for ti, _ in series.values()) - offset
    if t_hi > t_lo:
        ax.set_xlim(t_lo, t_hi)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0.0)
    top = None
    if clip_spikes:
        values = np.concatenate([vi for _, vi in series.values()])
        p99, peak = float(np.percentile(values, 99)), float(np.max(values))
        if peak > 2.5 * p99 > 0:  # a few outliers would squash the rest into the bottom strip
            top = 1.6 * p99
            ax.set_ylim(0.0, top)
            above = int(np.count_nonzero(values > top))
            ax.text(0.99, 0.97, f"{above} values above {top:.3g} (largest {peak:.3g}) not shown",
                    transform=ax.transAxes, ha="right", va="top", fontsize=8, color="0.3",
                    bbox=dict(facecolor="white", edgecolor="0.8", alpha=0.85, boxstyle="round,pad=0.2"))
    if envelopes and top is None:  # a 2-sigma envelope far above the errors must not squash them
        values = np.concatenate([vi for _, vi in series.values()])
        ax.set_ylim(0.0, 1.08 * max(float(np.max(values)), 1e-9))
    if cdf_ax is not None:
        _cdf_panel(cdf_ax, series, styles, cdf_label, top)
    ax.grid(True, color="0.9", linewidth=0.8)
    handles, _ = ax.get_legend_handles_labels()
    if envelopes:
        handles.append(Line2D([], [], color="0.3", linewidth=0.9, linestyle=(0, (1, 1.5)),
                              label="2-sigma of each (its covariance)"))
    handles += _fix_rug(ax, fix_times, span=ax.get_xlim())
    # Legend in a row above the axes: never hides data, and needs no costly loc="best".
    if cdf_ax is None:
        ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=min(len(handles), 3),
                  frameon=False, borderaxespad=0.0, fontsize=9)
    else:  # one legend below both panels (the figure title is above)
        fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 4),
                   frameon=False, fontsize=9)
    if distance_m is not None:
        d = float(distance_m)
        if not math.isfinite(d) or d <= 0.0:
            raise ValueError(f"distance_m must be a finite number > 0 [m], got {distance_m!r}")
        right = ax.secondary_yaxis("right", functions=(lambda m: 100.0 * m / d,
                                                       lambda p: p * d / 100.0))
        right.set_ylabel(f"[% of distance travelled, {d:.4g} m]")
    if title:
        fig.suptitle(_text(title))
    return _save(fig, path)


def _cdf_panel(ax, series: dict, styles: dict, xlabel: str, top) -> None:
    """Empirical CDF of each series' values (fraction of samples at or below a value), with the
    median and 95th percentile marked and written in the legend."""
    for key, (_, vi) in series.items():
        label, colour = styles[key]
        v = np.sort(vi)
        frac = np.arange(1, len(v) + 1) / len(v)
        p50, p95 = np.percentile(vi, (50, 95))
        ax.step(v, frac, where="post", color=colour, linewidth=1.3, zorder=3,
                label=f"p50 {p50:.3g}, p95 {p95:.3g}")
        ax.plot([p50, p95], [0.5, 0.95], linestyle="", marker="o", markersize=3.5, color=colour, zorder=4)
    for level in (0.5, 0.95):
        ax.axhline(level, color="0.6", linewidth=0.7, linestyle=":", zorder=1)
    ax.set_ylim(0.0, 1.0)
    ax.set_xlim(left=0.0, right=top)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("fraction of samples \u2264 value")
    ax.set_title("distribution", fontsize=10)
    ax.grid(True, color="0.9", linewidth=0.8)
    ax.legend(loc="lower right", fontsize=7, frameon=True, framealpha=0.85, handlelength=1.2,
              borderaxespad=0.3)


def plot_errors(path, t, errors: Mapping, title: str = "", *, distance_m=None, fix_times=None,
                ylabel: str = "position error [m]", clip_spikes: bool = False, t0=None,
                envelopes: Optional[Mapping] = None, cdf: bool = True) -> str:
    """Position error [m] against time [s], one line per estimator.

    t: (n,) s common times; errors: name -> (n,) m, or name -> (t_i, e_i) pair with its own
    times (then t may be None). distance_m: optional distance travelled [m] > 0, adds a
    right axis in % of it. fix_times: optional {"used": (m,) s, "withheld": (m,) s}, the times
    of position fixes, drawn as thin ticks standing on the bottom edge (used ones taller and
    darker); ticks outside the errors' time span are not drawn and never stretch the axis.
    envelopes: optional name (a key of errors) -> (n,) m on t or (t_i, s_i) pair: each
    estimator's 2-sigma radius from its own covariance, drawn dotted in its colour (the y axis
    follows the errors, not the envelopes). cdf: add a panel on the right with each error's
    empirical CDF, its median and 95th percentile marked and written in the legend.
    clip_spikes: where the largest error is over 2.5 x the 99th percentile (outliers of a
    reference of fixes), the axis ends at 1.6 x that percentile and a note says how many
    values lie above it. t0 (s): drawn as seconds from t0 (a log's stamps may be Unix times,
    which the axis would show as an offset "+1.4e9"). Returns
    `path`.
    """
    series = _time_series("errors", t, errors)
    env = None
    if envelopes:
        env = _time_series("envelopes", t, envelopes)
        unknown = sorted(set(env) - set(series), key=str)
        if unknown:
            raise ValueError(f"envelopes[{unknown[0]!r}] has no error series; accepted names: "
                             f"{', '.join(map(str, series))}")
        for key, (_, vi) in env.items():
            if np.any(vi < 0):
                raise ValueError(f"envelopes[{key!r}] must be >= 0 [m] (a 2-sigma radius)")
    return _plot_series(path, series, ylabel, title, distance_m, fix_times, clip_spikes, t0,
                        envelopes=env, cdf_label=ylabel if cdf else "")


def plot_differences(path, t, diffs: Mapping, title: str = "", *, distance_m=None, fix_times=None,
                     t0=None) -> str:
    """Distance [m] between two estimates against time [s] (the no-truth variant of
    :func:`plot_errors`, e.g. {"grid vs dead reckoning": ||grid - dr||}).

    t: (n,) s; diffs: name -> (n,) m (see :func:`gridnav.metrics.difference_norms`) or
    (t_i, d_i) pairs. A name starting with an estimator ("grid vs ...") takes its colour.
    distance_m: optional distance travelled [m] > 0, adds a right axis in % of it.
    fix_times, t0: as for :func:`plot_errors`.
    """
    return _plot_series(path, _time_series("diffs", t, diffs), "difference between estimates [m]",
                        title, distance_m, fix_times, t0=t0)


# --------------------------------------------------------------------------- fusion states
def plot_fusion_states(path, t, heading_offset, heading_offset_var, dvl_scale, dvl_scale_var,
                       title: str = "", *, fix_times=None, t0=None, smoothed_heading_offset=None,
                       true_heading_offset=None) -> str:
    """The grid-Kalman fusion's estimates over time, each with its +-1 sigma band: the heading
    offset (rad in, drawn in deg) and the relative DVL scale error (drawn in %), on two stacked
    axes sharing the time axis.

    t: (n,) s; heading_offset (n,) rad, heading_offset_var (n,) rad^2, dvl_scale (n,) (relative,
    0 = none), dvl_scale_var (n,); fix_times, t0: as for :func:`plot_errors`;
    smoothed_heading_offset (n,) rad: the smoother's, drawn beside the forward one;
    true_heading_offset: (n,) rad, the simulated truth of the heading offset
    (:func:`gridnav.sim.true_heading_offset`), drawn dashed over the estimate, or None. Returns `path`.
    """
    offset, xlabel = _from_start(t0)
    t = _finite("t", t, "(n,) [s]", 1) - offset
    fix_times = _shift_fix_times(fix_times, offset)
    smoothed = None
    if smoothed_heading_offset is not None:
        smoothed = _finite("smoothed_heading_offset", smoothed_heading_offset, "(n,)", 1)
        if len(smoothed) != len(t):
            raise ValueError(f"smoothed_heading_offset has {len(smoothed)} samples but t has {len(t)}")
    series = {}
    for name, value in (("heading_offset", heading_offset), ("heading_offset_var", heading_offset_var),
                        ("dvl_scale", dvl_scale), ("dvl_scale_var", dvl_scale_var)):
        arr = _finite(name, value, "(n,)", 1)
        if len(arr) != len(t):
            raise ValueError(f"{name} has {len(arr)} samples but t has {len(t)}")
        series[name] = arr
    for name in ("heading_offset_var", "dvl_scale_var"):
        if np.any(series[name] < 0):
            raise ValueError(f"{name} must be >= 0 (a variance)")
    truth = None
    if true_heading_offset is not None:
        truth = _finite("true_heading_offset", true_heading_offset, "(n,)", 1)
        if len(truth) != len(t):
            raise ValueError(f"true_heading_offset has {len(truth)} samples but t has {len(t)}")
        # Drawn next to the estimate: the same turn (the estimate is not wrapped).
        truth = series["heading_offset"] + np.angle(np.exp(1j * (truth - series["heading_offset"])))
    colour = ESTIMATOR_STYLES["fusion"][1]
    fig = _new_figure(8.0, 5.4)
    axes = fig.subplots(2, 1, sharex=True)
    rows = ((axes[0], np.degrees(series["heading_offset"]), np.degrees(np.sqrt(series["heading_offset_var"])),
             "heading offset [deg]", "heading offset (added to the AHRS yaw)"),
            (axes[1], 100.0 * series["dvl_scale"], 100.0 * np.sqrt(series["dvl_scale_var"]),
             "DVL scale error [%]", "DVL scale error"))
    handles = []
    for ax, value, sigma, ylabel, label in rows:
        ax.fill_between(t, value - sigma, value + sigma, color=colour, alpha=0.22, linewidth=0)
        ax.plot(t, value, color=colour, linewidth=1.4)
        if truth is not None and ax is axes[0]:
            ax.plot(t, np.degrees(truth), color="k", linestyle="--", linewidth=1.1)
        ax.axhline(0.0, color="0.6", linewidth=0.8, zorder=0)
        ax.set_ylabel(ylabel)
        ax.grid(True, color="0.9", linewidth=0.8)
        # The band at the start is the prior (30 deg by default): keep the estimate readable.
        settled = sigma[len(sigma) // 10:] if len(sigma) > 10 else sigma
        span = max(float(np.max(np.abs(value))), 3.0 * float(np.median(settled)), 1e-6)
        if truth is not None and ax is axes[0]:
            span = max(span, float(np.max(np.abs(np.degrees(truth)))))
        ax.set_ylim(-1.3 * span, 1.3 * span)
        ax.set_xlim(float(t[0]), float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1.0)
        rug = _fix_rug(ax, fix_times, span=ax.get_xlim())
        handles = handles or rug
    smooth_colour = ESTIMATOR_STYLES["smoothed"][1]
    if smoothed is not None:
        axes[0].plot(t, np.degrees(smoothed), color=smooth_colour, linewidth=1.2, linestyle="-.")
    handles = ([Line2D([], [], color=colour, linewidth=1.4, label="estimate"),
                Rectangle((0, 0), 1, 1, facecolor=colour, alpha=0.22, label="\u00b11 sigma")]
               + ([Line2D([], [], color=smooth_colour, linewidth=1.2, linestyle="-.", label="smoothed")]
                  if smoothed is not None else [])
               + ([Line2D([], [], color="k", linestyle="--", linewidth=1.1, label="heading offset: simulated truth")]
                  if truth is not None else []) + handles)
    # One legend above the axes: never hides data.
    axes[0].legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.01),
                   ncol=len(handles) if truth is None and smoothed is None else 3, frameon=False,
                   borderaxespad=0.0, fontsize=9)
    axes[1].set_xlabel(xlabel)
    if title:
        fig.suptitle(_text(title))
    return _save(fig, path)


# --------------------------------------------------------------------------- activity
class _Sheet:
    """How activity frames map to the picture: an (ny, nx) image or cells at sheet positions."""

    def __init__(self, activities, cell_xy):
        act = np.asarray(activities, dtype=float)
        if cell_xy is None:
            if act.ndim != 3:
                raise ValueError("activities must have shape (k, ny, nx) when cell_xy is not "
                                 f"given, got shape {act.shape}")
            self.cell_xy = None
        else:
            cells = _xy("cell_xy", cell_xy)
            if act.ndim == 3:
                if act.shape[1] * act.shape[2] != len(cells):
                    raise ValueError(f"activities of shape {act.shape} hold "
                                     f"{act.shape[1] * act.shape[2]} cells per frame but cell_xy "
                                     f"has {len(cells)} rows")
            elif act.ndim == 2:
                if act.shape[1] != len(cells):
                    raise ValueError(f"activities of shape {act.shape} hold {act.shape[1]} cells "
                                     f"per frame but cell_xy has {len(cells)} rows")
            else:
                raise ValueError("activities must have shape (k, ny, nx) or (k, N) with cell_xy, "
                                 f"got shape {act.shape}")
            self.cell_xy = cells
        if act.shape[0] == 0 or act.size == 0:
            raise ValueError(f"activities is empty (shape {act.shape}); at least 1 frame needed")
        self.activities = _finite("activities", act, "(k, ny, nx)", act.ndim)
        lo, hi = float(self.activities.min()), float(self.activities.max())
        if hi <= lo:  # a uniform activity still needs a valid colour scale
            lo, hi = lo - 0.5, hi + 0.5
        self.norm = Normalize(vmin=lo, vmax=hi)
        if self.cell_xy is not None:
            span = np.ptp(self.cell_xy, axis=0)
            area = max(span[0], 1e-12) * max(span[1], 1e-12)
            n = len(self.cell_xy)
            self.spacing = math.sqrt(area / n) if n > 1 else 1.0
            pad = 0.5 * self.spacing
            self.xlim = (self.cell_xy[:, 0].min() - pad, self.cell_xy[:, 0].max() + pad)
            self.ylim = (self.cell_xy[:, 1].min() - pad, self.cell_xy[:, 1].max() + pad)
        else:
            ny, nx = self.activities.shape[1:]
            self.xlim = (-0.5, nx - 0.5)
            self.ylim = (-0.5, ny - 0.5)

    @property
    def aspect_ratio(self) -> float:
        """Height / width of one panel's data area."""
        return (self.ylim[1] - self.ylim[0]) / (self.xlim[1] - self.xlim[0])

    def draw(self, ax, frame: np.ndarray, cmap: str):
        if self.cell_xy is None:
            artist = ax.imshow(frame, origin="lower", cmap=cmap, norm=self.norm,
                               interpolation="nearest", extent=(*self.xlim, *self.ylim))
            ax.set_xlabel("column ix")
            ax.set_ylabel("row iy")
        else:
            artist = ax.scatter(self.cell_xy[:, 0], self.cell_xy[:, 1], c=frame.reshape(-1),
                                cmap=cmap, norm=self.norm, marker="s", s=4.0, linewidths=0)
            ax.set_xlabel("sheet x")
            ax.set_ylabel("sheet y")
        ax.set_xlim(*self.xlim)
        ax.set_ylim(*self.ylim)
        ax.set_aspect("equal", adjustable="box")
        return artist

    def fit_markers(self, artist, panel_width_in: float) -> None:
        """Size the cell squares so neighbours touch, for a data area `panel_width_in` wide."""
        if self.cell_xy is None:
            return
        pt_per_unit = panel_width_in * 72.0 / (self.xlim[1] - self.xlim[0])
        artist.set_sizes([(1.05 * self.spacing * pt_per_unit) ** 2])


def _panel_grid(sheet: _Sheet, k: int, title: str, panel_w: float):
    """Figure with k equal-aspect panels (up to 4 per row) and a colour-bar axis, laid out by
    hand: panel sizes are exact (the cell markers depend on them) and no layout engine runs.
    Returns (fig, axes (k,), colour-bar axes, ncols)."""
    nrows = math.ceil(k / 4)
    ncols = math.ceil(k / nrows)
    panel_h = panel_w * sheet.aspect_ratio
    left, right, bottom = 0.65, 1.05, 0.55           # inches: tick labels, colour bar, x label
    gap_x = 0.15
    # Between rows: the panel titles, plus x tick labels where the last row is incomplete.
    gap_y = 0.75 if k % ncols else 0.35
    top = 0.35 + (0.35 if title else 0.0)            # panel title (+ figure title)
    width = left + ncols * panel_w + (ncols - 1) * gap_x + right
    height = bottom + nrows * panel_h + (nrows - 1) * gap_y + top
    fig = _new_figure(width, height, layout="none")
    axes = []
    for i in range(k):
        row, col = divmod(i, ncols)
        x0 = left + col * (panel_w + gap_x)
        y0 = height - top - (row + 1) * panel_h - row * gap_y
        share = axes[0] if axes else None
        axes.append(fig.add_axes((x0 / width, y0 / height, panel_w / width, panel_h / height),
                                 sharex=share, sharey=share))
    block_h = nrows * panel_h + (nrows - 1) * gap_y
    cax = fig.add_axes(((width - right + 0.2) / width, (bottom + 0.05 * block_h) / height,
                        0.15 / width, 0.9 * block_h / height))
    if title:
        fig.suptitle(_text(title), y=1.0 - 0.08 / height, va="top")
    return fig, axes, cax, ncols


def _time_formatter(times: np.ndarray):
    """Panel label of a frame time, with one number of decimals for all frames."""
    span = float(np.max(np.abs(times)))
    decimals = 1 if span >= 10.0 else 2
    return lambda t: f"t = {t:.{decimals}f} s"


def _frames(times, activities, cell_xy):
    sheet = _Sheet(activities, cell_xy)
    times = _finite("times", times, "(k,) [s]", 1)
    if len(times) != len(sheet.activities):
        raise ValueError(f"times has {len(times)} entries but activities has "
                         f"{len(sheet.activities)} frames")
    return times, sheet


def plot_activity_snapshots(path, times, activities, cell_xy=None, title: str = "", *,
                            cmap: str = "viridis") -> str:
    """Network activity on the neural sheet at several moments: one panel per frame, a shared
    colour scale and one colour bar.

    times: (k,) s, the moment of each frame (panel titles). activities: (k, ny, nx), cell
    (iy, ix) at row iy, column ix; or (k, N) when cell_xy is given.
    Without cell_xy each frame is drawn as an image of the ny x nx array (column ix to the
    right, row iy upwards, square pixels: array layout, not sheet geometry).
    With cell_xy: (N, 2) sheet positions (x in [0, 1), y in [0, sqrt(3)/2) on the twisted
    torus), row i of cell_xy is cell i of a frame flattened row-major (i = iy * nx + ix);
    cells are drawn as squares at their true positions, equal aspect.
    Activity units are those of the network state (arbitrary). Returns `path`.
    """
    times, sheet = _frames(times, activities, cell_xy)
    k = len(times)
    panel_w = 2.5
    fig, axes, cax, ncols = _panel_grid(sheet, k, title, panel_w)
    label = _time_formatter(times)
    artist = None
    for i, ax in enumerate(axes):
        artist = sheet.draw(ax, sheet.activities[i], cmap)
        sheet.fit_markers(artist, panel_w)
        ax.set_title(label(times[i]), fontsize=10)
        if i % ncols:  # inner column: the left panel carries the y axis
            ax.set_ylabel("")
            ax.yaxis.set_tick_params(labelleft=False)
        if i + ncols < k:  # a panel below carries the x axis
            ax.set_xlabel("")
            ax.xaxis.set_tick_params(labelbottom=False)
    fig.colorbar(artist, cax=cax, label="activity [a.u.]")
    return _save(fig, path, tight=True)


def animate_activity(path, times, activities, cell_xy=None, title: str = "", *,
                     fps: float = 8.0, cmap: str = "viridis") -> Optional[str]:
    """Animated GIF of the activity frames (same inputs and drawing as
    :func:`plot_activity_snapshots`, one frame per entry of `times`), written with
    matplotlib's PillowWriter.

    Returns `path`, or None (with a RuntimeWarning saying so) when Pillow is not installed.
    """
    try:
        fps_value = float(fps)
    except (TypeError, ValueError):
        fps_value = float("nan")
    if not (math.isfinite(fps_value) and fps_value > 0):
        raise ValueError(f"fps must be a finite number > 0 [frames/s], got {fps!r}")
    times, sheet = _frames(times, activities, cell_xy)
    if importlib.util.find_spec("PIL") is None:
        warnings.warn(f"animate_activity: Pillow (PIL) is not installed, so the GIF {path} was "
                      "not written; install Pillow to enable animations", RuntimeWarning,
                      stacklevel=2)
        return None
    from matplotlib.animation import PillowWriter

    panel_w = 3.6
    fig, (ax,), cax, _ = _panel_grid(sheet, 1, title, panel_w)
    artist = sheet.draw(ax, sheet.activities[0], cmap)
    sheet.fit_markers(artist, panel_w)
    fig.colorbar(artist, cax=cax, label="activity [a.u.]")
    label = _time_formatter(times)
    heading = ax.set_title(label(times[0]), fontsize=10)

    path = os.fspath(path)
    writer = PillowWriter(fps=fps_value)
    try:
        with atomic_path(path) as tmp, writer.saving(fig, os.fspath(tmp), dpi=80):
            for i in range(len(times)):
                frame = sheet.activities[i]
                if sheet.cell_xy is None:
                    artist.set_data(frame)
                else:
                    artist.set_array(frame.reshape(-1))
                heading.set_text(label(times[i]))
                writer.grab_frame()
    finally:
        fig.clear()
    return path
