"""Figures of rate maps and autocorrelograms (PNG, matplotlib's Agg canvas, no pyplot).

Maps are drawn in world ENU metres (x east, y north), each scaled to its own peak (the peak's
value in its title), unvisited bins light grey; the
autocorrelogram in metres of lag, with the annulus of the gridness score (dashed circles) and
the six peaks (crosses).
"""
from __future__ import annotations

import math
import os
from typing import Optional, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.ticker import FormatStrFormatter, MaxNLocator

from .gridness import GridScore
from .ratemap import Autocorrelogram, RateMap

__all__ = ["plot_cells", "score_label"]

_DPI = 110
_MAP_CMAP = "viridis"
_AC_CMAP = "RdBu_r"


def score_label(score: GridScore, sep: str = "\n") -> str:
    """'gridness 1.35' + sep + 'spacing 1.00 m, orientation 42.8 deg' (NaN shown as 'n/a')."""
    def f(v, fmt):
        return "n/a" if v is None or not math.isfinite(v) else format(v, fmt)
    deg = math.degrees(score.orientation_rad) if math.isfinite(score.orientation_rad) else float("nan")
    spacing = "n/a" if not math.isfinite(score.spacing_m) else f"{score.spacing_m:.2f} m"
    orientation = "n/a" if not math.isfinite(deg) else f"{deg:.1f}\u00b0"
    return f"gridness {f(score.gridness, '.2f')}{sep}spacing {spacing}, orientation {orientation}"


def _cmap(name: str):
    from matplotlib import colormaps
    return colormaps[name].with_extremes(bad="#d9d9d9")


def _colorbar(fig, im, rect, label: str, ticks: Sequence[float], fmt: Optional[str] = None):
    cax = fig.add_axes(rect)
    cb = fig.colorbar(im, cax=cax, ticks=ticks)
    cb.set_label(label, fontsize=8)
    cb.ax.tick_params(labelsize=7)
    if fmt:
        cb.ax.yaxis.set_major_formatter(FormatStrFormatter(fmt))


def _title(ax, text: str):
    # A fixed title position: matplotlib then skips measuring the axes for it (faster).
    ax.set_title(text, fontsize=9, y=1.01)


def _ticks(ax):
    ax.tick_params(labelsize=7)
    # Few ticks: creating tick artists is most of the drawing time.
    ax.xaxis.set_major_locator(MaxNLocator(4, steps=[1, 2, 5, 10]))
    ax.yaxis.set_major_locator(MaxNLocator(4, steps=[1, 2, 5, 10]))


def _draw_map(ax, m: RateMap, label: str, path_xy: Optional[np.ndarray], centres: Optional[np.ndarray]):
    """The map scaled to its own peak (0..1); the peak's value goes into the title."""
    rate = m.rate
    finite = rate[np.isfinite(rate)]
    peak = float(finite.max()) if finite.size else float("nan")
    shown = rate / peak if math.isfinite(peak) and peak > 0 else rate
    im = ax.imshow(shown, origin="lower", extent=m.extent, cmap=_cmap(_MAP_CMAP), vmin=0.0, vmax=1.0,
                   interpolation="nearest")
    if path_xy is not None:
        ax.plot(path_xy[:, 0], path_xy[:, 1], color="white", lw=0.3, alpha=0.35)
    if centres is not None and len(centres):
        ax.plot(centres[:, 0], centres[:, 1], "+", color="#ff7f0e", ms=7, mew=1.4)
    ax.set_xlim(m.extent[0], m.extent[1])
    ax.set_ylim(m.extent[2], m.extent[3])
    ax.set_aspect("equal", anchor="SW")
    ax.set_xlabel("x east [m]", fontsize=8)
    ax.set_ylabel("y north [m]", fontsize=8)
    _ticks(ax)
    _title(ax, f"{label}\npeak a = {peak:.3g}" if math.isfinite(peak) else f"{label}\nnot visited")
    return im


def _ac_limits(ac: Autocorrelogram, score: Optional[GridScore], max_lag_m: Optional[float]) -> tuple:
    """(xlo, xhi, ylo, yhi) of lag shown: max_lag_m, else 1.6 x the annulus' outer radius, else
    1.6 x the farthest peak, else 3 m; never beyond the autocorrelogram."""
    lim = max_lag_m
    if lim is None and score is not None:
        if math.isfinite(score.outer_radius_m) and score.outer_radius_m > score.inner_radius_m:
            lim = 1.6 * score.outer_radius_m
        elif score.n_peaks:
            lim = 1.6 * float(np.hypot(score.peaks[:, 0], score.peaks[:, 1]).max())
    if lim is None:
        lim = 3.0
    e = ac.extent
    return max(-lim, e[0]), min(lim, e[1]), max(-lim, e[2]), min(lim, e[3])


def _draw_ac(ax, ac: Autocorrelogram, score: Optional[GridScore], limits: tuple):
    im = ax.imshow(ac.r, origin="lower", extent=ac.extent, cmap=_cmap(_AC_CMAP), vmin=-1.0, vmax=1.0,
                   interpolation="nearest")
    if score is not None:
        for radius in (score.inner_radius_m, score.outer_radius_m):
            if radius is not None and math.isfinite(radius):
                ax.add_patch(Circle((0, 0), radius, fill=False, ls="--", lw=1.0, color="black"))
        if score.n_peaks:
            ax.plot(score.peaks[:, 0], score.peaks[:, 1], "x", color="black", ms=6, mew=1.5)
        _title(ax, score_label(score))
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal", anchor="SW")
    ax.set_xlabel("lag x [m]", fontsize=8)
    ax.set_ylabel("lag y [m]", fontsize=8)
    _ticks(ax)
    return im


