"""Absolute position fixes in a run: withholding some (``--fix-period``) as an independent
reference, the start at the first fix, and the per-fix table (``fixes.csv``).

``--fix-period S``: each source's fixes are cut into windows of S seconds of measurement time,
the first window starting at that source's first fix, and only the first fix of each window is
fed to the estimators; the rest are withheld. Each source is thinned on its own (a USBL fix
first in every window does not crowd out the GPS), and ``--fix-period SOURCE=S`` gives one
source its own period (the plain number stays the period of the others; without one they are
fed in full). ``--holdout-topic SOURCE``: none of that source's fixes is fed (all of them are the
reference). ``--holdout-every N``: every Nth fix of each source (of those the periods left) is
withheld. These make a :class:`FixSelection`. Withheld fixes are never seen by any estimator:
where the log has no truth they are the reference of the metrics (errors of the estimates at the
withheld fixes' times, see :mod:`gridnav.metrics`), so a log with GPS or USBL can be evaluated
without ground truth. Their own noise is part of those errors; points flagged as outliers of the
reference (:func:`gridnav.metrics.flag_reference_outliers`) are left out of the max error.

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
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from .data import PositionFixes

__all__ = ["ESTIMATORS", "DECISION_NAMES", "FixSelection", "check_fix_period", "thin_fixes", "subset_fixes",
           "initial_from_fixes",
           "fix_table", "write_fixes_csv", "FIXES_CSV_COLUMNS", "decision_tally",
           "systematic_rejections", "inside_log", "MAX_FIX_POSITION_M", "MIN_FIX_STD_M"]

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


def _period_value(value, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} must be a number of seconds > 0 (or SOURCE=S), got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{what} must be a finite number of seconds > 0, got {value!r}")
    return v


def check_fix_period(period) -> Union[None, float, Dict[str, float]]:
    """``--fix-period`` checked: None; a number (s, > 0; every source); or per source, a dict
    {source: s} or a list of ``"S"`` / ``"SOURCE=S"`` strings (``["/usbl/pose=60", "10"]``: 60 s
    for the USBL, 10 s for every other source; the dict's key ``"*"`` holds the plain value).
    ValueError naming --fix-period otherwise."""
    if period is None:
        return None
    if isinstance(period, str):
        period = [period]
    if isinstance(period, dict):
        out = {str(k): _period_value(v, f"--fix-period {k}=") for k, v in period.items()}
    elif isinstance(period, (list, tuple)):
        out = {}
        for item in period:
            text = str(item).strip()
            source, sep, value = text.rpartition("=")
            if sep and not source.strip():
                raise ValueError(f"--fix-period SOURCE=S needs a source before '=', got {text!r}")
            key = source.strip() if sep else "*"
            if key in out:
                raise ValueError(f"--fix-period given twice for {'every source' if key == '*' else key}")
            out[key] = _period_value(value if sep else text, "--fix-period")
    else:
        return _period_value(period, "--fix-period")
    if not out:
        return None
    if set(out) == {"*"}:
        return out["*"]
    return out


def check_holdout_every(n) -> Optional[int]:
    """``--holdout-every N``: None or an integer >= 2 (N = 1 would withhold every fix)."""
    if n is None:
        return None
    try:
        f = float(n)
    except (TypeError, ValueError):
        f = float("nan")
    if isinstance(n, bool) or not (math.isfinite(f) and f.is_integer() and f >= 2):
        raise ValueError(f"--holdout-every must be an integer >= 2 (every Nth fix of each source is "
                         f"withheld), got {n!r}")
    return int(f)


@dataclass(frozen=True)
class FixSelection:
    """Which fixes are fed to the estimators and which are withheld (the reference without a truth).

    period: s for every source (each source thinned on its own windows), or None.
    periods: ((source, s), ...) per source, over ``period``.
    holdout_topics: sources none of whose fixes is fed (``--holdout-topic``).
    holdout_every: N: every Nth fix of each source (of those the periods left) is withheld.
    """

    period: Optional[float] = None
    periods: Tuple[Tuple[str, float], ...] = ()
    holdout_topics: Tuple[str, ...] = ()
    holdout_every: Optional[int] = None

    @classmethod
    def build(cls, fix_period=None, holdout_topics: Sequence[str] = (), holdout_every=None) -> "FixSelection":
        """From the option values (checked: :func:`check_fix_period`, :func:`check_holdout_every`)."""
        checked = check_fix_period(fix_period)
        if isinstance(checked, dict):
            period, periods = checked.get("*"), tuple((k, v) for k, v in checked.items() if k != "*")
        else:
            period, periods = checked, ()
        topics = []
        if isinstance(holdout_topics, str):
            holdout_topics = [holdout_topics]
        for topic in holdout_topics or ():
            if not str(topic).strip():
                raise ValueError("--holdout-topic must name a fix source (got an empty string)")
            topics.append(str(topic).strip())
        held = set(topics) & {k for k, _ in periods}
        if held:
            raise ValueError(f"--holdout-topic {sorted(held)[0]} withholds every fix of that source: "
                             "a --fix-period for it has no effect; give one of the two")
        return cls(period, periods, tuple(topics), check_holdout_every(holdout_every))

    @property
    def is_all(self) -> bool:
        """True when every fix is fed."""
        return self.period is None and not self.periods and not self.holdout_topics and self.holdout_every is None

    def period_of(self, source: str) -> Optional[float]:
        return dict(self.periods).get(source, self.period)

    def check_sources(self, sources: Sequence[str]) -> None:
        """ValueError when a named source (--holdout-topic, --fix-period SOURCE=S) is not a fix source
        of the log."""
        known = list(dict.fromkeys(sources))
        for name, option in [(t, "--holdout-topic") for t in self.holdout_topics] + \
                            [(k, "--fix-period") for k, _ in self.periods]:
            if name not in known:
                raise ValueError(f"{option} {name}: no fix of the log comes from {name!r}; its fix sources: "
                                 f"{', '.join(known) or 'none'}")

    def describe(self) -> str:
        """For the notes: e.g. ``--fix-period 60 (each source), /usbl/pose=10; --holdout-topic /gps/fix``."""
        parts = []
        if self.period is not None or self.periods:
            items = ([f"{self.period:g} s (each source)"] if self.period is not None else []) + \
                    [f"{k}={v:g} s" for k, v in self.periods]
            parts.append("--fix-period " + ", ".join(items))
        if self.holdout_topics:
            parts.append("--holdout-topic " + ", ".join(self.holdout_topics))
        if self.holdout_every is not None:
            parts.append(f"--holdout-every {self.holdout_every}")
        return "; ".join(parts) or "every fix fed"


def as_selection(selection) -> FixSelection:
    """A FixSelection of a FixSelection, None (every fix), a number or a per-source period."""
    if isinstance(selection, FixSelection):
        return selection
    return FixSelection.build(selection)


def _windows(t: np.ndarray, period: float) -> np.ndarray:
    """(k,) bool: the first fix of each window of ``period`` s, the first window at t[0]."""
    # 1e-9 of a window: a fix on a window's edge opens it, whatever the division rounds to.
    window = np.floor((t - t[0]) / period + 1e-9).astype(np.int64)
    used = np.ones(t.size, dtype=bool)
    used[1:] = window[1:] != window[:-1]
    return used


def thin_fixes(fixes: Optional[PositionFixes], period) -> np.ndarray:
    """(k,) bool: the fixes to feed (True) under a :class:`FixSelection` (or a ``--fix-period``
    value: a number, per source, or None: every fix); see the module docstring. Fixes must be
    sorted by measurement time (readers sort them)."""
    k = 0 if fixes is None else len(fixes)
    selection = as_selection(period)
    used = np.ones(k, dtype=bool)
    if selection.is_all or k == 0:
        return used
    src = np.array(fixes.source, dtype=object)
    for source in dict.fromkeys(fixes.source):
        rows = np.flatnonzero(src == source)
        if source in selection.holdout_topics:
            used[rows] = False
            continue
        p = selection.period_of(source)
        if p is not None:
            used[rows] = _windows(np.asarray(fixes.t, float)[rows], p)
        if selection.holdout_every is not None:
            fed = rows[used[rows]]
            used[fed[selection.holdout_every - 1::selection.holdout_every]] = False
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


#: A source's fixes are "rejected systematically" when at least this share of the fixes an
#: estimator decided on was rejected, by every estimator that decided on at least
#: SYSTEMATIC_MIN_FIXES of them.
SYSTEMATIC_SHARE = 0.5
SYSTEMATIC_MIN_FIXES = 5
#: The likely causes named by the warning.
SYSTEMATIC_CAUSE = ("likely cause: the frames (--world/--imu-frames of the source or the IMU, --dvl-frames), "
                    "the datum (--datum: NavSatFix fixes and poses about different origins) or a heading "
                    "offset (--heading-offset)")


def decision_tally(table: dict) -> Dict[str, Dict[str, Tuple[int, int]]]:
    """{source: {estimator: (accepted, rejected)}} over the fed fixes of a :func:`fix_table`
    (recovered counts as accepted; not_seen and invalid are left out)."""
    out: Dict[str, Dict[str, Tuple[int, int]]] = {}
    status = np.array(table["status"], dtype=object)
    src = np.array(table["source"], dtype=object)
    for s in dict.fromkeys(table["source"]):
        used = (src == s) & (status == "used")
        out[s] = {}
        for name in ESTIMATORS:
            d = np.array(table[name], dtype=object)[used]
            out[s][name] = (int(np.isin(d, ["accepted", "recovered"]).sum()), int((d == "rejected").sum()))
    return out


def systematic_rejections(tally: Dict[str, Dict[str, Tuple[int, int]]],
                          share: float = SYSTEMATIC_SHARE,
                          min_fixes: int = SYSTEMATIC_MIN_FIXES) -> List[str]:
    """One warning per source whose fixes every estimator (that decided on at least min_fixes of
    them) rejected at least ``share`` of, with the counts and the likely cause; [] otherwise.

    tally: {source: {estimator: (accepted, rejected)}} (:func:`decision_tally`, or the ROS
    node's running counts). Used by ``gridnav replay`` (a warning: ``--strict`` exits 3) and by
    the node's "fix input" diagnostics.
    """
    if not (0.0 < share <= 1.0):
        raise ValueError(f"share must be in (0, 1], got {share!r}")
    if int(min_fixes) < 1:
        raise ValueError(f"min_fixes must be >= 1, got {min_fixes!r}")
    out = []
    for source, per in tally.items():
        decided = {e: (a, r) for e, (a, r) in per.items() if a + r >= min_fixes}
        if not decided or not all(r >= share * (a + r) for a, r in decided.values()):
            continue
        counts = ", ".join(f"{e} {r} of {a + r}" for e, (a, r) in decided.items())
        out.append(f"fixes from {source} rejected systematically ({counts} rejected by the gate); "
                   f"{SYSTEMATIC_CAUSE}")
    return out
