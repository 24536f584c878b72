"""Absolute position fixes in a run: withholding some (``--fix-period``) as an independent
reference, the start at the first fix, and the per-fix table (``fixes.csv``).

``--fix-period S``: the fixes are cut into windows of S seconds of measurement time, the first
window starting at the first fix, and only the first fix of each window is fed to the
estimators; the rest are withheld. The windows are shared by every source (at most one fix per
S seconds in all, whichever sensor it comes from), so the estimators see the fix rate the
option names. Withheld fixes are never seen by any estimator: where the log has no truth they
are the reference of the metrics (errors of the estimates at the withheld fixes' times, see
:mod:`gridnav.metrics`), so a log with GPS or USBL can be evaluated without ground truth. Their
own noise (and outliers) are part of those errors.

Decisions (``fixes.csv``, one row per fix of the log, in measurement-time order): for a fed
fix, what each estimator did (``gridnav.FixDecision``: ``accepted``, ``rejected`` (failed the
Mahalanobis gate), ``recovered`` (ended a run of rejections that a rigid motion of the estimate's track
explains: re-aligned to it),
``not_seen`` (the estimator is off or had not started), ``invalid`` (the fix's covariance was
unusable: the estimator counted it and ignored it)) and its Mahalanobis distance; a withheld
fix has ``withheld`` and empty decisions, a fix stamped outside the log's DVL span (by more than
max_gap_s) ``outside_log`` and empty decisions: it is fed to no estimator (:func:`inside_log`).
"""
from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from .data import PositionFixes

__all__ = ["ESTIMATORS", "DECISION_NAMES", "thin_fixes", "subset_fixes", "initial_from_fixes",
           "fix_table", "write_fixes_csv", "FIXES_CSV_COLUMNS", "inside_log", "MAX_FIX_POSITION_M", "MIN_FIX_STD_M"]

#: Estimators that take fixes, in the order of fixes.csv.
ESTIMATORS = ("grid", "ekf", "fusion")
#: gridnav.FixDecision codes -> the words written to fixes.csv.
DECISION_NAMES = {0: "not_seen", 1: "accepted", 2: "rejected", 3: "recovered"}
#: m: the C++ core's bounds on a fix (EstimatorParams::kMaxFixPositionM, kMinFixStdM): a fix with
#: |x| or |y| beyond MAX_FIX_POSITION_M (half the Earth's circumference: no point on Earth lies
#: farther from a datum) or a horizontal std beyond it is invalid (counted, ignored); a std below
#: MIN_FIX_STD_M (1 mm, below any positioning sensor's) is floored to it.
MAX_FIX_POSITION_M = 2.0e7
MIN_FIX_STD_M = 1.0e-3
FIXES_CSV_COLUMNS = ("t", "arrival", "x", "y", "z", "source", "status",
                     "grid", "grid_mahalanobis", "ekf", "ekf_mahalanobis", "fusion", "fusion_mahalanobis")


