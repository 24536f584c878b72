"""``gridnav compare RUN_DIR...``: runs side by side.

A run folder is what ``gridnav replay`` (one log) or ``gridnav simulate`` writes, or one run's
sub-folder of a multi-log replay: trajectory.csv, with its metrics in metrics.json (its own, or
its parent's entry of the run's name) and its configuration in summary.json (a folder without
one, from an older gridnav: its parameters are "not recorded").  A multi-log replay folder
(runs.json) stands for all its runs.

:func:`compare_runs` gives the metrics of every run side by side (rows estimator x metric,
a column per run), the estimator parameters that differ between the runs (summary.json's
``config``) and, with an output folder, one figure overlaying the runs' trajectories.
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from .outputs import display_path

__all__ = ["RunFolder", "find_runs", "compare_runs", "metrics_rows", "parameter_differences",
           "plot_overlay", "markdown"]

#: Metrics shown first, in this order; any other metric of the documents follows, sorted.
METRIC_ORDER = ("rmse_m", "max_error_m", "final_error_m", "drift_pct", "distance_m")
#: trajectory.csv column prefix of each estimator (x: <prefix>_x, y: <prefix>_y).
TRAJECTORY_COLUMNS = {"grid": "grid", "ekf": "ekf", "dead_reckoning": "dr", "fusion": "fusion"}


@dataclass
class RunFolder:
    label: str
    folder: Path
    metrics: dict = field(default_factory=dict)
    config: Optional[dict] = None
    log: Optional[str] = None


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ValueError(f"{display_path(path)}: cannot read it ({err})") from None


def _one_run(folder: Path, label: str, metrics_doc: Optional[dict] = None) -> RunFolder:
    summary = _read_json(folder / "summary.json") if (folder / "summary.json").is_file() else {}
    name = summary.get("run_name") or folder.name
    if metrics_doc is None:
        if not (folder / "metrics.json").is_file():
            raise ValueError(f"{display_path(folder)}: no metrics.json here or in the folder above")
        metrics_doc = _read_json(folder / "metrics.json")
    if name in metrics_doc:
        metrics = metrics_doc[name]
    elif len(metrics_doc) == 1:
        metrics = next(iter(metrics_doc.values()))
    else:
        raise ValueError(f"{display_path(folder)}: metrics.json has runs {', '.join(metrics_doc)}, none named "
                         f"{name!r}; name one run's folder")
    return RunFolder(label, folder, metrics, summary.get("config"), summary.get("log"))


def find_runs(paths: Sequence) -> List[RunFolder]:
    """The runs of these folders (see the module doc); labels are the folder names, made unique."""
    runs: List[RunFolder] = []
    for given in paths:
        folder = Path(given)
        if not folder.is_dir():
            raise ValueError(f"{display_path(folder)}: not a folder (give the -o folder of gridnav replay or "
                             "simulate)")
        if (folder / "runs.json").is_file() and not (folder / "trajectory.csv").is_file():
            doc = _read_json(folder / "metrics.json")
            entries = [r for r in _read_json(folder / "runs.json").get("runs", []) if r.get("status") == "ok"]
            if not entries:
                raise ValueError(f"{display_path(folder)}: runs.json lists no run that succeeded")
            for r in entries:
                sub = folder / r.get("folder", r["name"])
                runs.append(_one_run(sub, f"{folder.name}/{r['name']}", doc))
            continue
        if not (folder / "trajectory.csv").is_file():
            raise ValueError(f"{display_path(folder)}: no trajectory.csv (not a gridnav replay or simulate output)")
        parent_doc = None
        if not (folder / "metrics.json").is_file() and (folder.parent / "metrics.json").is_file():
            parent_doc = _read_json(folder.parent / "metrics.json")
        runs.append(_one_run(folder, folder.name, parent_doc))
    if len(runs) < 2:
        raise ValueError(f"compare needs at least two runs, got {len(runs)}")
    seen: Dict[str, int] = {}
    for r in runs:  # the same folder name twice (out/a/run, out/b/run): number them
        seen[r.label] = seen.get(r.label, 0) + 1
    for label in [k for k, v in seen.items() if v > 1]:
        for i, r in enumerate([r for r in runs if r.label == label]):
            r.label = f"{label} ({i + 1})"
    return runs


def _by_estimator(metrics: dict) -> dict:
    """A run's metrics entry with the "consistency" block ({estimator: {nees, in_95_pct, samples}})
    folded into each estimator's own metrics (nees, in_95_pct, consistency_samples)."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in metrics.items() if k != "consistency"}
    for est, values in (metrics.get("consistency") or {}).items():
        if isinstance(values, dict):
            target = out.setdefault(est, {})
            target.update({("consistency_samples" if m == "samples" else m): v for m, v in values.items()})
    return out


