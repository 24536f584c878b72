"""Two sensors on one topic (or in one file): interleaved sources of DVL or IMU samples.

gridnav reads one DVL and one IMU. Two IMUs (or DVLs) publishing on one topic interleave their
samples: sorted by stamp, the heading (or velocity) jumps between the two sensors at every
sample, and the estimators follow neither. Two checks, refusing the log (LogReadError) with the
sources found and how to pick one:

- frame ids (bags, :func:`pick_frame_id`): messages of one topic with different
  ``header.frame_id`` are refused, listing the frame ids and their message counts, unless one
  is picked (``dvl_frame_id`` / ``imu_frame_id`` of :func:`gridnav.io.bag.read_bag`,
  ``--dvl-frame-id`` / ``--imu-frame-id``): only its messages are then read, the others are
  counted in the report. A CSV file may name its rows' sensor in a column (the mapping's
  ``[dvl]`` / ``[heading]`` ``source_column``, picked by ``source``): :func:`pick_source`.
- values (every reader, :func:`check_alternating`, where frame ids are equal or absent):
  samples that alternate between two disagreeing values. A single sensor moves smoothly (its
  step to the next sample is about half the step two samples on) or noisily (about equal);
  two interleaved sensors that disagree step far between neighbours and little two samples
  on. Refused where, over at least MIN_SAMPLES samples, the median step to the next sample
  exceeds the threshold (ALTERNATING_YAW_RAD for a heading, ALTERNATING_SPEED_MPS for a
  velocity) and ALTERNATING_RATIO times the median step two samples on.
- intervals (every reader, :func:`interval_warning`): stamps whose intervals alternate short
  and long (two sensors at one rate, a fixed offset apart, whose values agree) are a warning
  (``--strict``: exit 3): every long interval would otherwise be a spurious gap.
"""
from __future__ import annotations

import math
from collections import Counter
from typing import List, Optional, Sequence, Tuple

import numpy as np

from ..angles import wrap_angle
from .errors import LogReadError

#: Fewest samples the value check looks at.
MIN_SAMPLES = 20
#: A median neighbour step of the heading beyond this (rad, 5 deg) ...
ALTERNATING_YAW_RAD = np.deg2rad(5.0)
#: ... or of the horizontal velocity beyond this (m/s) ...
ALTERNATING_SPEED_MPS = 0.05
#: ... and this many times the median step two samples on: two interleaved sources.
ALTERNATING_RATIO = 4.0
#: Intervals alternating short and long (the long this many times the short, in this share of
#: the positions): two interleaved sources whose values agree (a warning).
INTERVAL_RATIO = 4.0
INTERVAL_SHARE = 0.9


def frame_id_listing(frame_ids: Sequence[str]) -> str:
    """"'a' (n samples), 'b' (m samples)", most frequent first."""
    return ", ".join(f"{fid!r} ({n} samples)" for fid, n in Counter(frame_ids).most_common())


def pick_frame_id(frame_ids: Sequence[str], wanted: Optional[str], where: str, option: str) -> np.ndarray:
    """Which messages of one topic to read: (n,) bool.

    frame_ids: each message's header.frame_id ("" where it has none); wanted: the frame id to
    keep, or None (every message, refused when the topic carries several frame ids); where:
    the topic as the messages name it ("DVL topic /dvl/twist"); option: the option that picks
    one (``--dvl-frame-id``). LogReadError naming the frame ids found and the option."""
    found = sorted(set(frame_ids))
    example = f"{option} {found[0] if found else 'ID'}"
    return pick_source(frame_ids, wanted, where, "header.frame_id", "frame id", f"{option} ID (e.g. {example})",
                       option)


def pick_source(labels: Sequence[str], wanted: Optional[str], where: str, told_by: str, what: str,
                how: str, option: str) -> np.ndarray:
    """Which samples of one stream to read: (n,) bool, by each sample's source label (a frame
    id, a CSV source column). wanted: the label to keep, or None (every sample, refused when the
    labels differ); told_by: what holds the labels ("header.frame_id", "column 'sensor'"); what:
    a label's name in messages ("frame id"); how: how to pick one; option: the option or key
    that picked `wanted`. LogReadError naming the labels
    found (with their counts) and how to pick one."""
    ids = np.asarray(list(labels), dtype=object)
    found = sorted(set(ids.tolist()))
    if wanted is None:
        if len(found) > 1:
            raise LogReadError(
                f"{where}: samples from {len(found)} sources, told apart by their {told_by}: "
                f"{frame_id_listing(ids.tolist())}. Two sensors in one stream interleave their samples and the "
                f"estimators follow neither; read one with {how}")
        return np.ones(ids.size, dtype=bool)
    keep = ids == wanted
    if not np.any(keep):
        raise LogReadError(f"{where}: no sample with {what} {wanted!r} ({option}); the {what}s found: "
                           f"{frame_id_listing(ids.tolist()) or 'none (no samples)'}")
    return keep


