"""Offline smoothing of the grid-Kalman fusion: a fixed-interval Rauch-Tung-Striebel pass.

With ``run_log(..., smooth=True)`` (``gridnav replay --smooth``, ``gridnav simulate --smooth``)
the fusion records its history (gridnav._core.StreamingEstimator.record_fusion_history): per
interval the error state's transition F and process noise Q with the predicted total state
(position, heading offset, DVL scale) and covariance, per fix taken the updated ones.
:func:`smooth_fusion_history` turns the history into time points (one per prediction; a fix's
update replaces its point's filtered state) and runs the C++ :class:`gridnav._core.RtsSmoother`
over them (docs/model.md, eqs. 110-113); :func:`smoothed_at` gives the smoothed position and
covariance at each output of the run.

Only what the fusion was fed enters the history, so fixes withheld by ``fix_period`` never reach
the smoother.  Before the fusion's first step (the first DVL sample) the smoothed estimate is the
forward one.  Inside a DVL gap the smoothed position is that of the gap's start (the fusion holds
its position there), its covariance grows at the gap's end.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Tuple

import numpy as np

from . import _core

__all__ = ["SmoothedHistory", "smooth_fusion_history", "smoothed_at"]

#: History step kinds (gridnav::FusionHistoryStep::Kind).
PREDICT, UPDATE, RESET = 0, 1, 2


@dataclass
class SmoothedHistory:
    """The smoothed fusion at its time points: t (N,) s, x (N, 4) [x m, y m, heading offset rad,
    DVL scale], P (N, 4, 4); and the forward filter's x_filt, P_filt at the same points."""

    t: np.ndarray
    x: np.ndarray
    P: np.ndarray
    x_filt: np.ndarray
    P_filt: np.ndarray


def smooth_fusion_history(history: Mapping[str, np.ndarray]) -> SmoothedHistory:
    """RTS pass over the fusion's recorded history (the dict of
    ``StreamingEstimator.fusion_history()``: t, kind, x, P, F, Q over its steps).

    Each prediction starts a time point (its x, P are the point's prediction, its F the
    transition from the point before); the last step of a point (an update, if a fix came, else
    the prediction itself) is the point's filtered state.  A history that begins with an
    update (a fix before the first interval) takes it as the first point's filtered state.  A
    point with a reset (a state the fusion set by other means than a Kalman update: a
    re-alignment, its alignment, a position-only update before it) starts a new segment: the
    pass runs over each segment on its own, so nothing is carried back across a reset.
    Raises ValueError for an empty history, and (from the core) for non-finite entries."""
    kind = np.asarray(history["kind"], dtype=int)
    m = len(kind)
    if m == 0:
        raise ValueError("the fusion's history is empty: nothing to smooth (was record_fusion_history on, "
                         "and did any DVL interval follow?)")
    t = np.asarray(history["t"], dtype=float)
    x = np.asarray(history["x"], dtype=float)
    P = np.asarray(history["P"], dtype=float)
    F = np.asarray(history["F"], dtype=float)
    if not np.all(np.isfinite(t)):
        raise ValueError(f"the fusion's history has {int(np.count_nonzero(~np.isfinite(t)))} unstamped steps")
    starts = kind == PREDICT
    starts[0] = True
    first = np.flatnonzero(starts)                 # the first step of each point
    last = np.r_[first[1:] - 1, m - 1]             # its last step: the filtered state
    point_of_step = np.cumsum(starts) - 1
    segment_starts = np.unique(np.r_[0, point_of_step[kind == RESET]])
    bounds = np.r_[segment_starts, len(first)]
    smoother = _core.RtsSmoother(4, angles=[2])  # the heading offset may be kept wrapped
    xs, Ps = np.empty((len(first), 4)), np.empty((len(first), 4, 4))
    for a, b in zip(bounds[:-1], bounds[1:]):
        f, e = first[a:b], last[a:b]
        xs[a:b], Ps[a:b] = smoother.smooth(F[f], x[f], P[f], x[e], P[e])
    return SmoothedHistory(t=t[last], x=xs, P=Ps, x_filt=x[last], P_filt=P[last])


def smoothed_at(history: Mapping[str, np.ndarray], smoothed: SmoothedHistory, t_out: np.ndarray,
                forward_xy: np.ndarray, forward_cov: np.ndarray,
                forward_offset: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The smoothed position (n, 2), covariance (n, 2, 2) and heading offset (n,) rad at the
    run's outputs t_out (n,):
    each output takes the time point of the last history step stamped at or before it (a
    point's smoothed value holds for its prediction and its fixes alike); outputs before the
    first step take the forward estimate (forward_xy, forward_cov, forward_offset)."""
    t_out = np.asarray(t_out, dtype=float)
    kind = np.asarray(history["kind"], dtype=int)
    t_steps = np.asarray(history["t"], dtype=float)
    starts = kind == PREDICT
    starts[0] = True
    point_of_step = np.cumsum(starts) - 1
    step = np.searchsorted(t_steps, t_out, side="right") - 1
    xy = np.array(forward_xy, dtype=float, copy=True)
    cov = np.array(forward_cov, dtype=float, copy=True)
    offset = np.array(forward_offset, dtype=float, copy=True)
    have = step >= 0
    point = point_of_step[step[have]]
    xy[have] = smoothed.x[point, :2]
    cov[have] = smoothed.P[point][:, :2, :2]
    offset[have] = smoothed.x[point, 2]
    return xy, cov, offset