def metrics_rows(runs: Sequence[RunFolder]) -> List[tuple]:
    """[(estimator, metric, [value per run])] over every estimator and metric any run has; metrics
    of the run as a whole have the estimator "(run)"."""
    estimators: List[str] = []
    metrics: List[str] = []
    flat = [_by_estimator(r.metrics) for r in runs]
    for m_run in flat:
        for est, values in m_run.items():
            if isinstance(values, dict):
                if est not in estimators:
                    estimators.append(est)
                metrics += [m for m in values if m not in metrics]
    order = [m for m in METRIC_ORDER if m in metrics] + sorted(m for m in metrics if m not in METRIC_ORDER)
    rows = []
    for est in estimators:
        for m in order:
            values = [(m_run.get(est) or {}).get(m) for m_run in flat]
            if any(v is not None for v in values):
                rows.append((est, m, values))
    scalars = sorted({k for m_run in flat for k, v in m_run.items() if not isinstance(v, dict)})
    rows += [("(run)", k, [m_run.get(k) for m_run in flat]) for k in scalars]
    return rows


def parameter_differences(runs: Sequence[RunFolder]) -> List[tuple]:
    """[(parameter, [value per run])] of the estimator parameters that are not the same in every run
    that recorded its configuration; runs without one show None ("not recorded")."""
    keys = sorted({k for r in runs if r.config for k in r.config})
    out = []
    for k in keys:
        values = [r.config.get(k) if r.config else None for r in runs]
        recorded = [json.dumps(v, sort_keys=True) for r, v in zip(runs, values) if r.config]
        if len(set(recorded)) > 1:
            out.append((k, values))
    return out


def _fmt(value) -> str:
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.4g}" if abs(value) < 1e4 else f"{value:.6g}"
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return str(value)


def _table(header: List[str], rows: List[List[str]], text_columns: int = 2) -> str:
    def cell(x):
        return str(x).replace("|", "\\|")
    lines = ["| " + " | ".join(map(cell, header)) + " |",
             "|" + "|".join([":---"] * text_columns + ["---:"] * (len(header) - text_columns)) + "|"]
    lines += ["| " + " | ".join(map(cell, row)) + " |" for row in rows]
    return "\n".join(lines)


def markdown(runs: Sequence[RunFolder], figure: Optional[str] = None) -> str:
    """compare.md: the runs, their metrics side by side, the parameter differences, the figure."""
    labels = [r.label for r in runs]
    parts = ["# gridnav compare", "", "## Runs", ""]
    parts += [f"- **{r.label}**: `{display_path(r.folder)}`" + (f", log `{r.log}`" if r.log else "")
              + ("" if r.config else " (parameters not recorded: no summary.json)") for r in runs]
    from .report import ESTIMATOR_LABELS
    rows = [[ESTIMATOR_LABELS.get(e, e), m] + [_fmt(v) for v in vals] for e, m, vals in metrics_rows(runs)]
    parts += ["", "## Metrics", "", _table(["estimator", "metric"] + labels, rows), ""]
    diffs = parameter_differences(runs)
    parts += ["## Parameter differences", ""]
    if diffs:
        parts += [_table(["parameter"] + labels,
                         [[k] + [_fmt(v) if r.config else "not recorded" for r, v in zip(runs, vals)]
                          for k, vals in diffs], text_columns=1), ""]
    else:
        parts += ["none: every run that recorded its configuration has the same estimator parameters", ""]
    if figure:
        parts += ["## Trajectories", "", f"![trajectories]({figure})", ""]
    return "\n".join(parts)


