"""Turn converted per-sample arrays into the shared containers, with the reader's report.

Both the bag reader and the CSV reader collect samples already converted to body FLU / world
ENU, then call :func:`assemble_log`, so both report the same keys in ``SensorLog.report``:

- ``dvl_count``, ``imu_count``, ``truth_count``: samples kept (after sorting/de-duplication).
- ``<stream>_reordered``: samples that arrived with a stamp earlier than one already seen
  (they are sorted into place); ``<stream>_duplicates_dropped``: exact repeated stamps dropped
  (the first one is kept).
- ``<stream>_gap_threshold_s`` and ``<stream>_gaps``: [(t_before, t_after), ...] holes longer
  than the threshold (explicit, or 5 x the median interval).
- ``dvl_invalid``: samples kept with ``valid=False`` (flagged by the DVL, or a non-finite
  velocity); the estimators skip and count them, they are never integrated.
- ``dvl_default_cov``: samples whose covariance was unknown and set to the default std.
  A log whose median horizontal DVL speed exceeds 10 m/s is refused naming the unit the data
  more likely has (:func:`gridnav.io.velocity_units.check_velocity_unit`; the DVL dict may
  carry ``"unit_hint"``, how to set the unit, for that message).
- ``dvl_before_first_imu``, ``dvl_after_last_imu``: DVL samples outside the IMU time span,
  which have no heading. The streaming estimator (:mod:`gridnav.pipeline`) interpolates the
  heading itself between the IMU samples that bracket each DVL stamp; it drops these samples
  and counts them in its stats (``dvl_before_heading``, ``dvl_no_heading``).
  :func:`gridnav.io.timesync.interpolate_heading`, for users of the arrays, gives NaN there.
- ``fixes_count`` (fixes kept), ``fixes_by_source`` ({source: fixes kept}),
  ``fixes_reordered``, ``fixes_duplicates_dropped`` (a repeated stamp within one source);
  ``depth_count``, ``depth_reordered``, ``depth_duplicates_dropped``, ``depth_gap_threshold_s``,
  ``depth_gaps``: where the log has fixes or depth.
- ``notes``: list of sentences about anything else a user should know.
- ``warnings``: list of sentences about what may make the result wrong (printed, written to
  summary.json and report.md, and failing ``gridnav replay --strict``).
- ``clock_jumps``: [{"stream", "source", "index", "t_before", "t_after", "step_s",
  "record_step_s", "direction"}, ...] (see :func:`gridnav.io.timesync.find_clock_jumps`), and
  ``time_source`` set to "receive" when they made the reader fall back (below).

Clock jumps, checked once per stream for every stream kind (:func:`check_clocks`): a stream's
stamps that step back (or forward, while its recording clock did not) would, once sorted,
interleave two time spans.  Where every stream has a recording clock (a bag's receive time,
``"t_record"`` in the stream's dict) the whole log is read on it instead, so that all streams
stay on one clock, as ``--receive-time`` would, with a warning.  Where there is none (CSV
rows), a backward jump is refused with a LogReadError naming the file and lines, and a forward
step beyond ROW_ORDER_FORWARD_JUMP_S is a warning (a pause of the logger or a jump: a CSV
cannot tell).  Stream dicts may carry ``"source"`` (a text naming the topic or file) and
``"lines"`` ((n,) file line numbers) for these messages.

Two sensors in one stream (:mod:`gridnav.io.sources`): DVL velocities or IMU headings that
alternate between two disagreeing values from one sample to the next are refused (LogReadError
naming the stream; a stream dict may carry ``"frame_ids"``, the frame ids of its messages, and
``"source_hint"``, how to pick one sensor, for that message); stamps whose intervals alternate
short and long (two sensors whose values agree) are a warning.

The reader adds its own keys (source, format, time_source, frames, topics/files, messages).
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from ..data import DepthSamples, DvlSamples, ImuSamples, PositionFixes, SensorLog, Trajectory
from . import timesync
from .errors import LogReadError
from .sources import check_alternating, interval_warning
from .velocity_units import check_velocity_unit

#: How many clock jumps a message spells out (the report lists them all).
_JUMPS_SHOWN = 3


def _describe_jump(stream: dict, name: str, jump: dict) -> str:
    source = stream.get("source") or name
    step = abs(jump["step_s"])
    where = f"at sample {jump['index']}"
    lines = stream.get("lines")
    if lines is not None:
        where = f"from line {int(lines[jump['index'] - 1])} to line {int(lines[jump['index']])}"
    text = (f"{source}: the time steps {jump['direction'].rstrip('?')} {step:.3f} s "
            f"({jump['t_before']:.3f} -> {jump['t_after']:.3f} s) {where}")
    if jump["record_step_s"] is not None:
        text += f" while the recording went on {jump['record_step_s']:.3f} s"
    return text


def check_clocks(streams: dict, report: dict) -> dict:
    """Find clock jumps in every stream and handle them (see the module docstring).

    streams: {name: stream dict with "t" (n,) in recording order, optional "t_record",
    "source", "lines"; or None}. Returns the streams, with "t" replaced by "t_record" in every
    stream when the log falls back to its recording clock. Updates report (clock_jumps,
    time_source, warnings); raises LogReadError for a backward jump without a recording clock.
    """
    present = {k: v for k, v in streams.items() if v is not None}
    found = []
    for name, stream in present.items():
        for jump in timesync.find_clock_jumps(stream["t"], stream.get("t_record")):
            found.append((name, stream, jump))
    if not found:
        return streams
    report["clock_jumps"] = [dict(j, stream=name, source=str(st.get("source") or name))
                             for name, st, j in found]
    warnings = report.setdefault("warnings", [])

    def listing(items):
        shown = "; ".join(_describe_jump(st, name, j) for name, st, j in items[:_JUMPS_SHOWN])
        more = len(items) - _JUMPS_SHOWN
        return shown + (f"; and {more} more (see clock_jumps in summary.json)" if more > 0 else "")

    if all(st.get("t_record") is not None for st in present.values()):
        warnings.append(
            f"clock jump: {listing(found)}. Sorted by stamp, the stream would interleave two time "
            "spans, so every stream of this log was read on its receive time instead (as with "
            "--receive-time).")
        report["time_source"] = "receive"
        report["time_source_reason"] = "clock jump in the header stamps"
        return {k: (None if v is None else dict(v, t=np.asarray(v["t_record"], float)))
                for k, v in streams.items()}
    back = [item for item in found if item[2]["direction"] == "back"]
    if back:
        raise LogReadError(
            f"{listing(back)}: the clock jumped back, or the rows are not in recording order. "
            "Sorted by time, the file would interleave two time spans, so it is not read. If the "
            "rows are merely out of order, sort the file by time; if the logger's clock was reset, "
            "split the files at that moment and replay the parts.")
    warnings.append(f"possible clock jump: {listing(found)}: a pause of the logger or a jump of "
                    "its clock (a CSV file has no second clock to tell); the hole is not bridged.")
    return streams


def _where(stream: dict, name: str, report: dict) -> str:
    """The stream's source for a message, after the log's own (a bag's path) where it lacks it."""
    source = str(stream.get("source") or name)
    log = str(report.get("source") or "")
    return source if not log or log in source else f"{log}: {source}"


def _clean(name: str, t: np.ndarray, report: dict, gap_threshold: Optional[float]):
    order, info = timesync.clean_stamps(t)
    report[f"{name}_count"] = int(order.size)
    report[f"{name}_reordered"] = info["reordered"]
    report[f"{name}_duplicates_dropped"] = info["duplicates_dropped"]
    t_sorted = np.asarray(t, float)[order]
    threshold = timesync.gap_threshold(t_sorted, gap_threshold)
    report[f"{name}_gap_threshold_s"] = threshold
    report[f"{name}_gaps"] = timesync.find_gaps(t_sorted, threshold)
    return order


def _assemble_fixes(streams: list, report: dict) -> Optional[PositionFixes]:
    """One PositionFixes of per-source streams: each sorted and de-duplicated on its own (two
    sources may share a stamp), then merged by measurement time (stable: source order on ties)."""
    parts, by_source = [], {}
    reordered = duplicates = 0
    for k, st in enumerate(streams):
        order, info = timesync.clean_stamps(np.asarray(st["t"], float))
        reordered += info["reordered"]
        duplicates += info["duplicates_dropped"]
        source = str(st.get("fix_source", f"fixes{k}"))
        by_source[source] = by_source.get(source, 0) + int(order.size)
        arrival = st.get("arrival")
        n = len(st["t"])
        parts.append((np.asarray(st["t"], float)[order],
                      np.asarray(st["xyz"], float).reshape(n, 3)[order],
                      np.asarray(st["cov"], float).reshape(n, 3, 3)[order],
                      [source] * int(order.size),
                      (np.full(n, np.nan) if arrival is None else np.asarray(arrival, float))[order]))
    report["fixes_reordered"] = int(reordered)
    report["fixes_duplicates_dropped"] = int(duplicates)
    report["fixes_by_source"] = by_source
    t = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0)
    report["fixes_count"] = int(t.size)
    if t.size == 0:
        return None
    merged = np.argsort(t, kind="stable")
    sources = [s for p in parts for s in p[3]]
    return PositionFixes(t=t[merged], xyz=np.concatenate([p[1] for p in parts])[merged],
                         cov=np.concatenate([p[2] for p in parts])[merged],
                         source=[sources[i] for i in merged],
                         arrival=np.concatenate([p[4] for p in parts])[merged])


