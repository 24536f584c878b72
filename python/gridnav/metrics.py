"""Accuracy metrics of position estimates against a reference, and the metrics JSON document.

Pure NumPy: no dependency on the compiled core. All positions are world ENU (x east, y north)
in metres, times in seconds on one clock.

Alignment: every function here compares positions as given. The caller is responsible for
putting estimate and reference in the same frame with the same origin convention (e.g. both
start at the reference's first position, or both at (0, 0)) before calling.

Undefined values: a percentage of a zero distance travelled is undefined; it is returned as
``None`` (never NaN), so a metrics dict can be written as strict JSON unchanged.

Document shape built by :func:`metrics_document` (and written by :func:`write_metrics_json`)::

    {"<scenario>": {"grid": M, "ekf": M, "dead_reckoning": M, ["fusion": M,]
                    "grid_vs_dead_reckoning_pct": x}}

with ``M = {"rmse_m", "max_error_m", "final_error_m", "drift_pct", "distance_m",
"median_error_m", "p95_error_m", "within_1m_pct", "within_2m_pct", "within_5m_pct"}`` when the
scenario has a reference (the median and 95th percentile of the errors, and the percentage of
them within 1, 2 and 5 m), and ``M = {"distance_m"}`` when it has none. With reference points
(withheld fixes) the entry also holds ``"reference_outliers"``: how many points were flagged as
outliers of the reference (:func:`flag_reference_outliers`); they are left out of
``max_error_m`` (and only of it). ``"fusion"`` (the
grid-Kalman fusion) is there when the run fed it fixes (without any it equals the grid estimate),
``"smoothed"`` (the RTS smoother over the fusion) when the run was smoothed too.  With a
reference and the estimators' covariances the entry also has ``"consistency": {"<estimator>":
C}``, C = :func:`consistency` (average NEES, share inside the 95 % ellipse).

References: a trajectory (the simulator's truth, a reference topic or file) is interpolated to
the estimate times. Reference *points* (withheld position fixes, ``RunSummary.ref_points``) are
not interpolated between (they may lie minutes apart): the estimate is interpolated to each
point's time instead, the errors are those at the points inside the estimate's time span, and
the distance travelled is the dead-reckoning path length (the fixes' noise would lengthen a
path drawn through them).
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import Iterable, Mapping, Optional, Union

import numpy as np

#: The error-distribution keys of one estimator's metrics (:func:`error_distribution`).
DISTRIBUTION_KEYS = ("median_error_m", "p95_error_m", "within_1m_pct", "within_2m_pct", "within_5m_pct")
#: The thresholds (m) of the within_*_pct keys.
WITHIN_M = (1.0, 2.0, 5.0)
#: Keys of one estimator's metrics when a reference exists, in report order.
METRIC_KEYS = ("rmse_m", "max_error_m", "final_error_m", "drift_pct", "distance_m") + DISTRIBUTION_KEYS
#: Scenario-level key (reference points only): the number of flagged reference outliers.
OUTLIERS_KEY = "reference_outliers"
#: A reference point is an outlier when it lies more than this many of its own standard
#: deviations from every estimate and from where its neighbours put it (flag_reference_outliers).
OUTLIER_SIGMA = 5.0
#: Estimator keys of a scenario entry, in report order ("fusion" only where the run fed it fixes,
#: "smoothed" only where the run was smoothed as well).
ESTIMATOR_KEYS = ("grid", "ekf", "fusion", "smoothed", "dead_reckoning")
#: Key of a scenario entry holding each estimator's covariance consistency (:func:`consistency`).
CONSISTENCY_KEY = "consistency"
#: The 95 % quantile of the chi-square distribution with 2 degrees of freedom, -2 ln(0.05).
CHI2_2DOF_95 = -2.0 * math.log(0.05)
#: Scenario-level key: max grid-vs-dead-reckoning difference as % of distance travelled.
DIVERGENCE_KEY = "grid_vs_dead_reckoning_pct"


# --------------------------------------------------------------------------- validation
def _as_times(name: str, t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"{name} must have shape (n,), got shape {t.shape}")
    if len(t) == 0:
        raise ValueError(f"{name} is empty; at least 1 sample is required")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ValueError(f"{name} contains NaN/Inf at index {int(bad[0])} "
                         f"({bad.size} of {len(t)} samples); times must be finite")
    return t


def _as_xy(name: str, xy, n: Optional[int] = None) -> np.ndarray:
    """Return xy as float (n, 2), raising ValueError naming `name` on bad shape or NaN/Inf."""
    xy = np.asarray(xy, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2) [m], got shape {xy.shape}")
    if n is not None and xy.shape[0] != n:
        raise ValueError(f"{name} has {xy.shape[0]} rows but its times have {n} samples")
    if xy.shape[0] == 0:
        raise ValueError(f"{name} is empty; at least 1 sample is required")
    bad_rows = np.flatnonzero(~np.all(np.isfinite(xy), axis=1))
    if bad_rows.size:
        i = int(bad_rows[0])
        raise ValueError(f"{name} contains NaN/Inf at row {i} (value {xy[i].tolist()}; "
                         f"{bad_rows.size} of {xy.shape[0]} rows); positions must be finite")
    return xy


def _check_distance(distance_m) -> float:
    d = float(distance_m)
    if not math.isfinite(d) or d < 0.0:
        raise ValueError(f"distance_m must be a finite number >= 0 [m], got {distance_m!r}")
    return d


def _percent_of(value_m: float, distance_m: float) -> Optional[float]:
    """100 * value / distance, or None when the distance is 0 (undefined, JSON-safe)."""
    if distance_m <= 0.0:
        return None
    return 100.0 * float(value_m) / distance_m


# --------------------------------------------------------------------------- geometry
def path_length(xy) -> float:
    """Length [m] of the polyline through the (n, 2) points `xy` (0 for fewer than 2 points).

    Raises ValueError if `xy` is not (n, 2) or holds NaN/Inf.
    """
    xy = np.asarray(xy, dtype=float)
    if xy.ndim == 2 and xy.shape[0] == 0 and xy.shape[1] == 2:
        return 0.0
    xy = _as_xy("xy", xy)
    if len(xy) < 2:
        return 0.0
    return float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))


def difference_norms(xy_a, xy_b) -> np.ndarray:
    """(n,) Euclidean distance [m] between two (n, 2) position series sampled at the same times."""
    a = _as_xy("xy_a", xy_a)
    b = _as_xy("xy_b", xy_b, n=len(a))
    return np.hypot(*(a - b).T)


def divergence_pct(xy_a, xy_b, distance_m: float, *, statistic: str = "max") -> Optional[float]:
    """Difference of two position series as a percentage of a distance travelled.

    xy_a, xy_b: (n, 2) m, sampled at the same times. distance_m: m, >= 0.
    statistic: "max" (default) = 100 * max_t ||a - b|| / distance, the figure the report uses
    for grid cells vs dead reckoning (the largest excursion the network adds anywhere along
    the run, not only where it ends); "final" = 100 * ||a_n - b_n|| / distance.
    Returns None when distance_m is 0 (undefined).
    """
    if statistic not in ("max", "final"):
        raise ValueError(f"statistic must be 'max' or 'final', got {statistic!r}")
    d = _check_distance(distance_m)
    diffs = difference_norms(xy_a, xy_b)
    value = float(np.max(diffs)) if statistic == "max" else float(diffs[-1])
    return _percent_of(value, d)


def final_difference_m(xy_a, xy_b) -> float:
    """Distance [m] between the last samples of two (n, 2) position series."""
    return float(difference_norms(xy_a, xy_b)[-1])


# --------------------------------------------------------------------------- errors
def _check_increasing(name: str, t: np.ndarray, strict: bool) -> None:
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0.0) if strict else np.flatnonzero(steps < 0.0)
    if bad.size:
        i = int(bad[0])
        kind = "strictly increasing" if strict else "non-decreasing"
        raise ValueError(f"{name} must be {kind}; t[{i}] = {t[i]!r} s, t[{i + 1}] = {t[i + 1]!r} s")


def _overlap(t_est, xy_est, t_ref, xy_ref, label: str, tolerance_s: float):
    """Validated arrays plus the mask of estimate samples inside the reference time span."""
    t_est = _as_times("t_est", t_est)
    xy_est = _as_xy(label, xy_est, n=len(t_est))
    t_ref = _as_times("t_ref", t_ref)
    xy_ref = _as_xy("xy_ref", xy_ref, n=len(t_ref))
    _check_increasing("t_est", t_est, strict=False)
    _check_increasing("t_ref", t_ref, strict=True)
    inside = (t_est >= t_ref[0] - tolerance_s) & (t_est <= t_ref[-1] + tolerance_s)
    if not np.any(inside):
        raise ValueError(
            f"no sample of {label} lies within the reference time span: estimate "
            f"t in [{t_est[0]:.6g}, {t_est[-1]:.6g}] s, reference t in "
            f"[{t_ref[0]:.6g}, {t_ref[-1]:.6g}] s")
    return t_est, xy_est, t_ref, xy_ref, inside


def interpolate_xy(t_query, t_ref, xy_ref) -> np.ndarray:
    """Linear interpolation of the (k, 2) reference at times `t_query` (m,) -> (m, 2) m.

    Queries outside [t_ref[0], t_ref[-1]] are clamped to the end values; callers that must not
    extrapolate mask them first (as :func:`position_errors` does).
    """
    t_query = np.asarray(t_query, dtype=float)
    return np.column_stack([np.interp(t_query, t_ref, xy_ref[:, 0]),
                            np.interp(t_query, t_ref, xy_ref[:, 1])])


def position_errors(t_est, xy_est, t_ref, xy_ref, *, label: str = "xy_est",
                    tolerance_s: float = 1e-9):
    """Position error of an estimate against a linearly interpolated reference.

    t_est: (n,) s, non-decreasing. xy_est: (n, 2) m. t_ref: (k,) s, strictly increasing.
    xy_ref: (k, 2) m. Same frame and origin convention (the caller aligns).
    Estimate samples outside the reference span (beyond `tolerance_s`) are excluded.
    Returns (t, err): t (m,) s the kept estimate times, err (m,) m the Euclidean errors.
    Raises ValueError (naming `label` for the estimate) on NaN/Inf, bad shapes, unordered
    times, or when no estimate sample overlaps the reference.
    """
    t_est, xy_est, t_ref, xy_ref, inside = _overlap(t_est, xy_est, t_ref, xy_ref, label,
                                                    tolerance_s)
    t_kept = t_est[inside]
    err = np.hypot(*(xy_est[inside] - interpolate_xy(t_kept, t_ref, xy_ref)).T)
    return t_kept, err


def _reference_length_between(t0: float, t1: float, t_ref: np.ndarray, xy_ref: np.ndarray) -> float:
    """Path length [m] of the interpolated reference between times t0 <= t1."""
    t0 = min(max(t0, t_ref[0]), t_ref[-1])
    t1 = min(max(t1, t_ref[0]), t_ref[-1])
    interior = (t_ref > t0) & (t_ref < t1)
    ends = interpolate_xy(np.array([t0, t1]), t_ref, xy_ref)
    points = np.vstack([ends[:1], xy_ref[interior], ends[1:]])
    return float(np.sum(np.hypot(*np.diff(points, axis=0).T)))


def position_metrics(t_est, xy_est, t_ref, xy_ref, distance_m: Optional[float] = None, *,
                     label: str = "xy_est", tolerance_s: float = 1e-9) -> dict:
    """Accuracy of one position estimate against a reference.

    t_est: (n,) s, non-decreasing. xy_est: (n, 2) m world ENU. t_ref: (k,) s strictly
    increasing. xy_ref: (k, 2) m world ENU, same origin convention as the estimate (the
    caller aligns). The reference is linearly interpolated to the estimate times; estimate
    samples outside the reference span are excluded (ValueError if none overlap).

    distance_m: distance travelled [m]; default the path length of the interpolated
    reference between the first and last overlapping estimate times.

    Returns {"rmse_m", "max_error_m", "final_error_m", "drift_pct", "distance_m"} as Python
    floats; "final" is the last overlapping estimate sample; drift_pct =
    100 * final_error_m / distance_m, None when distance_m is 0.
    Raises ValueError naming `label` if the estimate holds NaN/Inf.
    """
    t_kept, err = position_errors(t_est, xy_est, t_ref, xy_ref, label=label,
                                  tolerance_s=tolerance_s)
    t_ref = np.asarray(t_ref, dtype=float)
    xy_ref = np.asarray(xy_ref, dtype=float)
    if distance_m is None:
        distance = _reference_length_between(float(t_kept[0]), float(t_kept[-1]), t_ref, xy_ref)
    else:
        distance = _check_distance(distance_m)
    final = float(err[-1])
    return {
        "rmse_m": float(np.sqrt(np.mean(err ** 2))),
        "max_error_m": float(np.max(err)),
        "final_error_m": final,
        "drift_pct": _percent_of(final, distance),
        "distance_m": float(distance),
        **error_distribution(err),
    }


def error_distribution(err) -> dict:
    """{"median_error_m", "p95_error_m", "within_1m_pct", "within_2m_pct", "within_5m_pct"} of
    errors (k,) m, k >= 1, finite: the median and 95th percentile (linear interpolation between
    order statistics, NumPy's default) and the percentage of errors <= 1, 2 and 5 m."""
    err = np.asarray(err, dtype=float)
    if err.ndim != 1 or err.size == 0 or not np.all(np.isfinite(err)):
        raise ValueError(f"err must be a non-empty (k,) array of finite errors [m], got shape {err.shape}")
    out = {"median_error_m": float(np.median(err)), "p95_error_m": float(np.percentile(err, 95.0))}
    for limit in WITHIN_M:
        out[f"within_{limit:g}m_pct"] = 100.0 * float(np.count_nonzero(err <= limit)) / err.size
    return out


def flag_reference_outliers(t_ref, xy_ref, std_ref, estimates: Mapping, t_est, dr_xy,
                            sigma: float = OUTLIER_SIGMA) -> np.ndarray:
    """(k,) bool: reference points (withheld fixes) that are outliers of the reference.

    A point i is flagged when it lies more than ``sigma * std_i`` from every estimate
    (interpolated to its time) and its step from each neighbouring point (the previous and the
    next, where they exist) disagrees with the dead-reckoned step over the same interval by
    more than ``sigma * sqrt(std_i^2 + std_j^2)``: a jump no estimator follows and the vehicle
    did not make (a USBL multipath return, a GPS fix under a bridge). A lone point (no
    neighbour) is never flagged. Points outside the estimate span are not flagged.

    t_ref (k,) s non-decreasing, xy_ref (k, 2) m, std_ref (k,) m > 0 (the points' horizontal
    std), estimates {name: (n, 2) m} on t_est (n,) s, dr_xy (n, 2) m.
    """
    t_ref = np.asarray(t_ref, dtype=float)
    xy_ref = np.asarray(xy_ref, dtype=float)
    std = np.asarray(std_ref, dtype=float)
    t_est = np.asarray(t_est, dtype=float)
    k = t_ref.size
    if std.shape != (k,) or not np.all(np.isfinite(std) & (std > 0)):
        raise ValueError(f"std_ref must be (k,) finite values > 0 m, k = {k}")
    if not (math.isfinite(sigma) and sigma > 0):
        raise ValueError(f"sigma must be a finite number > 0, got {sigma!r}")
    flagged = np.zeros(k, dtype=bool)
    inside = (t_ref >= t_est[0]) & (t_ref <= t_est[-1])
    if k < 2 or not np.any(inside):
        return flagged
    far = inside.copy()
    for xy in estimates.values():
        at = interpolate_xy(t_ref, t_est, np.asarray(xy, dtype=float))
        far &= np.hypot(*(at - xy_ref).T) > sigma * std
    dr = interpolate_xy(t_ref, t_est, np.asarray(dr_xy, dtype=float))
    step = np.diff(xy_ref, axis=0) - np.diff(dr, axis=0)  # (k-1, 2): fix step minus DR step
    jump = np.hypot(*step.T) > sigma * np.hypot(std[:-1], std[1:])
    before = np.r_[True, jump]   # disagrees with the previous point (none: True)
    after = np.r_[jump, True]    # ... with the next point
    flagged = far & before & after
    return flagged


def point_errors(t_est, xy_est, t_ref, xy_ref, *, label: str = "xy_est"):
    """Errors of an estimate at reference points: the estimate (linearly interpolated between its
    samples) at each point's time, against the point.

    t_est: (n,) s non-decreasing; xy_est (n, 2) m; t_ref (k,) s non-decreasing (points may share
    a stamp); xy_ref (k, 2) m. Points outside [t_est[0], t_est[-1]] are excluded (ValueError if
    none is left). Returns (t, err): the kept point times (k',) s and errors (k',) m.
    """
    t_est = _as_times("t_est", t_est)
    xy_est = _as_xy(label, xy_est, n=len(t_est))
    t_ref = _as_times("t_ref", t_ref)
    xy_ref = _as_xy("xy_ref", xy_ref, n=len(t_ref))
    _check_increasing("t_est", t_est, strict=False)
    _check_increasing("t_ref", t_ref, strict=False)
    inside = (t_ref >= t_est[0]) & (t_ref <= t_est[-1])
    if not np.any(inside):
        raise ValueError(
            f"no reference point lies within the time span of {label}: estimate t in "
            f"[{t_est[0]:.6g}, {t_est[-1]:.6g}] s, points t in [{t_ref[0]:.6g}, {t_ref[-1]:.6g}] s")
    t_kept = t_ref[inside]
    err = np.hypot(*(interpolate_xy(t_kept, t_est, xy_est) - xy_ref[inside]).T)
    return t_kept, err


def point_metrics(t_est, xy_est, t_ref, xy_ref, distance_m: float, *, label: str = "xy_est",
                  outliers=None) -> dict:
    """:func:`position_metrics` at reference points (:func:`point_errors`): the same keys, "final"
    being the error at the last point inside the estimate's span; distance_m (m) is required.
    outliers: (k,) bool over the points (:func:`flag_reference_outliers`), left out of
    max_error_m (every point is kept in the other figures)."""
    _, err = point_errors(t_est, xy_est, t_ref, xy_ref, label=label)
    distance = _check_distance(distance_m)
    final = float(err[-1])
    kept = err
    if outliers is not None:
        t_ref = np.asarray(t_ref, dtype=float)
        t_est = np.asarray(t_est, dtype=float)
        mask = np.asarray(outliers, dtype=bool)[(t_ref >= t_est[0]) & (t_ref <= t_est[-1])]
        kept = err[~mask] if np.any(~mask) else err
    return {"rmse_m": float(np.sqrt(np.mean(err ** 2))), "max_error_m": float(np.max(kept)),
            "final_error_m": final, "drift_pct": _percent_of(final, distance), "distance_m": float(distance),
            **error_distribution(err)}


def _as_covariances(name: str, cov, n: int) -> np.ndarray:
    c = np.asarray(cov, dtype=float)
    if c.shape != (n, 2, 2):
        raise ValueError(f"{name} must have shape ({n}, 2, 2), got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ValueError(f"{name} holds {int(np.count_nonzero(~np.isfinite(c)))} non-finite values")
    return c


def _nees(err: np.ndarray, S: np.ndarray) -> np.ndarray:
    """err^T S^-1 err per row (err (m, 2), S (m, 2, 2)); NaN where S is not positive definite."""
    a, b, d = S[:, 0, 0], 0.5 * (S[:, 0, 1] + S[:, 1, 0]), S[:, 1, 1]
    det = a * d - b * b
    ok = (a > 0) & (det > 1e-12 * np.maximum(a * d, 1e-300))
    ex, ey = err[:, 0], err[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        q = (d * ex * ex - 2.0 * b * ex * ey + a * ey * ey) / det
    return np.where(ok, q, np.nan)


def consistency(t_est, xy_est, cov_est, t_ref, xy_ref, ref_cov=None, *, ref_points: bool = False,
                label: str = "xy_est") -> dict:
    """How well an estimate's covariance describes its errors (2 degrees of freedom).

    With a reference trajectory (ref_points False) the reference is interpolated to the estimate
    times inside its span; with reference points (withheld fixes: ref_points True) the estimate
    and its covariance are interpolated to each point's time, and the point's own covariance
    ref_cov (k, 2, 2) m^2 is added (S = P + R).  NEES = e^T S^-1 e per sample; ideal mean 2; a
    consistent estimate has 95 % of its samples inside the 95 % ellipse (NEES <= chi2(2, 0.95)
    = 5.99).  Samples whose S is not positive definite (an exactly known start) are left out.

    Returns {"nees": mean NEES, "in_95_pct": % of samples inside, "samples": count used}
    (nees and in_95_pct None when no sample is usable).  ValueError on NaN/Inf in the inputs.
    """
    t_est = _as_times("t_est", t_est)
    xy_est = _as_xy(label, xy_est, n=len(t_est))
    cov_est = _as_covariances(f"covariance of {label}", cov_est, len(t_est))
    t_ref = _as_times("t_ref", t_ref)
    xy_ref = _as_xy("xy_ref", xy_ref, n=len(t_ref))
    if ref_points:
        inside = (t_ref >= t_est[0]) & (t_ref <= t_est[-1])
        tk = t_ref[inside]
        err = interpolate_xy(tk, t_est, xy_est) - xy_ref[inside]
        S = np.stack([np.stack([np.interp(tk, t_est, cov_est[:, i, j]) for j in range(2)], axis=-1)
                      for i in range(2)], axis=-2)
        if ref_cov is not None:
            S = S + _as_covariances("ref_cov", ref_cov, len(t_ref))[inside]
    else:
        inside = (t_est >= t_ref[0]) & (t_est <= t_ref[-1])
        err = xy_est[inside] - interpolate_xy(t_est[inside], t_ref, xy_ref)
        S = cov_est[inside]
    q = _nees(err, S)
    q = q[np.isfinite(q)]
    if not q.size:
        return {"nees": None, "in_95_pct": None, "samples": 0}
    return {"nees": float(np.mean(q)), "in_95_pct": float(100.0 * np.mean(q <= CHI2_2DOF_95)),
            "samples": int(q.size)}


# --------------------------------------------------------------------------- document
@dataclass
class RunSummary:
    """The positions one scenario produced, the input of :func:`summarize_run`.

    name: scenario name (the document key). t: (n,) s, the common estimate times.
    grid_xy, ekf_xy, dr_xy: (n, 2) m world ENU — grid-cell network, EKF, dead reckoning.
    ref_t: (k,) s strictly increasing and ref_xy: (k, 2) m, the reference (both or neither),
    aligned to the estimates' origin convention by the caller.
    distance_m: optional override of the distance travelled [m]; by default the reference
    path length over the overlapping span, or the dead-reckoning path length without one
    (and with reference points).
    fusion_xy: (n, 2) m, the grid-Kalman fusion, or None (not part of the entry).
    ref_points: the reference is points (withheld fixes; times non-decreasing), not a
    trajectory: see the module docstring.
    smoothed_xy: (n, 2) m, the RTS smoother over the fusion, or None.
    covariances: {"<estimator key>": (n, 2, 2) m^2} of the estimators that publish one, or None;
    ref_cov: (k, 2, 2) m^2, the reference points' own covariance (withheld fixes), or None.
    With a reference they give the entry's "consistency" (:func:`consistency`).
    ref_outliers: (k,) bool, reference points flagged as outliers (left out of max_error_m and
    counted in the entry's "reference_outliers"), or None.
    """

    name: str
    t: np.ndarray
    grid_xy: np.ndarray
    ekf_xy: np.ndarray
    dr_xy: np.ndarray
    ref_t: Optional[np.ndarray] = None
    ref_xy: Optional[np.ndarray] = None
    distance_m: Optional[float] = None
    fusion_xy: Optional[np.ndarray] = None
    ref_points: bool = False
    smoothed_xy: Optional[np.ndarray] = None
    covariances: Optional[dict] = None
    ref_cov: Optional[np.ndarray] = None
    ref_outliers: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        where = f" of scenario {self.name!r}"
        self.t = _as_times("t" + where, self.t)
        _check_increasing("t" + where, self.t, strict=False)
        n = len(self.t)
        self.grid_xy = _as_xy("grid_xy" + where, self.grid_xy, n)
        self.ekf_xy = _as_xy("ekf_xy" + where, self.ekf_xy, n)
        self.dr_xy = _as_xy("dr_xy" + where, self.dr_xy, n)
        if self.fusion_xy is not None:
            self.fusion_xy = _as_xy("fusion_xy" + where, self.fusion_xy, n)
        if self.smoothed_xy is not None:
            self.smoothed_xy = _as_xy("smoothed_xy" + where, self.smoothed_xy, n)
        if (self.ref_t is None) != (self.ref_xy is None):
            raise ValueError(f"ref_t and ref_xy{where} must be given together (got only "
                             f"{'ref_t' if self.ref_xy is None else 'ref_xy'})")
        if self.ref_t is not None:
            self.ref_t = _as_times("ref_t" + where, self.ref_t)
            _check_increasing("ref_t" + where, self.ref_t, strict=not self.ref_points)
            self.ref_xy = _as_xy("ref_xy" + where, self.ref_xy, len(self.ref_t))
        if self.distance_m is not None:
            self.distance_m = _check_distance(self.distance_m)
        if self.ref_outliers is not None:
            self.ref_outliers = np.asarray(self.ref_outliers, dtype=bool)
            if self.ref_t is None or self.ref_outliers.shape != self.ref_t.shape:
                raise ValueError(f"ref_outliers{where} must be (k,) bool over the reference points")

    @property
    def has_reference(self) -> bool:
        return self.ref_t is not None

    def estimates(self) -> dict:
        """{"grid": (n,2), "ekf": (n,2)[, "fusion": (n,2)], "dead_reckoning": (n,2)} in report order."""
        out = {"grid": self.grid_xy, "ekf": self.ekf_xy}
        if self.fusion_xy is not None:
            out["fusion"] = self.fusion_xy
        if self.smoothed_xy is not None:
            out["smoothed"] = self.smoothed_xy
        out["dead_reckoning"] = self.dr_xy
        return out

    def __repr__(self) -> str:
        ref = f"reference of {len(self.ref_t)} samples" if self.has_reference else "no reference"
        return (f"RunSummary(name={self.name!r}, {len(self.t)} samples, "
                f"t=[{self.t[0]:.6g}, {self.t[-1]:.6g}] s, {ref})")


def error_series(run: RunSummary) -> tuple:
    """(t (m,) s, {"grid": err, "ekf": err, "dead_reckoning": err}) position errors [m]
    against the run's reference, on the overlapping estimate times (for plotting).
    Raises ValueError if the run has no reference."""
    if not run.has_reference:
        raise ValueError(f"scenario {run.name!r} has no reference (ref_t/ref_xy); "
                         "position errors need one")
    t_kept = None
    errors = {}
    errors_of = point_errors if run.ref_points else position_errors
    for key, xy in run.estimates().items():
        t_kept, errors[key] = errors_of(run.t, xy, run.ref_t, run.ref_xy,
                                        label=f"{key} estimate of {run.name!r}")
    return t_kept, errors


def scenario_distance_m(run: RunSummary) -> float:
    """Distance travelled [m] used for every percentage of the scenario: the override if
    given, else the reference path length over the estimate span, else the dead-reckoning
    path length."""
    if run.distance_m is not None:
        return run.distance_m
    if run.has_reference and not run.ref_points:
        t_kept, _ = position_errors(run.t, run.dr_xy, run.ref_t, run.ref_xy,
                                    label=f"dead-reckoning estimate of {run.name!r}")
        return _reference_length_between(float(t_kept[0]), float(t_kept[-1]),
                                         run.ref_t, run.ref_xy)
    return path_length(run.dr_xy)


def summarize_run(run: RunSummary) -> dict:
    """One scenario's entry of the metrics document.

    With a reference: {"grid": M, "ekf": M, ["fusion": M,] "dead_reckoning": M,
    "grid_vs_dead_reckoning_pct": x} with M the dict of :func:`position_metrics` (of
    :func:`point_metrics` for reference points; all estimators share the scenario distance).
    Without: each M is {"distance_m": d}, d the dead-reckoning path length (or the override).
    x = :func:`divergence_pct` (max over time) of grid vs dead reckoning over all samples, as
    % of d; None when d is 0.
    """
    distance = scenario_distance_m(run)
    entry = {}
    for key, xy in run.estimates().items():
        if run.has_reference and run.ref_points:
            entry[key] = point_metrics(run.t, xy, run.ref_t, run.ref_xy, distance,
                                       label=f"{key} estimate of {run.name!r}", outliers=run.ref_outliers)
        elif run.has_reference:
            entry[key] = position_metrics(run.t, xy, run.ref_t, run.ref_xy, distance,
                                          label=f"{key} estimate of {run.name!r}")
        else:
            entry[key] = {"distance_m": float(distance)}
    if run.has_reference and run.covariances:
        entry[CONSISTENCY_KEY] = {
            key: consistency(run.t, xy, run.covariances[key], run.ref_t, run.ref_xy,
                             run.ref_cov if run.ref_points else None, ref_points=run.ref_points,
                             label=f"{key} estimate of {run.name!r}")
            for key, xy in run.estimates().items() if key in run.covariances}
    entry[DIVERGENCE_KEY] = divergence_pct(run.grid_xy, run.dr_xy, distance)
    if run.has_reference and run.ref_points:
        entry[OUTLIERS_KEY] = 0 if run.ref_outliers is None else int(np.count_nonzero(
            run.ref_outliers & (run.ref_t >= run.t[0]) & (run.ref_t <= run.t[-1])))
    return entry


def metrics_document(results: Union[Mapping[str, RunSummary], Iterable[RunSummary]]) -> dict:
    """Build {"<scenario>": summarize_run(run)} for every run.

    results: a mapping scenario name -> RunSummary (the mapping key is the document key), or
    an iterable of RunSummary keyed by their `name` (duplicate names raise ValueError).
    """
    if isinstance(results, Mapping):
        items = list(results.items())
    else:
        items = []
        seen = set()
        for run in results:
            if run.name in seen:
                raise ValueError(f"duplicate scenario name {run.name!r} in results")
            seen.add(run.name)
            items.append((run.name, run))
    doc = {}
    for name, run in items:
        if not isinstance(run, RunSummary):
            raise ValueError(f"results[{name!r}] must be a RunSummary, got {type(run).__name__}")
        doc[str(name)] = summarize_run(run)
    return doc


def _json_ready(value, where: str):
    """Copy of `value` with NumPy scalars/arrays as Python types; ValueError on NaN/Inf."""
    if isinstance(value, Mapping):
        return {str(k): _json_ready(v, f"{where}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, np.ndarray):
        return _json_ready(value.tolist(), where)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(float(value)):
            raise ValueError(f"metrics value {where} is {float(value)!r}; JSON allows only "
                             "finite numbers (use None for undefined values)")
        return float(value)
    return value


def write_metrics_json(doc: Mapping, path) -> str:
    """Write `doc` as strict JSON (sorted keys, indent 2, no NaN/Inf) to `path`.

    Creates parent folders. NumPy scalars are converted; NaN/Inf raise ValueError naming
    the key. The file is written to a temporary file and renamed into place
    (:func:`gridnav.outputs.write_text`), so a failure leaves any previous file as it was.
    Returns the path written (str).
    """
    from .outputs import write_text
    ready = _json_ready(doc, "doc")
    path = os.fspath(path)
    return write_text(path, json.dumps(ready, sort_keys=True, indent=2, allow_nan=False) + "\n")


def read_metrics_json(path) -> dict:
    """Read a document written by :func:`write_metrics_json` (strict: NaN/Inf rejected)."""
    def _reject(token):
        raise ValueError(f"{os.fspath(path)}: non-finite number {token!r} in metrics JSON")
    with open(path, "r", encoding="utf-8") as fh:
        return json.load(fh, parse_constant=_reject)