def _read_trajectory(folder: Path) -> Dict[str, np.ndarray]:
    path = folder / "trajectory.csv"
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if not header:
            raise ValueError(f"{display_path(path)}: empty")
        rows = [row for row in reader if row]
    try:
        data = np.array(rows, dtype=float).reshape(len(rows), len(header))
    except ValueError:
        raise ValueError(f"{display_path(path)}: not a numeric trajectory table") from None
    return {name: data[:, i] for i, name in enumerate(header)}


def plot_overlay(path, runs: Sequence[RunFolder], estimator: str = "grid") -> str:
    """One figure: each run's ``estimator`` trajectory (trajectory.csv) in its own colour, each run's
    reference dashed grey where it has one (rows where it is NaN left out)."""
    from .plots import OTHER_COLOURS, _new_figure, _save
    prefix = TRAJECTORY_COLUMNS[estimator]
    fig = _new_figure(7.0, 6.0)
    ax = fig.add_subplot(1, 1, 1)
    colours = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd") + tuple(OTHER_COLOURS)
    drew_ref = False
    for i, r in enumerate(runs):
        traj = _read_trajectory(r.folder)
        if f"{prefix}_x" not in traj:
            raise ValueError(f"{display_path(r.folder)}/trajectory.csv has no {prefix}_x column "
                             f"({estimator} was not run)")
        x, y = traj[f"{prefix}_x"], traj[f"{prefix}_y"]
        ok = np.isfinite(x) & np.isfinite(y)
        if not ok.any():
            raise ValueError(f"{display_path(r.folder)}/trajectory.csv: no finite {estimator} position")
        ax.plot(x[ok], y[ok], color=colours[i % len(colours)], lw=1.4, label=r.label)
        if "ref_x" in traj:
            rx, ry = traj["ref_x"], traj["ref_y"]
            good = np.isfinite(rx) & np.isfinite(ry)
            if good.any():
                ax.plot(rx[good], ry[good], color="0.5", lw=1.0, ls="--",
                        label=None if drew_ref else "reference")
                drew_ref = True
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3)
    from .report import ESTIMATOR_LABELS
    ax.set_title(f"{ESTIMATOR_LABELS.get(estimator, estimator)}: {len(runs)} runs", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    return _save(fig, path)


def compare_runs(paths: Sequence, out=None, estimator: str = "grid", inputs: Sequence = ()) -> dict:
    """Compare the runs of ``paths``; with ``out``, write compare.md, compare.json and
    trajectories.png there (built as a whole, gridnav.outputs.staged_folder; never inside or
    holding the run folders ``inputs``).  Returns {"runs", "markdown", "files"}."""
    if estimator not in TRAJECTORY_COLUMNS:
        raise ValueError(f"--estimator must be one of {', '.join(TRAJECTORY_COLUMNS)}, got {estimator!r}")
    runs = find_runs(paths)
    files: List[str] = []
    text = markdown(runs)
    if out is not None:
        from .outputs import staged_folder, write_json, write_text
        with staged_folder(out, list(inputs) or list(paths)) as stage:
            files.append(plot_overlay(stage / "trajectories.png", runs, estimator))
            text = markdown(runs, "trajectories.png")
            files.append(write_text(stage / "compare.md", text + "\n"))
            doc = {"runs": [{"label": r.label, "folder": display_path(r.folder), "log": r.log} for r in runs],
                   "metrics": [{"estimator": e, "metric": m, "values": v} for e, m, v in metrics_rows(runs)],
                   "parameter_differences": {k: v for k, v in parameter_differences(runs)}}
            files.append(write_json(stage / "compare.json", doc, default=str))
        files = [str(Path(out) / Path(f).name) for f in files]
    return {"runs": runs, "markdown": text, "files": files}