def plot_cells(path, maps: RateMap, labels: Sequence[str], autocorrelograms: Optional[Sequence[Autocorrelogram]] = None,
               scores: Optional[Sequence[GridScore]] = None, *, title: str = "", path_xy: Optional[np.ndarray] = None,
               centres: Optional[Sequence[np.ndarray]] = None, max_lag_m: Optional[float] = None,
               panel_in: float = 2.8) -> str:
    """Write a PNG of K cells' rate maps (top row) and autocorrelograms (bottom row, if given).

    Each map is drawn scaled to its own peak (the peak's value is in its title), the
    autocorrelograms on the fixed scale -1..1.

    maps: RateMap of K cells ((K, ny, nx) or one (ny, nx)); labels: K panel titles;
    autocorrelograms, scores: K each or None; path_xy: (n, 2) m, drawn faintly over the maps;
    centres: K arrays (m, 2) of predicted field centres (metres; orange crosses, say so in the
    title) or None; max_lag_m: half-width of the autocorrelogram panels (default 1.6 x the
    annulus' outer radius, see _ac_limits); panel_in: panel side, inches. One cell with an autocorrelogram gives
    the two panels side by side. Returns the path (str).
    """
    k = maps.n_cells
    if len(labels) != k:
        raise ValueError(f"labels must have one entry per cell ({k}), got {len(labels)}")
    for name, seq in (("autocorrelograms", autocorrelograms), ("scores", scores), ("centres", centres)):
        if seq is not None and len(seq) != k:
            raise ValueError(f"{name} must have one entry per cell ({k}), got {len(seq)}")
    with_ac = autocorrelograms is not None
    side_by_side = k == 1 and with_ac
    cols = k
    # Fixed layout in inches (no layout engine: several times faster to draw). A map panel
    # takes its extent's shape within a p x p square; autocorrelogram panels are square.
    p = float(panel_in)

    def box(x0, x1, y0, y1):  # (w, h) inches of a panel showing this extent at equal scales
        aspect = (y1 - y0) / (x1 - x0)
        return (p, p * aspect) if aspect <= 1 else (p / aspect, p)

    map_w, map_h = box(*maps.extent)
    ac_limits = [_ac_limits(autocorrelograms[j], None if scores is None else scores[j], max_lag_m)
                 for j in range(k)] if with_ac else []
    ac_boxes = [box(*lim) for lim in ac_limits]
    ac_w = max((b[0] for b in ac_boxes), default=p)
    ac_h = max((b[1] for b in ac_boxes), default=p)
    left, cbar_gap, cbar_w, cbar_labels, gap = 0.6, 0.08, 0.12, 0.55, 0.6
    cbar_space = cbar_gap + cbar_w + cbar_labels
    head, foot = 0.5 + 0.15 * max((lab.count("\n") for lab in labels), default=0), 0.45  # room for the titles
    title_h = (0.25 + 0.2 * (title.count("\n") + 1)) if title else 0.1
    if side_by_side:
        heights = [max(map_h, ac_h)]
        width = left + map_w + cbar_space + gap + ac_w + cbar_space + 0.05
        col_x = [left, left + map_w + cbar_space + gap]
    else:
        col_w = max(map_w, ac_w) if with_ac else map_w
        heights = [map_h] + ([ac_h] if with_ac else [])
        width = left + cols * (col_w + gap) - gap + cbar_space + 0.05
        col_x = [left + c * (col_w + gap) for c in range(cols)]
    height = title_h + sum(head + h + foot for h in heights)
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)

    def place(r, c, w, h):
        """Axes of w x h inches in row r, column c, and the rectangle of a colour bar right of it."""
        y = height - title_h - sum(head + hh + foot for hh in heights[:r + 1]) + foot  # bottoms aligned
        ax = fig.add_axes([col_x[c] / width, y / height, w / width, h / height])
        cbar = [(col_x[c] + w + cbar_gap) / width, (y + 0.1 * h) / height, cbar_w / width, 0.8 * h / height]
        return ax, cbar

    map_label, ac_label = "activity / cell's peak", "r (autocorrelation)"
    for j in range(k):
        ax, cbar = place(0, j, map_w, map_h)
        im = _draw_map(ax, maps.cell(j), labels[j], path_xy, None if centres is None else centres[j])
        if side_by_side or j == k - 1:  # one colour bar per row: the maps share the 0..1 scale
            _colorbar(fig, im, cbar, map_label, (0.0, 0.5, 1.0))
        if with_ac:
            w, h = ac_boxes[j]
            ax, cbar = place(0, 1, w, h) if side_by_side else place(1, j, w, h)
            im = _draw_ac(ax, autocorrelograms[j], None if scores is None else scores[j], ac_limits[j])
            if side_by_side or j == k - 1:
                _colorbar(fig, im, cbar, ac_label, (-1.0, -0.5, 0.0, 0.5, 1.0))
    if title:
        fig.suptitle(title, fontsize=10, y=1.0 - 0.12 / height, va="top")
    os.makedirs(os.path.dirname(os.path.abspath(os.fspath(path))), exist_ok=True)
    fig.savefig(os.fspath(path), dpi=_DPI)
    return os.fspath(path)
