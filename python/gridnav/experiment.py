"""End-to-end runs: simulate or read a log, run the three estimators, write metrics and plots.

Output folder of a run (scenario or replay):
  metrics.json        {"<name>": {"grid": M, "ekf": M, "dead_reckoning": M, ["fusion": M,]
                                  ["smoothed": M,] "grid_vs_dead_reckoning_pct": x,
                                  ["consistency": {"<estimator>": C}]}} (see gridnav.metrics)
  trajectory.csv      t, grid_x, grid_y, ekf_x, ekf_y, dr_x, dr_y[, ref_x, ref_y], fusion_x,
                      fusion_y, z, gap (s, m; z up; gap 1 inside a DVL gap, else 0)[, smoothed_x,
                      smoothed_y], then each estimator's covariance <est>_cov_xx, _xy, _yy (m^2)
  fixes.csv           every position fix of the log (gridnav.fixes), where it has any
  <name>_trajectories.png, <name>_errors.png (or _differences.png), <name>_activity.png,
  <name>_fusion.png (the fusion's heading offset and DVL scale, where it took fixes)
  grid.tum, ekf.tum, dead_reckoning.tum[, fusion.tum, smoothed.tum, reference.tum]
                      with tum=True / --tum: TUM trajectories for evo (gridnav.io.tum); the
                      reference is the truth, or else the withheld fixes
  report.md           metrics table, figures, what was read

The reference of the metrics: the log's truth (simulator, reference topic or file) where it has
one; else the fixes withheld by ``fix_period`` (:mod:`gridnav.fixes`), compared at their own
times; else none (differences to dead reckoning). The estimators start at the reference at the
first DVL sample, or, without truth, where the first fix fed to them says they were: anchored at
the fix's own stamp, the start is the fix minus the dead-reckoned displacement from the first DVL
sample to that stamp (initial_position; initial_position_std from the fix's covariance and the
dead reckoning's over that stretch; docs/model.md, eq. 116), unless the configuration names an
initial_position; z starts at the first depth sample (unless the configuration names an
initial_z). Fixes stamped outside the DVL span by more than max_gap_s are fed to none.

Every file is written to a temporary file and renamed into place, and an output folder is
built as a whole beside its destination and swapped in at the end (gridnav.outputs), so a
failure part-way (a full disk, a bad log) leaves a previous output exactly as it was.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, List, Optional, Sequence

import numpy as np

from . import fixes as gf
from . import metrics as gm
from . import plots, report
from .data import PositionFixes, SensorLog
from .outputs import atomic_path, staged_folder, write_json
from .pipeline import EstimatorConfig, RunResult, run_log

__all__ = ["RunOutput", "evaluate", "write_run_artefacts", "run_scenario", "demo", "DEMO_SCENARIOS",
           "DEMO_FIX_SCENARIO", "DEMO_FIX_PERIOD_S"]

DEMO_SCENARIOS = ("circle", "rectangle_waves")
#: The demo's fix-aided section: a harbour run near the surface with one GNSS fix per 20 s fed (the
#: rest withheld), AHRS 20 deg off plus a wander (issue 17's error models).
DEMO_FIX_SCENARIO = "harbour_gnss"
DEMO_FIX_PERIOD_S = 20.0

#: Simulated bags start at this ROS time (s), not 0: a zero stamp means "unset" to ROS 1 (readers
#: and the node replace it by the receive time) and a /clock of 0 means no time yet.
BAG_START_S = 1000.0


@dataclass
class RunOutput:
    """A finished run: the estimator result, its metrics entry and the files written."""

    name: str
    result: RunResult
    summary: gm.RunSummary
    entry: dict
    artefacts: List[str] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)
    tank: Optional[Sequence[float]] = None
    #: Every position fix of the log (None without), which of them were fed (the rest withheld),
    #: and what the metrics were computed against: "truth", "withheld fixes" or "" (none).
    fixes: Optional[PositionFixes] = None
    fix_used: Optional[np.ndarray] = None
    #: Which fixes lie outside the log's DVL span by more than max_gap_s (fed to none).
    fix_outside: Optional[np.ndarray] = None
    reference: str = ""
    #: The configuration the estimators ran with (the start aligned to the reference or first fix).
    config: Optional[EstimatorConfig] = None
    #: Which fixes were fed (gridnav.fixes.FixSelection) and, per source and estimator, the
    #: innovation statistics of the fed fixes (innovation_statistics).
    selection: Optional[gf.FixSelection] = None
    innovation: dict = field(default_factory=dict)

    def fix_table(self) -> dict:
        """The columns of fixes.csv (gridnav.fixes.fix_table)."""
        used = self.fix_used if self.fix_used is not None else np.ones(0, bool)
        return gf.fix_table(self.fixes, used, self.result.fixes, self.fix_outside)

    @property
    def fusion_ran(self) -> bool:
        """The grid-Kalman fusion was on and was fed fixes (without any it equals the grid estimate)."""
        r = self.result
        return (r.fusion_xy is not None and r.fixes is not None and len(r.fixes.get("t", ())) > 0
                and (r.config is None or r.config.fusion))


def _reference_at(log: SensorLog, t: float) -> Optional[np.ndarray]:
    if log.truth is None or len(log.truth) == 0:
        return None
    tr = log.truth
    return np.array([np.interp(t, tr.t, tr.xy[:, 0]), np.interp(t, tr.t, tr.xy[:, 1])])


def _dead_reckoned_to(log: SensorLog, config: EstimatorConfig, t_fix: float):
    """(displacement (2,) m, mean horizontal variance m^2) of dead reckoning from the first
    processed DVL sample to t_fix (linear between outputs; 0 at or before the first), from a
    pass of the estimator (without EKF, fusion, fixes or depth) over the log up to the first
    DVL sample at or after t_fix: the same dead reckoning as the run itself."""
    import dataclasses
    dvl, imu = log.dvl, log.imu
    if not len(dvl) or t_fix <= float(dvl.t[0]):
        return np.zeros(2), 0.0
    n = min(len(dvl), int(np.searchsorted(dvl.t, t_fix, side="left")) + 1)
    t_cut = float(dvl.t[n - 1])
    m = int(np.searchsorted(imu.t, t_cut + config.max_latency_s, side="right"))
    cut = dataclasses.replace(
        log, fixes=None, depth=None, truth=None,
        dvl=dataclasses.replace(dvl, **{f.name: getattr(dvl, f.name)[:n] for f in dataclasses.fields(dvl)}),
        imu=dataclasses.replace(imu, **{f.name: getattr(imu, f.name)[:m] for f in dataclasses.fields(imu)}))
    quick = EstimatorConfig(**{**config.to_dict(), "ekf": False, "fusion": False, "record_cells": ()})
    try:
        r = run_log(cut, quick, n_snapshots=0)
    except ValueError:  # nothing processed before the fix: no displacement to remove
        return np.zeros(2), 0.0
    shift = np.array([np.interp(t_fix, r.t, r.dr_xy[:, k]) for k in range(2)])
    j = min(len(r.t) - 1, int(np.searchsorted(r.t, t_fix, side="left")))
    var = float(0.5 * (r.dr_cov[j, 0, 0] + r.dr_cov[j, 1, 1])) if r.dr_cov is not None else 0.0
    return shift, (var if np.isfinite(var) else 0.0)


def evaluate(log: SensorLog, config: Optional[EstimatorConfig] = None, align_to_reference: bool = True,
             progress: Optional[Callable[[float], None]] = None, n_snapshots: int = 6,
             fix_period=None, smooth: bool = False) -> RunOutput:
    """Run the estimators on a log and compute its metrics entry.

    With a reference and align_to_reference, the estimators start at the reference position
    at the first DVL stamp (they know no absolute position otherwise). Without one, where fixes
    are fed, they start at the first usable fed fix minus the dead-reckoned displacement from the
    first DVL sample to its stamp (initial_position; initial_position_std from its covariance
    (:func:`gridnav.fixes.initial_from_fixes`) and the dead reckoning's up to it), unless
    ``config.initial_position`` is not the default (0, 0); fixes stamped outside the DVL span by
    more than max_gap_s are fed to none (``fix_outside``); z starts at the first depth sample
    unless ``config.initial_z`` is not 0. fix_period: which fixes are fed, a
    :class:`gridnav.fixes.FixSelection` or a ``--fix-period`` value (s, every source thinned on
    its own windows; or {source: s}): feed at most one fix per window and withhold the rest
    (:mod:`gridnav.fixes`); withheld fixes are the reference when there is no truth. A source the
    selection names must be one of the log's fix sources (ValueError). smooth: also the RTS
    smoother over the fusion (``"smoothed"`` in the entry, where the fusion was fed fixes;
    :func:`gridnav.pipeline.run_log`). The entry's ``"consistency"`` holds each estimator's NEES
    and 95 % ellipse coverage against the reference (gridnav.metrics)."""
    import dataclasses
    config = config or EstimatorConfig()
    all_fixes = log.fixes if log.fixes is not None and len(log.fixes) else None
    selection = gf.as_selection(fix_period)
    selection.check_sources([] if all_fixes is None else all_fixes.source)
    # Fixes stamped outside the log's DVL span (by more than max_gap_s) are fed to no estimator.
    inside = (gf.inside_log(all_fixes, float(log.dvl.t[0]), float(log.dvl.t[-1]), config.max_gap_s)
              if all_fixes is not None and len(log.dvl) else np.ones(0 if all_fixes is None else len(all_fixes), bool))
    used = np.zeros(len(inside), dtype=bool)
    used[inside] = gf.thin_fixes(gf.subset_fixes(all_fixes, inside), selection)
    fed = gf.subset_fixes(all_fixes, used)
    withheld = gf.subset_fixes(all_fixes, inside & ~used)
    if all_fixes is not None and not np.all(used):
        log = dataclasses.replace(log, fixes=fed)
    has_truth = log.truth is not None and len(log.truth) > 1
    if log.depth is not None and len(log.depth) and config.initial_z == 0.0:
        # z starts at the first depth sample, not at the surface (z up = -depth).
        config = EstimatorConfig(**{**config.to_dict(), "initial_z": -float(log.depth.depth[0])})
    result = None
    if align_to_reference and len(log.dvl) and has_truth:
        # Start where the reference is at the first DVL sample the estimators process: usually
        # the first DVL stamp, later when the heading starts late (found by a first pass).
        t_start = float(log.dvl.t[0])
        for _ in range(2):
            start = _reference_at(log, t_start)
            if start is None:
                break
            aligned = EstimatorConfig(**{**config.to_dict(), "initial_position": tuple(start)})
            result = run_log(log, aligned, n_snapshots=n_snapshots, progress=progress, smooth=smooth)
            config = aligned
            if result.t[0] == t_start:
                break
            t_start = float(result.t[0])
    elif align_to_reference and not has_truth and tuple(config.initial_position) == (0.0, 0.0):
        first = gf.usable_fix_index(fed)
        if first is not None:
            # Anchored at the fix's own stamp: the start is the fix minus the dead-reckoned
            # displacement from the first DVL sample to it, its variance the fix's plus the dead
            # reckoning's over that stretch (docs/model.md, eq. 116).
            (x, y), std = gf.initial_from_fixes(fed)
            shift, dr_var = _dead_reckoned_to(log, config, float(fed.t[first]))
            start = (x - float(shift[0]), y - float(shift[1]))
            if max(abs(start[0]), abs(start[1])) <= gf.MAX_FIX_POSITION_M:
                config = EstimatorConfig(**{
                    **config.to_dict(), "initial_position": start,
                    "initial_position_std": min(gf.MAX_FIX_POSITION_M,
                                                max(float(np.sqrt(std ** 2 + dr_var)), config.initial_position_std))})
    if result is None:
        result = run_log(log, config, n_snapshots=n_snapshots, progress=progress, smooth=smooth)
    fusion = result.fusion_xy if (config.fusion and fed is not None and result.fusion_xy is not None) else None
    smoothed = result.smoothed_xy if fusion is not None else None
    if has_truth:
        ref = dict(ref_t=log.truth.t, ref_xy=log.truth.xy)
        reference = "truth"
    elif withheld is not None and np.any((withheld.t >= result.t[0]) & (withheld.t <= result.t[-1])):
        estimates = {"grid": result.grid_xy, "ekf": result.ekf_xy if config.ekf else result.dr_xy,
                     "dead_reckoning": result.dr_xy}
        if fusion is not None:
            estimates["fusion"] = fusion
        outliers = gm.flag_reference_outliers(withheld.t, withheld.xyz[:, :2], _fix_std(withheld), estimates,
                                              result.t, result.dr_xy)
        ref = dict(ref_t=withheld.t, ref_xy=withheld.xyz[:, :2], ref_points=True, ref_outliers=outliers,
                   ref_cov=withheld.cov[:, :2, :2])
        reference = "withheld fixes"
    else:
        ref, reference = {}, ""
    covariances = {"grid": result.grid_cov, "dead_reckoning": result.dr_cov}
    if config.ekf and result.ekf_cov is not None:
        covariances["ekf"] = result.ekf_cov[:, :2, :2]
    if fusion is not None:
        covariances["fusion"] = result.fusion_cov
    if smoothed is not None:
        covariances["smoothed"] = result.smoothed_cov
    summary = gm.RunSummary(
        name=log.name, t=result.t, grid_xy=result.grid_xy,
        ekf_xy=result.ekf_xy if config.ekf else result.dr_xy,
        dr_xy=result.dr_xy, fusion_xy=fusion, smoothed_xy=smoothed, covariances=covariances, **ref)
    entry = gm.summarize_run(summary)
    if not config.ekf:
        entry.pop("ekf", None)
    out = RunOutput(name=log.name, result=result, summary=summary, entry=entry, fixes=all_fixes, config=config,
                    fix_used=used if all_fixes is not None else None,
                    fix_outside=~inside if all_fixes is not None else None, reference=reference, selection=selection)
    if all_fixes is not None:
        out.innovation = innovation_statistics(out.fix_table(), config.fix_rejection_threshold)
    return out


def innovation_statistics(table: dict, gate: float) -> dict:
    """{source: {estimator: {"fixes", "median_mahalanobis", "inside_gate_pct"}}} over the fed fixes
    of a fixes.csv table (gridnav.fixes.fix_table) that the estimator decided on (a finite
    Mahalanobis distance): the median distance and the percentage of fixes at or below the gate
    (fix_rejection_threshold, in standard deviations). Consistent fixes and estimates give a
    median near 1.18 (the median of a chi distribution with 2 degrees of freedom) and about 99.9 %
    inside the default gate 3.717; a source far above both disagrees with the estimates (frames,
    datum, heading offset, or its covariance is too small). Estimators that decided on none of a
    source's fixes are left out."""
    out: dict = {}
    status = np.array(table["status"], dtype=object)
    src = np.array(table["source"], dtype=object)
    for source in dict.fromkeys(table["source"]):
        rows = (src == source) & (status == "used")
        per = {}
        for name in gf.ESTIMATORS:
            d = np.asarray(table[f"{name}_mahalanobis"], dtype=float)[rows] if rows.any() else np.empty(0)
            d = d[np.isfinite(d)]
            if d.size:
                per[name] = {"fixes": int(d.size), "median_mahalanobis": float(np.median(d)),
                             "inside_gate_pct": 100.0 * float(np.count_nonzero(d <= gate)) / d.size}
        if per:
            out[source] = per
    return out


def innovation_lines(stats: Optional[dict]) -> List[str]:
    """One note per source of :func:`innovation_statistics`."""
    lines = []
    for source, per in (stats or {}).items():
        parts = [f"{name} median {v['median_mahalanobis']:.2f}, {v['inside_gate_pct']:.1f} % inside the gate "
                 f"({v['fixes']} fixes)" for name, v in per.items()]
        lines.append(f"innovations of the fixes from {source} (Mahalanobis distance): " + "; ".join(parts))
    return lines


def write_trajectory_csv(path: Path, run: RunOutput, log: SensorLog) -> str:
    """trajectory.csv: t, grid_x, grid_y, ekf_x, ekf_y, dr_x, dr_y[, ref_x, ref_y] (the truth,
    NaN outside its span), then fusion_x, fusion_y (NaN when the fusion is off), z (m, up; NaN
    where unknown) and gap (1 for rows inside a DVL gap, else 0); with the smoother
    smoothed_x, smoothed_y; then the published position covariance (m^2, world ENU) of each
    estimator as <key>_cov_xx, <key>_cov_xy, <key>_cov_yy for grid, ekf, dr, fusion[, smoothed]
    (NaN for an estimator that is off). Withheld fixes are not interpolated into ref_x, ref_y:
    they are in fixes.csv."""
    r = run.result
    n = len(r.t)
    cols = [r.t, r.grid_xy[:, 0], r.grid_xy[:, 1], r.ekf_xy[:, 0], r.ekf_xy[:, 1], r.dr_xy[:, 0], r.dr_xy[:, 1]]
    header = "t,grid_x,grid_y,ekf_x,ekf_y,dr_x,dr_y"
    if log.truth is not None and len(log.truth) > 1:
        outside = (r.t < log.truth.t[0]) | (r.t > log.truth.t[-1])  # no extrapolation: NaN there
        ref = np.c_[np.interp(r.t, log.truth.t, log.truth.xy[:, 0]), np.interp(r.t, log.truth.t, log.truth.xy[:, 1])]
        ref[outside] = np.nan
        cols += [ref[:, 0], ref[:, 1]]
        header += ",ref_x,ref_y"
    fusion = r.fusion_xy if r.fusion_xy is not None else np.full((n, 2), np.nan)
    z = r.z if r.z is not None else np.full(n, np.nan)
    gap = r.in_gap if r.in_gap is not None else np.zeros(n, dtype=bool)
    cols += [fusion[:, 0], fusion[:, 1], z, np.asarray(gap, dtype=float)]
    header += ",fusion_x,fusion_y,z,gap"
    fmt = ["%.9f"] * (len(cols) - 1) + ["%d"]
    nan_cov = np.full((n, 2, 2), np.nan)
    covs = [("grid", r.grid_cov), ("ekf", r.ekf_cov[:, :2, :2] if r.ekf_cov is not None else None),
            ("dr", r.dr_cov), ("fusion", r.fusion_cov)]
    if r.smoothed_xy is not None:
        cols += [r.smoothed_xy[:, 0], r.smoothed_xy[:, 1]]
        header += ",smoothed_x,smoothed_y"
        fmt += ["%.9f"] * 2
        covs.append(("smoothed", r.smoothed_cov))
    for key, cov in covs:
        cov = cov if cov is not None else nan_cov
        cols += [cov[:, 0, 0], cov[:, 0, 1], cov[:, 1, 1]]
        header += f",{key}_cov_xx,{key}_cov_xy,{key}_cov_yy"
        fmt += ["%.9g"] * 3
    with atomic_path(path) as tmp:  # a failed write leaves any previous file as it was
        np.savetxt(tmp, np.column_stack(cols), delimiter=",", header=header, comments="", fmt=fmt)
    return str(path)


def write_fixes_csv(path: Path, run: RunOutput) -> Optional[str]:
    """fixes.csv of the run (gridnav.fixes): every fix, used or withheld, with each estimator's
    decision and Mahalanobis distance. None (nothing written) when the log has no fixes."""
    if run.fixes is None:
        return None
    return gf.write_fixes_csv(path, run.fix_table())


def two_sigma_radii(summary, t: np.ndarray, errors: dict) -> dict:
    """name -> (m,) m: 2 x the standard deviation along the major axis of each estimator's own
    position covariance (summary.covariances, (n, 2, 2) m^2 on summary.t), interpolated to the
    error times t, for the estimators of `errors` that publish a finite covariance."""
    out = {}
    for key in errors:
        cov = (summary.covariances or {}).get(key)
        if cov is None:
            continue
        cov = np.asarray(cov, dtype=float)
        a, b, c = cov[:, 0, 0], cov[:, 0, 1], cov[:, 1, 1]
        major = 0.5 * (a + c) + np.sqrt(0.25 * (a - c) ** 2 + b ** 2)
        if not np.all(np.isfinite(major)) or np.any(major < 0):
            continue  # no usable covariance: draw no envelope rather than a broken one
        out[key] = 2.0 * np.sqrt(np.interp(np.asarray(t, dtype=float), summary.t, major))
    return out


def write_run_artefacts(out_dir: Path, run: RunOutput, log: SensorLog, tank=None, prefix: Optional[str] = None,
                        animate: bool = False) -> List[str]:
    """Plots for one run (trajectories with the position fixes, errors or differences with the fix
    times, the fusion's heading offset and DVL scale where it took fixes, activity snapshots; a
    GIF of the activity when animate)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    prefix = prefix or run.name
    r = run.result
    estimates = {"grid cells": r.grid_xy, "dead reckoning": r.dr_xy}
    if r.config is None or r.config.ekf:
        estimates["EKF"] = r.ekf_xy
    if run.fusion_ran:
        estimates["grid-Kalman fusion"] = r.fusion_xy
        if r.smoothed_xy is not None:
            estimates["smoother"] = r.smoothed_xy
    marks, fix_times = None, None
    if run.fixes is not None:
        table = run.fix_table()
        xy = np.column_stack([table["x"], table["y"]])
        marks = {k: xy[m] for k, m in gf.decision_masks(table, "grid").items() if np.any(m)}
        status = np.array(table["status"], dtype=object)
        t_fix = np.asarray(table["t"], dtype=float)
        fix_times = {"used": t_fix[status == "used"], "withheld": t_fix[status == "withheld"]}
    files = []
    errors_title = {"truth": "position error against truth",
                    "withheld fixes": "position error at the withheld fixes (their own noise included)"}
    if run.reference == "truth":
        files.append(plots.plot_trajectories(out_dir / f"{prefix}_trajectories.png", log.truth.t, log.truth.xy,
                                             estimates, tank=tank, title=f"{run.name}: estimated vs true path",
                                             fixes=marks, fixes_by="grid cells"))
    else:
        files.append(plots.plot_trajectories(out_dir / f"{prefix}_trajectories.png", r.t, r.dr_xy,
                                             {k: v for k, v in estimates.items() if k != "dead reckoning"},
                                             tank=tank, title=f"{run.name}: estimates against dead reckoning"
                                             + (" (metrics: at the withheld fixes)"
                                                if run.reference == "withheld fixes" else " (no reference)"),
                                             reference_label="dead reckoning", fixes=marks, fixes_by="grid cells"))
    if run.reference:
        t_err, errors = gm.error_series(run.summary)
        if r.config is not None and not r.config.ekf:
            errors.pop("ekf", None)
        envelopes = two_sigma_radii(run.summary, t_err, errors)
        if run.reference == "withheld fixes":
            errors = {k: (t_err, e) for k, e in errors.items()}
            envelopes = {k: (t_err, e) for k, e in envelopes.items()}
            t_err = None
        files.append(plots.plot_errors(out_dir / f"{prefix}_errors.png", t_err, errors,
                                       title=f"{run.name}: {errors_title[run.reference]}", fix_times=fix_times,
                                       clip_spikes=run.reference == "withheld fixes", t0=r.t[0],
                                       envelopes=envelopes))
    else:
        diffs = {"grid vs dead reckoning": gm.difference_norms(r.grid_xy, r.dr_xy)}
        if r.config is None or r.config.ekf:
            diffs["EKF vs dead reckoning"] = gm.difference_norms(r.ekf_xy, r.dr_xy)
        if run.fusion_ran:
            diffs["fusion vs dead reckoning"] = gm.difference_norms(r.fusion_xy, r.dr_xy)
            if r.smoothed_xy is not None:
                diffs["smoother vs dead reckoning"] = gm.difference_norms(r.smoothed_xy, r.dr_xy)
        files.append(plots.plot_differences(out_dir / f"{prefix}_differences.png", r.t, diffs,
                                            title=f"{run.name}: distance between estimates", fix_times=fix_times,
                                            t0=r.t[0]))
    if run.fusion_ran and r.heading_offset is not None:
        from .sim import true_heading_offset  # the simulated truth of the offset (None for a real log)
        files.append(plots.plot_fusion_states(
            out_dir / f"{prefix}_fusion.png", r.t, r.heading_offset, r.heading_offset_var, r.dvl_scale,
            r.dvl_scale_var, title=f"{run.name}: grid-Kalman fusion estimates (\u00b11 sigma)",
            fix_times=fix_times, t0=r.t[0], smoothed_heading_offset=r.smoothed_heading_offset,
            true_heading_offset=true_heading_offset(log, r.t)))
    if r.snapshots:
        times = np.array([s[0] for s in r.snapshots]) - r.t[0]
        acts = np.stack([s[1] for s in r.snapshots])
        shown = np.unique(np.linspace(0, len(times) - 1, min(6, len(times))).round().astype(int))
        n_modules = len(r.config.module_specs()) if r.config is not None else 0
        which = f" (module 0 of {n_modules})" if n_modules > 1 else ""
        files.append(plots.plot_activity_snapshots(out_dir / f"{prefix}_activity.png", times[shown], acts[shown],
                                                   None, title=f"{run.name}: grid-cell activity{which}"))
        if animate:
            gif = plots.animate_activity(out_dir / f"{prefix}_activity.gif", times, acts,
                                         title=f"{run.name}: grid-cell activity")
            if gif:
                files.append(gif)
    return files


#: A withheld fix this many of its own standard deviations from every estimate and from its
#: neighbours is flagged as an outlier of the reference (gridnav.metrics.flag_reference_outliers).
OUTLIER_SIGMA = gm.OUTLIER_SIGMA


def _outside(run: RunOutput) -> np.ndarray:
    return run.fix_outside if run.fix_outside is not None else np.zeros(len(run.fixes), bool)


def _fix_std(fixes: PositionFixes) -> np.ndarray:
    """(k,) m: sqrt of the mean horizontal variance of each fix (a tiny floor where unusable)."""
    var = 0.5 * (fixes.cov[:, 0, 0] + fixes.cov[:, 1, 1])
    return np.sqrt(np.where(np.isfinite(var) & (var > 0), var, 1e-12))


def _plain(value):
    """value with NumPy scalars as Python numbers, recursively through tuples and lists (so that
    notes print 1.5, not np.float64(1.5))."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (tuple, list)):
        return type(value)(_plain(v) for v in value)
    return value


def config_differences(config: EstimatorConfig) -> List[str]:
    """'name=value' for every field of config that differs from EstimatorConfig()'s default
    (values as plain Python numbers)."""
    defaults = EstimatorConfig().to_dict()
    return [f"{k}={_plain(v)!r}" for k, v in config.to_dict().items() if v != defaults[k]]


def write_tum_files(folder: Path, run: RunOutput, log: SensorLog) -> List[str]:
    """The TUM files of a run (gridnav.io.tum.write_run_tum): every estimator's trajectory
    (fusion.tum where the fusion took fixes, smoothed.tum where the run was smoothed) and the
    reference: the truth, or else the withheld fixes (with --fix-period), at their own times."""
    from .io.tum import write_run_tum
    withheld = None
    if run.fixes is not None and run.fix_used is not None and not np.all(run.fix_used):
        withheld = gf.subset_fixes(run.fixes, ~run.fix_used & ~_outside(run))
    return write_run_tum(folder, run.result, log.truth, fusion=run.fusion_ran, reference_fixes=withheld)


def _stats_notes(run: RunOutput) -> List[str]:
    s = run.result.stats
    notes = [f"{run.name}: {s['dvl_received']} DVL samples, {s['dvl_integrated']} integrated, "
             f"{s['dvl_invalid']} invalid (skipped), {s['dvl_gaps']} gaps > max_gap_s not bridged, "
             f"{s['dvl_before_heading'] + s['dvl_no_heading']} without heading; {s['imu_received']} heading samples."]
    if run.fixes is not None:
        outside = int(np.count_nonzero(_outside(run)))
        withheld = int(np.count_nonzero(~run.fix_used)) - outside
        notes.append(f"{run.name}: {len(run.fixes)} position fixes, {len(run.fixes) - withheld - outside} fed to "
                     f"the estimators, {withheld} withheld"
                     + (f", {outside} stamped outside the log's DVL span by more than max_gap_s (not fed)"
                        if outside else "") + f"; reference of the metrics: {run.reference or 'none'}.")
        if run.selection is not None and not run.selection.is_all:
            notes.append(f"{run.name}: fixes fed: {run.selection.describe()}.")
        notes += [f"{run.name}: {line}" for line in gf.counts_by_source(run.fix_table())]
        invalid = int(s.get("fixes_invalid", 0))
        if invalid:
            notes.append(f"{run.name}: {invalid} fixes were invalid and taken by no estimator (non-finite, |x| or |y| "
                         f"beyond {gf.MAX_FIX_POSITION_M:g} m, or a covariance not positive definite or beyond "
                         f"({gf.MAX_FIX_POSITION_M:g} m)^2; docs/model.md, eq. 117).")
        if run.reference == "withheld fixes":
            far = int(run.entry.get(gm.OUTLIERS_KEY) or 0)
            if far:
                notes.append(f"{run.name}: {far} withheld fixes flagged as outliers of the reference (more than "
                             f"{OUTLIER_SIGMA:g} of their own standard deviations from every estimate and from "
                             "where their neighbours put them, e.g. USBL multipath): left out of max_error_m "
                             "(reference_outliers in metrics.json), kept in the other figures.")
        notes += [f"{run.name}: {line}" for line in innovation_lines(run.innovation)]
    elif run.reference:
        notes.append(f"{run.name}: reference of the metrics: {run.reference}.")
    if run.config is not None:  # last: replay prints the first two notes of each run
        changed = config_differences(run.config)
        notes.append(f"{run.name}: estimator parameters other than the defaults: "
                     + (", ".join(changed) if changed else "none"))
    return notes


def run_scenario(name_or_path: str, out_dir, seed: Optional[int] = None, overrides: Optional[dict] = None,
                 config: Optional[EstimatorConfig] = None, bag: Optional[str] = None, show_progress: bool = True,
                 write_metrics: bool = True, animate: bool = False, fix_period=None,
                 tum: bool = False, bag_frames=None, smooth: bool = False) -> RunOutput:
    """Simulate one scenario, run the estimators (with the scenario's fixes and depth; fix_period:
    which are fed, as for :func:`evaluate`), write its artefacts into out_dir (with tum, also each
    estimator's trajectory and the reference in TUM format, gridnav.io.tum; with smooth, the RTS
    smoother over the fusion too).

    out_dir is built as a whole and swapped in at the end (:func:`gridnav.outputs.staged_folder`):
    a failure leaves a previous output there as it was. A bag path inside out_dir is written
    into the new folder, in the conventions of bag_frames (a gridnav.io.FrameConfig; default
    ENU/FLU for every sensor)."""
    from .progress import ProgressBar
    from .sim import load_scenario, simulate

    scenario = load_scenario(name_or_path, overrides)
    out_dir = Path(out_dir)
    bag_inside = None
    if bag:
        try:
            bag_inside = Path(bag).resolve().relative_to(out_dir.resolve())
        except ValueError:
            bag_inside = None
    with staged_folder(out_dir) as stage:
        log = simulate(scenario, seed=seed, progress=ProgressBar(f"simulate {scenario.name}", show_progress))
        files = []
        if bag:
            from .io import write_bag
            bag_path = stage / bag_inside if bag_inside is not None else Path(bag)
            if bag_frames is None:
                write_bag(log.shifted(BAG_START_S), bag_path)
            else:
                write_bag(log.shifted(BAG_START_S), bag_path, bag_frames)
            files.append(str(bag_path))
        run = evaluate(log, config, progress=ProgressBar(f"estimate {scenario.name}", show_progress),
                       n_snapshots=60 if animate else 6, fix_period=fix_period, smooth=smooth)
        run.tank = getattr(scenario, "tank", None)
        files += write_run_artefacts(stage, run, log, tank=run.tank, animate=animate)
        if tum:
            files += write_tum_files(stage, run, log)
        run.notes = _stats_notes(run)
        if write_metrics:
            doc = {run.name: run.entry}
            files.append(gm.write_metrics_json(doc, stage / "metrics.json"))
            files.append(write_trajectory_csv(stage / "trajectory.csv", run, log))
            fixes_csv = write_fixes_csv(stage / "fixes.csv", run)
            if fixes_csv:
                files.append(fixes_csv)
            files.append(report.write_report(stage, doc, files, run.notes, title=f"gridnav: {run.name}"))
            # what was simulated and with which estimator parameters (gridnav compare reads config)
            files.append(write_json(stage / "summary.json",
                                    {"scenario": str(name_or_path), "run_name": run.name, "seed": seed,
                                     "overrides": dict(overrides or {}), "reader": log.report,
                                     "config": run.config.to_dict() if run.config is not None else None},
                                    default=str))
    run.artefacts = [_moved(f, stage, out_dir) for f in files]
    return run


def _moved(path, stage: Path, final: Path) -> str:
    """Where a file written under a staging folder lies once the folder was swapped in."""
    try:
        return str(final / Path(path).relative_to(stage))
    except ValueError:
        return str(path)


def heading_offset_note(run: RunOutput, log: SensorLog) -> Optional[str]:
    """A line on the fusion's heading offset against the simulated truth (None without either)."""
    from .sim import true_heading_offset
    r = run.result
    if not run.fusion_ran or r.heading_offset is None:
        return None
    truth = true_heading_offset(log, r.t)
    if truth is None:
        return None
    err = np.angle(np.exp(1j * (r.heading_offset - truth)))
    late = r.t >= r.t[0] + 0.5 * (r.t[-1] - r.t[0])
    inside = np.abs(err) <= 2.0 * np.sqrt(np.maximum(r.heading_offset_var, 0.0))
    final, std = np.degrees(r.heading_offset[-1]), np.degrees(np.sqrt(r.heading_offset_var[-1]))
    return (f"{run.name}: fusion heading offset against the simulated truth: final {final:.1f}"
            f" deg (truth {np.degrees(truth[-1]):.1f} deg, std {std:.1f} deg);"
            f" rms error over the second half {np.degrees(np.sqrt(np.mean(err[late] ** 2))):.1f} deg; truth inside"
            f" the +-2 sigma band {100.0 * np.mean(inside):.0f} % of the time")


def demo(out_dir, seed: int = 1, show_progress: bool = True, scenarios: Sequence[str] = DEMO_SCENARIOS,
         animate: bool = False, fix_scenario: Optional[str] = DEMO_FIX_SCENARIO) -> dict:
    """Both paper experiments end to end, then a fix-aided run (fix_scenario at one fix per
    DEMO_FIX_PERIOD_S fed, None: none); returns the metrics document written to out_dir."""
    out_dir = Path(out_dir)
    with staged_folder(out_dir) as stage:  # swapped in as a whole when every file is written
        runs = [run_scenario(name, stage / name, seed=seed, show_progress=show_progress, write_metrics=False,
                             animate=animate)
                for name in scenarios]
        fix_runs = [run_scenario(fix_scenario, stage / fix_scenario, seed=seed, show_progress=show_progress,
                                 write_metrics=False, animate=animate, fix_period=DEMO_FIX_PERIOD_S,
                                 smooth=True)
                    ] if fix_scenario else []
        doc = {r.name: r.entry for r in runs + fix_runs}
        files = [f for r in runs + fix_runs for f in r.artefacts]
        from .analysis.demo import write_demo_rate_maps  # rate maps: the circle run and a short dense survey
        files += write_demo_rate_maps(stage, runs, seed=seed, show_progress=show_progress)
        from .analysis.demo import write_demo_module_rate_maps  # rate maps of cells of three grid modules
        files += write_demo_module_rate_maps(stage, seed=seed)
        files.append(gm.write_metrics_json(doc, stage / "metrics.json"))
        notes = [n for r in runs + fix_runs for n in r.notes]
        for run in fix_runs:
            from .sim import load_scenario, simulate
            note = heading_offset_note(run, simulate(load_scenario(run.name), seed=seed))
            notes.append(f"Fix-aided section: {run.name} with one fix per {DEMO_FIX_PERIOD_S:g} s fed and the rest "
                         "withheld; grid cells, EKF, the grid-Kalman fusion and the offline RTS smoother over it "
                         "side by side against the truth "
                         f"({run.name}/{run.name}_trajectories.png, _errors.png), and the fusion's heading offset "
                         f"and DVL scale with the simulated truth of the offset ({run.name}/{run.name}_fusion.png)."
                         + (f" {note}." if note else ""))
        notes.append("Grid cells and dead reckoning integrate the same DVL velocities rotated by the same "
                     "interpolated AHRS heading; the EKF fuses the same samples (robot_localization-style "
                     "constant-velocity model). grid_vs_dead_reckoning_pct is the largest distance between the "
                     "grid-cell and dead-reckoning paths, as a percentage of the distance travelled.")
        title = "gridnav demo: the paper's tank experiments" + (" and a fix-aided harbour run" if fix_runs else "")
        report.write_report(stage, doc, files, notes, title=title)
    return doc
