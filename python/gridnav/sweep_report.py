"""report.md and figures of a sweep (gridnav.sweep): best parameters, per-log table, heat map, bars.

- Parameter sets are ranked by the chosen estimator's RMSE (``<estimator>_rmse_m``), mean over
  the logs (only sets with a result on every log rank); the worst log is shown beside it, and the
  set with the lowest worst-log RMSE is named too.
- heatmap.png: mean RMSE over the logs on two parameters (the first two grid parameters with
  more than one value, or those chosen); where the grid has further parameters, each cell shows
  the best of them (the lowest mean) and says so.
- per_log.png: each log's RMSE per estimator at the best parameters (mean over logs).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import List, Optional, Sequence

import numpy as np

from .outputs import atomic_path, display_path, write_text

ESTIMATOR_NAMES = {"grid": "grid cells", "ekf": "EKF", "dead_reckoning": "dead reckoning",
                   "fusion": "grid-Kalman fusion"}


def _fmt(v, digits=4) -> str:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "n/a" if not math.isfinite(v) else f"{v:.{digits}f}"


def _params_text(point: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in point.items()) or "(defaults)"


def ranking(frame, grid_names: Sequence[str], estimator: str = "grid"):
    """Per parameter set: mean, worst and count of ``<estimator>_rmse_m`` over the logs (ok rows),
    sorted by the mean (sets without a result on every log last). A DataFrame."""
    import pandas as pd
    col = f"{estimator}_rmse_m"
    cols = [f"param_{n}" for n in grid_names]
    ok = frame[frame["status"] == "ok"] if "status" in frame else frame
    n_logs = frame["log"].nunique()
    if col not in ok or not len(ok):
        return pd.DataFrame(columns=cols + ["mean", "worst", "logs"])
    groups = ok.groupby(cols, dropna=False, sort=False)[col] if cols else [((), ok[col])]
    records = []
    for key, series in groups:
        key = key if isinstance(key, tuple) else (key,)
        values = series.astype(float).to_numpy()
        values = values[np.isfinite(values)]
        records.append({**dict(zip(cols, key)), "mean": float(values.mean()) if values.size else math.nan,
                        "worst": float(values.max()) if values.size else math.nan, "logs": int(values.size)})
    table = pd.DataFrame(records)
    table["complete"] = table["logs"] == n_logs
    return table.sort_values(["complete", "mean"], ascending=[False, True], na_position="last").reset_index(drop=True)


def _heatmap(frame, out: Path, names: Sequence[str], estimator: str, others: Sequence[str]) -> Optional[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    a, b = names
    table = ranking(frame, [a, b, *others], estimator)
    table = table[table["logs"] > 0]
    if not len(table):
        return None
    best = table.groupby([f"param_{a}", f"param_{b}"])["mean"].min()
    xs = sorted(best.index.get_level_values(0).unique(), key=_sort_key)
    ys = sorted(best.index.get_level_values(1).unique(), key=_sort_key)
    grid = np.full((len(ys), len(xs)), np.nan)
    for (x, y), v in best.items():
        grid[ys.index(y), xs.index(x)] = v
    fig, ax = plt.subplots(figsize=(1.2 * len(xs) + 3, 0.8 * len(ys) + 2.5))
    im = ax.imshow(grid, origin="lower", cmap="viridis_r", aspect="auto")
    ax.set_xticks(range(len(xs)), [str(x) for x in xs])
    ax.set_yticks(range(len(ys)), [str(y) for y in ys])
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    for i in range(len(ys)):
        for j in range(len(xs)):
            if np.isfinite(grid[i, j]):
                ax.text(j, i, _fmt(grid[i, j], 4), ha="center", va="center",
                        color="white" if grid[i, j] > np.nanmean(grid) else "black", fontsize=9)
    title = f"mean {ESTIMATOR_NAMES.get(estimator, estimator)} RMSE over the logs [m]"
    if others:
        title += f"\n(best over {', '.join(others)})"
    ax.set_title(title)
    fig.colorbar(im, ax=ax, label="RMSE [m]")
    fig.tight_layout()
    path = out / "heatmap.png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return str(path)


def _sort_key(v):
    try:
        return (0, float(v), "")
    except (TypeError, ValueError):
        return (1, 0.0, str(v))


def _per_log_bars(rows, out: Path, title: str) -> Optional[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    estimators = [e for e in ESTIMATOR_NAMES if f"{e}_rmse_m" in rows and rows[f"{e}_rmse_m"].notna().any()]
    if not estimators or not len(rows):
        return None
    logs = list(rows["log"])
    width = 0.8 / len(estimators)
    fig, ax = plt.subplots(figsize=(max(5.0, 0.6 * len(logs) * len(estimators) + 2), 4))
    x = np.arange(len(logs))
    for k, e in enumerate(estimators):
        ax.bar(x + (k - (len(estimators) - 1) / 2) * width, rows[f"{e}_rmse_m"].astype(float), width,
               label=ESTIMATOR_NAMES[e])
    ax.set_xticks(x, logs, rotation=30 if len(logs) > 4 else 0, ha="right" if len(logs) > 4 else "center")
    ax.set_ylabel("RMSE [m]")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    path = out / "per_log.png"
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return str(path)


def write_report(frame, out, grid_names: Sequence[str], estimator: str = "grid",
                 heatmap: Optional[Sequence[str]] = None, notes: Sequence[str] = ()) -> List[str]:
    """report.md, heatmap.png (two parameters with several values) and per_log.png; returns the paths."""
    out = Path(out)
    files = []
    name = ESTIMATOR_NAMES.get(estimator, estimator)
    varied = [n for n in grid_names if frame[f"param_{n}"].nunique(dropna=False) > 1] if len(frame) else []
    cols = [f"param_{n}" for n in grid_names]
    n_sets = len(frame[cols].astype(str).drop_duplicates()) if cols and len(frame) else 1
    lines = ["# gridnav sweep", "",
             f"{frame['log'].nunique()} logs x {n_sets} parameter sets; "
             f"ranked by the {name} RMSE (`{estimator}_rmse_m`), mean over the logs.", ""]
    lines += [f"- {n}" for n in notes]
    failed = frame[frame["status"] != "ok"] if "status" in frame else frame.iloc[:0]
    table = ranking(frame, grid_names, estimator)
    if len(table) and np.isfinite(table["mean"].iloc[0]):
        best = table.iloc[0]
        point = {n: best[f"param_{n}"] for n in grid_names}
        by_worst = table[table["complete"]].sort_values("worst").iloc[0] if table["complete"].any() else best
        lines += ["", "## Best parameters", "",
                  f"- lowest mean over the logs: **{_params_text(point)}**: mean {_fmt(best['mean'])} m, "
                  f"worst log {_fmt(best['worst'])} m",
                  f"- lowest worst-log RMSE: **{_params_text({n: by_worst[f'param_{n}'] for n in grid_names})}**: "
                  f"worst {_fmt(by_worst['worst'])} m, mean {_fmt(by_worst['mean'])} m", "",
                  "## Every parameter set", "",
                  "| " + " | ".join(list(grid_names) + ["mean RMSE [m]", "worst [m]", "logs"]) + " |",
                  "|" + "---|" * (len(grid_names) + 3)]
        for _, r in table.iterrows():
            lines.append("| " + " | ".join([str(r[f"param_{n}"]) for n in grid_names]
                                           + [_fmt(r["mean"]), _fmt(r["worst"]), str(r["logs"])]) + " |")
        ok = frame[frame["status"] == "ok"]
        mask = np.ones(len(ok), bool)
        for n in grid_names:
            mask &= (ok[f"param_{n}"] == point[n]).to_numpy()
        rows = ok[mask]
        estimators = [e for e in ESTIMATOR_NAMES if f"{e}_rmse_m" in rows and rows[f"{e}_rmse_m"].notna().any()]
        lines += ["", f"## Per log, at {_params_text(point)}", "",
                  "| log | reference | " + " | ".join(f"{ESTIMATOR_NAMES[e]} RMSE [m]" for e in estimators)
                  + " | distance [m] | wall [s] |",
                  "|---|---|" + "---:|" * (len(estimators) + 2)]
        for _, r in rows.iterrows():
            lines.append(f"| {r['log']} | {r.get('reference', '')} | "
                         + " | ".join(_fmt(r[f"{e}_rmse_m"]) for e in estimators)
                         + f" | {_fmt(r.get('distance_m'), 2)} | {_fmt(r.get('wall_s'), 2)} |")
        bars = _per_log_bars(rows, out, f"RMSE per log at {_params_text(point)}")
        if bars:
            files.append(bars)
        pair = list(heatmap) if heatmap else varied[:2]
        if len(pair) == 2:
            for n in pair:
                if n not in grid_names:
                    raise ValueError(f"--heatmap: {n!r} is not a grid parameter ({', '.join(grid_names)})")
            hm = _heatmap(frame, out, pair, estimator, [n for n in grid_names if n not in pair])
            if hm:
                files.append(hm)
        figures = [Path(f).name for f in files]
        if figures:
            lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    else:
        lines += ["", f"No {name} RMSE: no log had a reference (truth or withheld fixes, --fix-period) "
                  "or every task failed."]
        ok = frame[frame["status"] == "ok"] if "status" in frame else frame
        if len(ok) and "grid_vs_dead_reckoning_pct" in ok:
            lines += ["", "Largest distance between the grid-cell and dead-reckoning paths, % of the distance "
                      "travelled:", "", "| log | " + " | ".join(grid_names) + " | grid vs DR [%] |",
                      "|---|" + "---|" * len(grid_names) + "---:|"]
            for _, r in ok.iterrows():
                lines.append(f"| {r['log']} | " + "".join(f"{r[c]} | " for c in cols)
                             + f"{_fmt(r['grid_vs_dead_reckoning_pct'])} |")
    if len(failed):
        lines += ["", "## Failed tasks", "", "| log | parameters | error |", "|---|---|---|"]
        for _, r in failed.iterrows():
            params = {c[6:]: r[c] for c in frame.columns if c.startswith("param_")}
            lines.append(f"| {r['log']} | {_params_text(params)} | {display_path(str(r.get('error', '')))} |")
    files.append(write_text(out / "report.md", "\n".join(lines) + "\n"))
    return files