def check_fix_period(period) -> Optional[float]:
    """The period (s) as a float, or None; ValueError unless finite and > 0."""
    if period is None:
        return None
    try:
        value = float(period)
    except (TypeError, ValueError):
        raise ValueError(f"--fix-period must be a number of seconds > 0, got {period!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"--fix-period must be a finite number of seconds > 0, got {period!r}")
    return value


def thin_fixes(fixes: Optional[PositionFixes], period: Optional[float]) -> np.ndarray:
    """(k,) bool: the fixes to feed (True) under ``--fix-period period`` (module docstring); all of
    them when period is None. Fixes must be sorted by measurement time (readers sort them)."""
    k = 0 if fixes is None else len(fixes)
    period = check_fix_period(period)
    if period is None or k == 0:
        return np.ones(k, dtype=bool)
    # 1e-9 of a window: a fix on a window's edge opens it, whatever the division rounds to.
    window = np.floor((fixes.t - fixes.t[0]) / period + 1e-9).astype(np.int64)
    used = np.ones(k, dtype=bool)
    used[1:] = window[1:] != window[:-1]
    return used


def subset_fixes(fixes: Optional[PositionFixes], mask: np.ndarray) -> Optional[PositionFixes]:
    """The fixes where mask is True (None when there are none)."""
    if fixes is None or not np.any(mask):
        return None
    idx = np.flatnonzero(mask)
    return PositionFixes(t=fixes.t[idx], xyz=fixes.xyz[idx], cov=fixes.cov[idx],
                         source=[fixes.source[i] for i in idx], arrival=fixes.arrival[idx])


def usable_fix_index(fixes: Optional[PositionFixes]) -> Optional[int]:
    """Index of the first fix the estimators can take (finite, |x|, |y| <= MAX_FIX_POSITION_M, a
    positive definite horizontal covariance whose variances are at most MAX_FIX_POSITION_M^2:
    the C++ core's rule), or None."""
    if fixes is None:
        return None
    for i in range(len(fixes)):
        xy = fixes.xyz[i, :2]
        c = fixes.cov[i, :2, :2]
        if not (math.isfinite(float(fixes.t[i])) and np.all(np.isfinite(xy)) and np.all(np.isfinite(c))):
            continue
        if np.max(np.abs(xy)) > MAX_FIX_POSITION_M or max(c[0, 0], c[1, 1]) > MAX_FIX_POSITION_M ** 2:
            continue
        if c[0, 0] > 0 and c[1, 1] > 0 and c[0, 0] * c[1, 1] - c[0, 1] * c[1, 0] > 0:
            return i
    return None


def initial_from_fixes(fixes: Optional[PositionFixes]) -> Optional[Tuple[Tuple[float, float], float]]:
    """((x, y), std) of the first usable fix (:func:`usable_fix_index`): its position (m) and
    sqrt of the mean of its two horizontal variances (m), floored at MIN_FIX_STD_M. None without
    such a fix. (The start of a run is that fix minus the dead-reckoned displacement up to its
    stamp: :func:`gridnav.experiment.evaluate`.)"""
    i = usable_fix_index(fixes)
    if i is None:
        return None
    xy, c = fixes.xyz[i, :2], fixes.cov[i, :2, :2]
    return (float(xy[0]), float(xy[1])), max(MIN_FIX_STD_M, float(math.sqrt(0.5 * (c[0, 0] + c[1, 1]))))


def inside_log(fixes: Optional[PositionFixes], t_first: float, t_last: float, tolerance: float) -> np.ndarray:
    """(k,) bool: the fixes stamped inside [t_first - tolerance, t_last + tolerance] (the log's
    DVL span, tolerance = max_gap_s: the longest the estimators carry a velocity). The others
    are not fed: applied at the first (or after the last) DVL sample they would place the track
    where the vehicle was not (``outside_log`` in fixes.csv, counted in the run's notes)."""
    if fixes is None:
        return np.zeros(0, dtype=bool)
    return (fixes.t >= t_first - tolerance) & (fixes.t <= t_last + tolerance)


def _record_index(records: Optional[dict]) -> Dict[tuple, int]:
    """(t, x, y, source) -> index of the last record of that fix (a re-run records it again)."""
    index: Dict[tuple, int] = {}
    if not records:
        return index
    for i, (t, x, y, s) in enumerate(zip(records["t"], records["x"], records["y"], records["source"])):
        index[(float(t), float(x), float(y), str(s))] = i
    return index


def fix_table(fixes: Optional[PositionFixes], used: np.ndarray, records: Optional[dict],
              outside: Optional[np.ndarray] = None) -> dict:
    """Columns of fixes.csv (see FIXES_CSV_COLUMNS and the module docstring): every fix of the log,
    fed (``status`` "used"), withheld, or stamped outside the log's span (``outside_log``, where
    outside is True: not fed, :func:`inside_log`), with each estimator's decision (words) and
    Mahalanobis distance (NaN where there is none)."""
    k = 0 if fixes is None else len(fixes)
    out: Dict[str, list] = {c: [] for c in FIXES_CSV_COLUMNS}
    index = _record_index(records)
    for i in range(k):
        x, y, z = (float(v) for v in fixes.xyz[i])
        out["t"].append(float(fixes.t[i]))
        out["arrival"].append(float(fixes.arrival[i]))
        out["x"].append(x)
        out["y"].append(y)
        out["z"].append(z)
        out["source"].append(fixes.source[i])
        out["status"].append("used" if used[i] else
                             "outside_log" if outside is not None and outside[i] else "withheld")
        j = index.get((float(fixes.t[i]), x, y, fixes.source[i])) if used[i] else None
        for name in ESTIMATORS:
            if not used[i]:
                decision, distance = "", float("nan")
            elif j is None:
                decision, distance = "invalid", float("nan")
            else:
                decision = DECISION_NAMES.get(int(records[name][j]), str(int(records[name][j])))
                distance = float(records[f"{name}_mahalanobis"][j])
            out[name].append(decision)
            out[f"{name}_mahalanobis"].append(distance)
    return out


def _cell(value) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else f"{value:.9f}"
    return str(value)


def write_fixes_csv(path, table: dict) -> str:
    """Write a :func:`fix_table` as CSV (header FIXES_CSV_COLUMNS; NaN as an empty cell) through
    :func:`gridnav.outputs.write_text` (atomic). Returns the path."""
    from .outputs import write_text
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(FIXES_CSV_COLUMNS)
    for row in zip(*(table[c] for c in FIXES_CSV_COLUMNS)):
        writer.writerow([_cell(v) for v in row])
    return write_text(Path(path), buf.getvalue())


def decision_masks(table: dict, estimator: str = "grid") -> Dict[str, np.ndarray]:
    """Boolean masks over the table's rows for the plots: "accepted" (accepted or recovered by
    ``estimator``), "rejected", "withheld", "not used" (not_seen or invalid)."""
    status = np.array(table["status"], dtype=object)
    decision = np.array(table[estimator], dtype=object)
    used = status == "used"
    return {"accepted": used & np.isin(decision, ["accepted", "recovered"]),
            "rejected": used & (decision == "rejected"),
            "not used": (used & np.isin(decision, ["not_seen", "invalid"])) | (status == "outside_log"),
            "withheld": status == "withheld"}


def counts_by_source(table: dict) -> List[str]:
    """One sentence per source: fixes used / withheld and what the grid cells, EKF and fusion did."""
    out = []
    sources = list(dict.fromkeys(table["source"]))
    status = np.array(table["status"], dtype=object)
    src = np.array(table["source"], dtype=object)
    for s in sources:
        rows = src == s
        used = rows & (status == "used")
        outside = rows & (status == "outside_log")
        parts = [f"{int(used.sum())} used", f"{int((rows & (status == 'withheld')).sum())} withheld"]
        if outside.any():
            parts.append(f"{int(outside.sum())} outside the log's time span (not fed)")
        for name in ESTIMATORS:
            d = np.array(table[name], dtype=object)[used]
            parts.append(f"{name}: {int(np.isin(d, ['accepted', 'recovered']).sum())} accepted, "
                         f"{int((d == 'rejected').sum())} rejected")
        out.append(f"fixes from {s}: " + ", ".join(parts))
    return out