def _alternates(step1: np.ndarray, step2: np.ndarray, threshold: float) -> bool:
    if step1.size < MIN_SAMPLES - 1 or step2.size == 0:
        return False
    m1, m2 = float(np.median(step1)), float(np.median(step2))
    return m1 > threshold and m1 > ALTERNATING_RATIO * m2


def check_alternating(kind: str, t: np.ndarray, values: np.ndarray, where: str, how: str,
                      frame_ids: Optional[Sequence[str]] = None) -> None:
    """LogReadError where the samples (sorted by stamp t) alternate between two disagreeing
    sources (see the module docstring). kind: "yaw" (values (n,) rad) or "velocity" (values
    (n, 2+) m/s, horizontal part used; rows with a NaN left out); where: the source; how: what
    to do about it; frame_ids: the frame id(s) the messages carry, for the message."""
    with np.errstate(over="ignore", invalid="ignore"):  # huge values: inf steps, no RuntimeWarning
        _check_alternating(kind, t, values, where, how, frame_ids)


def _check_alternating(kind: str, t: np.ndarray, values: np.ndarray, where: str, how: str,
                       frame_ids: Optional[Sequence[str]]) -> None:
    t = np.asarray(t, dtype=float)
    order = np.argsort(t, kind="stable")
    if kind == "yaw":
        y = np.asarray(values, dtype=float)[order]
        y = y[np.isfinite(y)]
        s1, s2 = np.abs(wrap_angle(np.diff(y))), np.abs(wrap_angle(y[2:] - y[:-2]))
        threshold, unit, scale = ALTERNATING_YAW_RAD, "deg", 180.0 / np.pi
        even, odd = y[0::2], y[1::2]
        k = min(even.size, odd.size)
        apart = float(np.median(np.abs(wrap_angle(odd[:k] - even[:k])))) if k else 0.0
    else:
        v = np.asarray(values, dtype=float).reshape(len(t), -1)[order, :2]
        v = v[np.all(np.isfinite(v), axis=1)]
        s1 = np.linalg.norm(np.diff(v, axis=0), axis=1)
        s2 = np.linalg.norm(v[2:] - v[:-2], axis=1)
        threshold, unit, scale = ALTERNATING_SPEED_MPS, "m/s", 1.0
        even, odd = v[0::2], v[1::2]
        k = min(len(even), len(odd))
        apart = float(np.median(np.linalg.norm(odd[:k] - even[:k], axis=1))) if k else 0.0
    if not _alternates(s1, s2, threshold):
        return
    ids: List[str] = sorted(set(frame_ids or []))
    if frame_ids is None:
        same = ""
    else:
        same = (f", all with frame id {ids[0]!r}" if len(ids) == 1 and ids[0]
                else ", without a frame id to tell them apart")
    what = "heading" if kind == "yaw" else "horizontal velocity"
    raise LogReadError(
        f"{where}: the {what} alternates between two sources from one sample to the next (median step "
        f"{np.median(s1) * scale:.3g} {unit} to the next sample, {np.median(s2) * scale:.3g} {unit} two samples on; "
        f"even and odd samples {apart * scale:.3g} {unit} apart){same}: two sensors interleaved in one "
        f"{'topic' if 'topic' in where else 'file'}, which the estimators cannot follow; {how}")


def alternating_intervals(t: np.ndarray) -> Optional[Tuple[float, float]]:
    """(short, long) median intervals (s) where the intervals between the stamps (sorted,
    repeats left out) alternate, short and long, in at least INTERVAL_SHARE of the even and of the
    odd positions, the long at least INTERVAL_RATIO times the short: two sensors interleaved (at
    one rate, a fixed offset apart), which makes every long interval a "gap" of the stream;
    None otherwise."""
    t = np.unique(np.asarray(t, dtype=float))
    with np.errstate(over="ignore", invalid="ignore"):
        dt = np.diff(t)
    if dt.size < MIN_SAMPLES:
        return None
    even, odd = dt[0::2], dt[1::2]
    short, long = sorted((float(np.median(even)), float(np.median(odd))))
    if not (short > 0 and long >= INTERVAL_RATIO * short):
        return None
    cut = math.sqrt(short * long)
    low, high = (even, odd) if np.median(even) < np.median(odd) else (odd, even)
    if np.mean(low < cut) >= INTERVAL_SHARE and np.mean(high > cut) >= INTERVAL_SHARE:
        return short, long
    return None


def interval_warning(t: np.ndarray, where: str, how: str) -> Optional[str]:
    """The warning about a stream whose intervals alternate (:func:`alternating_intervals`), or None."""
    found = alternating_intervals(t)
    if found is None:
        return None
    short, long = found
    return (f"{where}: the intervals between samples alternate between {short * 1e3:.3g} ms and {long * 1e3:.3g} ms: "
            "likely two sensors interleaved (the same rate, a fixed offset apart) whose values agree; every long "
            f"interval is then reported as a gap of the stream; {how}")


__all__ = ["alternating_intervals", "check_alternating", "frame_id_listing", "interval_warning", "pick_frame_id",
           "pick_source"]