def _check_fix_clock(t_fix: np.ndarray, t_dvl: np.ndarray, report: dict) -> None:
    """fixes_outside_dvl_span (how many fixes are stamped before the first or after the last DVL
    sample); a warning when none lies inside: the fixes are on another clock (Unix time against
    time since boot, another unit), and the estimators would take none of them."""
    t0, t1 = float(t_dvl[0]), float(t_dvl[-1])
    outside = (t_fix < t0) | (t_fix > t1)
    report["fixes_outside_dvl_span"] = int(np.count_nonzero(outside))
    if np.all(outside):
        offset = float(np.median(t_fix)) - 0.5 * (t0 + t1)
        report.setdefault("warnings", []).append(
            f"none of the {t_fix.size} position fixes lies inside the DVL's time span [{t0:.3f}, {t1:.3f}] s (they "
            f"span [{float(t_fix[0]):.3f}, {float(t_fix[-1]):.3f}] s, {offset:+.6g} s from it): they are on another "
            "clock (e.g. Unix time against time since boot, or another unit) and no estimator takes them")
    elif np.any(outside):
        report.setdefault("notes", []).append(
            f"{int(np.count_nonzero(outside))} of {t_fix.size} position fixes are stamped outside the DVL's time span "
            f"[{t0:.3f}, {t1:.3f}] s; those more than max_gap_s outside it are fed to no estimator")


