"""Trajectories in TUM format, for trajectory evaluation tools such as ``evo``.

One pose a line, ``timestamp tx ty tz qx qy qz qw``: the time in seconds, the position in metres
and the orientation as a unit quaternion (x, y, z, w) of the body in the world frame, separated
by spaces (the TUM RGB-D benchmark's format, which ``evo_ape tum`` / ``evo_rpe tum`` read).
Lines starting with ``#`` are comments.

gridnav writes world ENU positions (x east, y north, z up) and, where an estimator has a
heading, the rotation about z by it (yaw from east, counter-clockwise; roll and pitch are not
estimated and are written 0); the identity where it has none. Rows whose time or position is
not finite are left out (TUM has no missing values), counted by :func:`write_tum`.

:func:`write_run_tum` writes one file per estimator of a run (``grid.tum``, ``ekf.tum`` when
the EKF ran, ``dead_reckoning.tum``, ``fusion.tum`` where the fusion took fixes, ``smoothed.tum``
where the run was smoothed) and ``reference.tum`` when the log has a reference (at the
reference's own samples, not interpolated) or, without one, from the withheld fixes (at their
own times; ``evo_ape tum reference.tum fusion.tum`` then works on a real log without truth),
atomically (:mod:`gridnav.outputs`).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np

__all__ = ["TUM_FILES", "read_tum", "write_run_tum", "write_tum", "yaw_to_quaternion"]

#: Estimator key (as in metrics.json) -> file name, and the reference's file name.
TUM_FILES = {"grid": "grid.tum", "ekf": "ekf.tum", "dead_reckoning": "dead_reckoning.tum",
             "fusion": "fusion.tum", "smoothed": "smoothed.tum", "reference": "reference.tum"}


def yaw_to_quaternion(yaw) -> np.ndarray:
    """(n,) yaw rad about z (up) -> (n, 4) quaternions (x, y, z, w); the identity where yaw is NaN."""
    yaw = np.asarray(yaw, dtype=float).reshape(-1)
    half = np.where(np.isfinite(yaw), yaw, 0.0) / 2.0
    q = np.zeros((len(yaw), 4))
    q[:, 2] = np.sin(half)
    q[:, 3] = np.cos(half)
    return q


def write_tum(path, t, xyz, q_xyzw=None, *, comment: Optional[str] = None) -> Tuple[str, int]:
    """Write a TUM trajectory file atomically; returns (path, rows left out).

    t: (n,) s. xyz: (n, 3) m, or (n, 2) (z = 0). q_xyzw: (n, 4) or None (identity); rows with a
    non-finite or zero quaternion get the identity. Rows whose time or position is not finite
    are left out. comment: a ``#`` header line (optional). Times are written with 9 decimals
    (1 ns), positions with 9 (1 nm), quaternions with 12.
    """
    from ..outputs import atomic_path
    t = np.asarray(t, dtype=float).reshape(-1)
    n = len(t)
    xyz = np.asarray(xyz, dtype=float).reshape(n, -1)
    if xyz.shape[1] == 2:
        xyz = np.column_stack([xyz, np.zeros(n)])
    if xyz.shape[1] != 3:
        raise ValueError(f"xyz must have shape (n, 3) or (n, 2), got {xyz.shape}")
    if q_xyzw is None:
        q = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    else:
        q = np.array(q_xyzw, dtype=float).reshape(n, 4)
        norm = np.linalg.norm(q, axis=1)
        bad = ~(np.isfinite(norm) & (norm > 0))
        q[bad] = (0.0, 0.0, 0.0, 1.0)
        q[~bad] /= norm[~bad, None]
    keep = np.isfinite(t) & np.all(np.isfinite(xyz), axis=1)
    lines = [] if comment is None else [f"# {line}" for line in comment.splitlines()]
    for ti, p, qi in zip(t[keep], xyz[keep], q[keep]):
        lines.append(f"{ti:.9f} {p[0]:.9f} {p[1]:.9f} {p[2]:.9f} "
                     f"{qi[0]:.12f} {qi[1]:.12f} {qi[2]:.12f} {qi[3]:.12f}")
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + ("\n" if lines else ""), encoding="utf-8")
    return str(path), int(n - np.count_nonzero(keep))


def read_tum(path) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a TUM trajectory file: (t (n,) s, xyz (n, 3) m, q_xyzw (n, 4)).

    Blank lines and ``#`` comments are skipped; values may be separated by spaces, tabs or
    commas. Raises ValueError naming the file and line of a row that is not 8 numbers.
    """
    path = Path(path)
    rows = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        parts = text.replace(",", " ").split()
        try:
            values = [float(p) for p in parts]
        except ValueError:
            values = []
        if len(values) != 8:
            raise ValueError(f"{path}: line {number}: a TUM row is 8 numbers (timestamp tx ty tz "
                             f"qx qy qz qw), got {line!r}")
        rows.append(values)
    data = np.array(rows, dtype=float).reshape(-1, 8)
    return data[:, 0], data[:, 1:4], data[:, 4:8]


