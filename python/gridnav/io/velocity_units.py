"""DVL velocities checked against the data: a log in cm/s, mm/s or knots read as m/s.

Two checks, on the horizontal speed of the valid samples with a finite velocity:

- :func:`check_velocity_unit` (every reader, through :func:`gridnav.io.assemble.assemble_log`):
  a median speed above MAX_PLAUSIBLE_DVL_SPEED_MPS (10 m/s, beyond a DVL's measuring range and
  any underwater vehicle) is refused (LogReadError) naming the unit the data more likely has.
- :func:`speed_limit_findings` (the estimator's ``max_speed_mps``, :func:`gridnav.pipeline.run_log`
  and ``gridnav replay``): the estimators treat faster samples as invalid; when more than
  SPEED_LIMIT_ERROR_SHARE (half) of them exceed it, that is an error (the track would barely
  move: a zero trajectory when all do); more than SPEED_LIMIT_WARNING_SHARE (5 %) is a warning
  (``--strict``: exit 3), since the slower samples are then integrated in the wrong unit.

The likely unit (:func:`likely_units`): each of knots, cm/s and mm/s whose rescaled data would
have its 99th percentile within the limit and its median at or above MIN_MOVING_SPEED_MPS
(1 cm/s, a vehicle that moves), largest unit first; where none does, the message says the limit
is likely too low for the vehicle.
"""
from __future__ import annotations

import functools
from typing import List, Optional, Tuple

import numpy as np

#: No DVL measures, and no underwater vehicle moves, faster than this (m/s) for most of a log.
MAX_PLAUSIBLE_DVL_SPEED_MPS = 10.0
#: A rescaled median below this (m/s) makes a candidate unit unlikely (a vehicle that moves).
MIN_MOVING_SPEED_MPS = 0.01
#: Shares of the samples above max_speed_mps that make an error and a warning.
SPEED_LIMIT_ERROR_SHARE = 0.5
SPEED_LIMIT_WARNING_SHARE = 0.05
#: (unit, m/s per unit) a velocity read as m/s may really be in, largest first.
CANDIDATE_UNITS: Tuple[Tuple[str, float], ...] = (("knots", 0.514444), ("cm/s", 0.01), ("mm/s", 0.001))


def _quiet(func):
    """Run func without numpy RuntimeWarnings: speeds near 1e308 m/s overflow to inf in medians
    and percentiles, and are refused all the same."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with np.errstate(over="ignore", invalid="ignore"):
            return func(*args, **kwargs)
    return wrapper


def horizontal_speeds(v_body, valid) -> np.ndarray:
    """Horizontal speeds (m/s) of the valid samples with a finite horizontal velocity."""
    v = np.asarray(v_body, dtype=float).reshape(-1, 3)
    ok = np.asarray(valid, dtype=bool) & np.all(np.isfinite(v[:, :2]), axis=1)
    with np.errstate(over="ignore"):  # (beyond 1e308 m/s: inf, refused all the same)
        return np.hypot(v[ok, 0], v[ok, 1])


@_quiet
def likely_units(speeds: np.ndarray, limit: float) -> List[Tuple[str, float, float]]:
    """[(unit, median m/s, 99th percentile m/s), ...] of the candidate units under which the
    speeds (read as m/s) would be plausible; largest unit first (see the module docstring)."""
    if speeds.size == 0:
        return []
    median, p99 = float(np.median(speeds)), float(np.percentile(speeds, 99))
    return [(u, median * f, p99 * f) for u, f in CANDIDATE_UNITS
            if p99 * f <= limit and median * f >= MIN_MOVING_SPEED_MPS]


def _unit_phrase(speeds: np.ndarray, limit: float) -> str:
    shown = " or ".join(f"{u} (then median {m:.3g} m/s, 99th percentile {p:.3g} m/s)"
                        for u, m, p in likely_units(speeds, limit))
    return f"the velocities are more likely in {shown}" if shown else ""


@_quiet
def check_velocity_unit(v_body, valid, where: str, fix_hint: str) -> None:
    """LogReadError where the median horizontal speed of the valid samples exceeds
    MAX_PLAUSIBLE_DVL_SPEED_MPS, naming the likely unit; where: the source (file, topic);
    fix_hint: how to set the unit (a mapping key, a driver)."""
    from .errors import LogReadError
    speeds = horizontal_speeds(v_body, valid)
    if speeds.size == 0:
        return
    median = float(np.median(speeds))
    if median <= MAX_PLAUSIBLE_DVL_SPEED_MPS:
        return
    raise LogReadError(
        f"{where}: the median horizontal DVL speed is {median:.4g} m/s over {speeds.size} valid samples, "
        f"beyond any DVL's range and any underwater vehicle (more than {MAX_PLAUSIBLE_DVL_SPEED_MPS:g} m/s): "
        f"{_unit_phrase(speeds, MAX_PLAUSIBLE_DVL_SPEED_MPS) or 'the values are in another unit, or are no velocities'}"
        f"; {fix_hint}")


@_quiet
def speed_limit_findings(v_body, valid, max_speed_mps: float, name: str) -> Tuple[Optional[str], List[str]]:
    """(error or None, warnings) about the valid samples faster than max_speed_mps (which the
    estimators treat as invalid); see the module docstring for the shares."""
    speeds = horizontal_speeds(v_body, valid)
    if speeds.size == 0:
        return None, []
    over = int(np.count_nonzero(speeds > max_speed_mps))
    share = over / speeds.size
    if share <= SPEED_LIMIT_WARNING_SHARE:
        return None, []
    median = float(np.median(speeds))
    text = (f"log {name!r}: {over} of {speeds.size} valid DVL samples ({100 * share:.1f} %) are faster than "
            f"max_speed_mps = {max_speed_mps:g} m/s (median speed {median:.4g} m/s, largest "
            f"{float(np.max(speeds)):.4g} m/s): the estimators treat them as invalid")
    unit = _unit_phrase(speeds, max_speed_mps)
    if unit:
        cause = (f"{unit} (set the unit where the log is read: velocity_unit in a CSV mapping's [dvl] section, "
                 "or the DVL driver); if the vehicle is really that fast, raise max_speed_mps")
    else:
        cause = ("no other unit (knots, cm/s, mm/s) makes these speeds those of a moving vehicle, so max_speed_mps "
                 f"is likely too low for this one: raise it (--param max_speed_mps=...; the 99th percentile is "
                 f"{float(np.percentile(speeds, 99)):.4g} m/s)")
    if share > SPEED_LIMIT_ERROR_SHARE:
        return (f"{text}, so the track would {'not move at all' if over == speeds.size else 'barely move'}: "
                f"{cause}"), []
    return None, [f"{text} and integrate the others, likely in the same wrong unit: {cause}"]


__all__ = ["CANDIDATE_UNITS", "MAX_PLAUSIBLE_DVL_SPEED_MPS", "check_velocity_unit", "horizontal_speeds",
           "likely_units", "speed_limit_findings"]