def assemble_log(dvl: dict, imu: dict, truth: Optional[dict], name: str, report: dict,
                 dvl_gap_threshold: Optional[float] = None,
                 imu_gap_threshold: Optional[float] = None, *,
                 fixes: Optional[list] = None, depth: Optional[dict] = None) -> SensorLog:
    """Sort, de-duplicate and report; returns the SensorLog.

    dvl: {"t" (n,), "v_body" (n, 3), "valid" (n,), "cov" (n, 3, 3), "fom" (n,), "altitude" (n,),
    "default_cov" (n,) bool}. imu: {"t", "yaw", "yaw_rate", "yaw_var", "yaw_rate_var", "roll",
    "pitch"} each (m,), yaw finite. truth: {"t", "xy" (k, 2), "yaw", "v_body" (k, 2)} or None.
    fixes: a list of streams, one per source (topic or file): {"t" (k,) measurement times,
    "xyz" (k, 3) ENU, "cov" (k, 3, 3), "fix_source" (the name in PositionFixes.source),
    "arrival" (k,) or absent}, or None. depth: {"t", "depth" (positive down), "var"} or None.
    Each stream in recording order, optionally with "t_record", "source" and "lines" (see
    :func:`check_clocks`); a fix stream's "t_record" is its arrival (a bag's receive time).
    ``report`` is updated in place and attached to the log.
    """
    notes = report.setdefault("notes", [])
    report.setdefault("warnings", [])
    streams = {"dvl": dvl, "imu": imu, "truth": truth, "depth": depth}
    fix_names = [f"fixes[{st.get('fix_source', k)}]" for k, st in enumerate(fixes or [])]
    streams.update(zip(fix_names, fixes or []))
    checked = check_clocks(streams, report)
    dvl, imu, truth, depth = checked["dvl"], checked["imu"], checked["truth"], checked["depth"]
    fixes = [checked[n] for n in fix_names] if fixes is not None else None

    order = _clean("dvl", dvl["t"], report, dvl_gap_threshold)
    v = np.asarray(dvl["v_body"], float)[order]
    valid = np.asarray(dvl["valid"], bool)[order]
    nonfinite = valid & ~np.all(np.isfinite(v), axis=1)
    if np.any(nonfinite):
        notes.append(f"{int(nonfinite.sum())} DVL samples had a non-finite velocity and were "
                     "marked invalid")
        valid = valid & ~nonfinite
    dvl_samples = DvlSamples(t=np.asarray(dvl["t"], float)[order], v_body=v, valid=valid,
                             cov=np.asarray(dvl["cov"], float)[order],
                             fom=np.asarray(dvl["fom"], float)[order],
                             altitude=np.asarray(dvl["altitude"], float)[order])
    report["dvl_invalid"] = int(np.count_nonzero(~valid))
    check_velocity_unit(v, valid, _where(dvl, name, report),
                        dvl.get("unit_hint") or "ROS messages carry m/s: check the DVL driver's unit")
    report["dvl_default_cov"] = int(np.count_nonzero(np.asarray(dvl["default_cov"], bool)[order]))

    order = _clean("imu", imu["t"], report, imu_gap_threshold)
    imu_samples = ImuSamples(**{k: np.asarray(imu[k], float)[order]
                                for k in ("t", "yaw", "yaw_rate", "yaw_var", "yaw_rate_var",
                                          "roll", "pitch")})
    for stream, kind, t, values, stamps, option in (
            (dvl, "velocity", dvl_samples.t[valid], v[valid], dvl_samples.t, "--dvl-frame-id"),
            (imu, "yaw", imu_samples.t, imu_samples.yaw, imu_samples.t, "--imu-frame-id")):
        how = (stream.get("source_hint") or "record each sensor on its own topic or with its own "
               f"header.frame_id (then pick one with {option} ID)")
        check_alternating(kind, t, values, _where(stream, name, report), how, stream.get("frame_ids"))
        warning = interval_warning(stamps, _where(stream, name, report), how)
        if warning:
            report["warnings"].append(warning)

    truth_traj = None
    if truth is not None:
        order = _clean("truth", truth["t"], report, None)
        truth_traj = Trajectory(t=np.asarray(truth["t"], float)[order],
                                xy=np.asarray(truth["xy"], float).reshape(-1, 2)[order],
                                yaw=np.asarray(truth["yaw"], float)[order],
                                v_body=np.asarray(truth["v_body"], float).reshape(-1, 2)[order])

    fix_samples = _assemble_fixes(fixes, report) if fixes is not None else None
    if fix_samples is not None and len(dvl_samples.t):
        _check_fix_clock(fix_samples.t, dvl_samples.t, report)
    depth_samples = None
    if depth is not None:
        order = _clean("depth", depth["t"], report, None)
        if order.size:
            depth_samples = DepthSamples(t=np.asarray(depth["t"], float)[order],
                                         depth=np.asarray(depth["depth"], float)[order],
                                         var=np.asarray(depth["var"], float)[order])

    report.update(timesync.coverage(dvl_samples.t, imu_samples.t))
    if report["dvl_before_first_imu"]:
        notes.append(f"{report['dvl_before_first_imu']} DVL samples precede the first heading "
                     "sample (no heading for them)")
    for stream, what in (("dvl", "dvl samples"), ("imu", "imu samples"), ("truth", "truth samples"),
                         ("fixes", "position fixes"), ("depth", "depth samples")):
        if report.get(f"{stream}_reordered"):
            notes.append(f"{report[f'{stream}_reordered']} {what} arrived out of "
                         "order and were sorted by stamp")
        if report.get(f"{stream}_duplicates_dropped"):
            notes.append(f"{report[f'{stream}_duplicates_dropped']} {what} repeated "
                         "a stamp and were dropped" + (" (within one source)" if stream == "fixes" else ""))
    return SensorLog(dvl=dvl_samples, imu=imu_samples, truth=truth_traj, name=name,
                     report=report, fixes=fix_samples, depth=depth_samples)