def _column(values, n: int) -> np.ndarray:
    if values is None:
        return np.zeros(n)
    v = np.asarray(values, dtype=float).reshape(-1)
    if len(v) != n:
        return np.zeros(n)
    return np.where(np.isfinite(v), v, 0.0)


def write_run_tum(folder, result, truth=None, *, fusion: bool = False, reference_fixes=None) -> List[str]:
    """TUM files of a run into ``folder``: grid.tum, ekf.tum (when the EKF ran),
    dead_reckoning.tum, fusion.tum (with fusion True, where result has it: the fusion took
    fixes), smoothed.tum (where result.smoothed_xy is set as well) and, with a reference of 2
    or more samples, reference.tum, else with reference_fixes (a
    :class:`gridnav.data.PositionFixes`, the withheld fixes) reference.tum from them; returns
    the paths written.

    result: a :class:`gridnav.pipeline.RunResult`. Positions: ``grid_xy``, ``ekf_xy``,
    ``dr_xy`` with z = ``result.z`` (the run's depth estimate, up; 0 where it has none).
    Orientation: ``result.heading`` for grid cells and dead reckoning (they integrate with that
    heading), ``result.ekf_yaw`` for the EKF, ``result.heading`` plus the heading offset
    (``heading_offset``, ``smoothed_heading_offset``) for the fusion and the smoother. truth: the
    log's reference (:class:`gridnav.data.Trajectory`): its xy, z (0 where NaN) and yaw (identity
    where NaN). Withheld fixes have no orientation (identity); their z where finite, else the
    run's z interpolated to their times.
    """
    folder = Path(folder)
    t = np.asarray(result.t, dtype=float)
    n = len(t)
    z = _column(getattr(result, "z", None), n)
    heading = yaw_to_quaternion(result.heading)
    ekf_ran = result.config is None or bool(getattr(result.config, "ekf", True))
    series = [("grid", result.grid_xy, heading),
              ("ekf", result.ekf_xy, yaw_to_quaternion(result.ekf_yaw)) if ekf_ran else None,
              ("dead_reckoning", result.dr_xy, heading)]
    fusion_xy = getattr(result, "fusion_xy", None)
    if fusion and fusion_xy is not None:
        yaw = np.asarray(result.heading, dtype=float)
        series.append(("fusion", fusion_xy, yaw_to_quaternion(yaw + _column(result.heading_offset, n))))
        smoothed_xy = getattr(result, "smoothed_xy", None)
        if smoothed_xy is not None:
            series.append(("smoothed", smoothed_xy,
                           yaw_to_quaternion(yaw + _column(getattr(result, "smoothed_heading_offset", None), n))))
    files = []
    for entry in filter(None, series):
        key, xy, q = entry
        xyz = np.column_stack([np.asarray(xy, dtype=float).reshape(n, 2), z])
        path, _ = write_tum(folder / TUM_FILES[key], t, xyz, q,
                            comment=f"gridnav {key} estimate: timestamp tx ty tz qx qy qz qw "
                                    "(s, m world ENU, body orientation)")
        files.append(path)
    if truth is not None and len(truth) > 1:
        k = len(truth)
        xyz = np.column_stack([np.asarray(truth.xy, dtype=float).reshape(k, 2),
                               _column(getattr(truth, "z", None), k)])
        path, _ = write_tum(folder / TUM_FILES["reference"], truth.t, xyz,
                            yaw_to_quaternion(getattr(truth, "yaw", np.full(k, math.nan))),
                            comment="gridnav reference: timestamp tx ty tz qx qy qz qw "
                                    "(s, m world ENU, body orientation)")
        files.append(path)
    elif reference_fixes is not None and len(reference_fixes) > 0:
        ft = np.asarray(reference_fixes.t, dtype=float)
        fxyz = np.array(reference_fixes.xyz, dtype=float).reshape(len(ft), 3)
        no_z = ~np.isfinite(fxyz[:, 2])
        if np.any(no_z):
            fxyz[no_z, 2] = np.interp(ft[no_z], t, z) if n else 0.0
        path, _ = write_tum(folder / TUM_FILES["reference"], ft, fxyz, None,
                            comment="gridnav reference: the position fixes withheld from the estimators "
                                    "(--fix-period): timestamp tx ty tz qx qy qz qw (s, m world ENU; "
                                    "no orientation: identity)")
        files.append(path)
    return files
