"""Parameter sweeps over many logs on Dask distributed: ``gridnav sweep`` and :func:`run`.

A sweep is the product of logs (anything ``gridnav replay`` reads, each with replay's reader
options, and simulated runs: a scenario and a seed) and the points of a parameter grid
(:class:`gridnav.pipeline.EstimatorConfig` fields).  Each (log, parameters) pair is one Dask
task, :func:`run_task`, which reads the log (through the columnar cache, :mod:`gridnav.logcache`),
runs the estimators exactly as replay does (:func:`gridnav.experiment.evaluate`) and writes its
row, atomically, as ``rows/<key>.json`` of the output folder.  The key hashes the log's content
(or scenario, seed and overrides), the reader options, the parameters and the gridnav version
with the source of the package and its compiled core, so re-running a sweep skips the finished
tasks, a killed client or a Ctrl-C loses nothing finished, and a task that Dask re-runs after its
worker died rewrites the same row (never a second one).  A task that raises becomes a row with
its error (``status`` "failed", ``error``); failed tasks are tried again by the next run.

Output folder::

  rows/<key>.json       one finished task each
  results.parquet, results.csv   every row of this sweep (log, param_*, <estimator>_*, n_*, ...)
  report.md             best parameters (mean and worst over the logs), per-log table, figures
  heatmap.png           mean RMSE over two parameters; per_log.png: per-log bars at the best
  cache/                the log cache (unless another folder is named)
"""
from __future__ import annotations

import hashlib
import itertools
import json
import os
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence

__all__ = ["LogSpec", "Task", "evaluate_tasks", "expand_grid", "finished_row", "make_tasks", "merge_rows",
           "parse_seeds", "run", "run_task", "start_client", "write_results"]

ESTIMATORS = ("grid", "ekf", "dead_reckoning", "fusion")
#: Marker file of a sweep output folder.
SWEEP_MARKER = ".gridnav-sweep"


@dataclass
class LogSpec:
    """One log of a sweep: a file or folder (``path``) read with ``reader`` options (replay's,
    :data:`gridnav.cli.READER_KEYS`), or a simulated run (``scenario``, ``seed``, ``overrides``)."""

    name: str
    path: Optional[str] = None
    reader: Dict = field(default_factory=dict)
    scenario: Optional[str] = None
    seed: Optional[int] = None
    overrides: Dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.path if self.path is not None else f"{self.scenario} seed {self.seed}"


@dataclass
class Task:
    """One (log, parameters) pair: what a worker needs to run it and where its row goes."""

    log: LogSpec
    params: Dict          # the grid point
    fixed: Dict           # parameters common to the sweep (or the log's group)
    key: str
    rows: str             # folder of the row files
    cache: Optional[str]  # log cache folder (None: read every time)


# ---------------------------------------------------------------------------- keys


@lru_cache(maxsize=None)
def code_version() -> str:
    """The gridnav version with a hash of the package's Python source and compiled core."""
    from . import __version__
    from .logcache import _file_digest
    package = Path(__file__).resolve().parent
    h = hashlib.sha256(__version__.encode())
    for path in sorted(package.rglob("*.py")) + sorted(package.glob("_core*.so")):
        h.update(path.relative_to(package).as_posix().encode())
        h.update(_file_digest(path).encode())
    return f"{__version__}+{h.hexdigest()[:12]}"


def _log_identity(spec: LogSpec) -> dict:
    from .logcache import _jsonable, file_content_hash, reader_version, simulator_version
    if spec.path is not None:
        try:
            content = file_content_hash(spec.path)
        except OSError:
            content = f"unreadable:{spec.path}"  # the task reports why
        # As the log cache keys it: the readers' version (their source and the shipped presets) and
        # the content of a mapping file named by path, so an edited mapping never reuses old rows.
        identity = {"content": content, "reader": spec.reader, "reader_version": reader_version()}
        mapping = (spec.reader or {}).get("csv_mapping")
        if mapping and Path(str(mapping)).is_file():
            identity["mapping_content"] = file_content_hash(mapping)
        return identity
    from .sim import load_scenario
    return {"scenario": _jsonable(load_scenario(spec.scenario, spec.overrides or None)), "seed": spec.seed,
            "simulator": simulator_version()}


def task_key(spec: LogSpec, params: dict, fixed: dict) -> str:
    from .logcache import key_of
    return key_of({"log": _log_identity(spec), "name": spec.name, "params": {**fixed, **params},
                   "version": code_version()})


# ---------------------------------------------------------------------------- grid


def parse_seeds(text) -> List[int]:
    """``--seeds``: "1-20", "1,3,5", "1-3,7" or an int / list of ints."""
    if isinstance(text, int):
        return [text]
    if isinstance(text, (list, tuple)):
        return [int(s) for s in text]
    out = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part[1:]:
                lo, hi = part.split("-", 1) if not part.startswith("-") else part[1:].split("-", 1)
                lo, hi = int(lo), int(hi)
                if hi < lo:
                    raise ValueError
                out += list(range(lo, hi + 1))
            else:
                out.append(int(part))
        except ValueError:
            raise ValueError(f"--seeds expects integers or ranges such as 1-20 or 1,3,5, got {text!r}") from None
    return out


def expand_grid(grid: Mapping[str, Sequence]) -> List[dict]:
    """Every point of the grid (the product of the value lists, in the order given); checked
    against EstimatorConfig, so a bad name or value is a ValueError naming the parameter."""
    from .pipeline import EstimatorConfig
    names = list(grid)
    values = []
    for name in names:
        v = grid[name]
        v = list(v) if isinstance(v, (list, tuple)) else [v]
        if not v:
            raise ValueError(f"--grid {name}: no values")
        values.append(v)
    points = [dict(zip(names, combo)) for combo in itertools.product(*values)] if names else [{}]
    for point in points:
        try:
            EstimatorConfig.from_dict(point)
        except ValueError as err:
            raise ValueError(f"--grid: {err}") from None
    return points


def make_tasks(logs: Sequence[LogSpec], grid: Mapping[str, Sequence], rows: str, cache: Optional[str],
               fixed: Optional[dict] = None, fixed_by_log: Optional[Sequence[dict]] = None) -> List[Task]:
    """One task per (log, grid point), in log-major order."""
    points = expand_grid(grid)
    tasks = []
    for i, spec in enumerate(logs):
        common = dict(fixed or {})
        if fixed_by_log is not None:
            common.update(fixed_by_log[i])
        for point in points:
            tasks.append(Task(spec, dict(point), common, task_key(spec, point, common), str(rows), cache))
    return tasks


# ---------------------------------------------------------------------------- one task (on a worker)


def _load_task_log(spec: LogSpec, config, cache_dir: Optional[str]):
    """(log, cache outcome, fix_period): read as ``gridnav replay`` reads it, or simulated."""
    from .logcache import LogCache
    cache = LogCache(cache_dir) if cache_dir else None
    if spec.path is not None:
        from .cli import _csv_mapping, _fix_options, _frames, read_log, reader_namespace
        args = reader_namespace(spec.reader)
        fix_options = _fix_options(args)
        log, outcome = read_log(args, Path(spec.path), config, _frames(args), _csv_mapping(args), fix_options,
                                cache)
        return log, outcome, fix_options["fix_period"]
    from .fixes import FixSelection
    from .sim import load_scenario, simulate
    scenario = load_scenario(spec.scenario, spec.overrides or None)
    fix_period = FixSelection.build(spec.reader.get("fix_period"), spec.reader.get("holdout_topic") or (),
                                    spec.reader.get("holdout_every"))
    if cache is None:
        return simulate(scenario, seed=spec.seed), "", fix_period
    log, outcome = cache.simulated(scenario, spec.seed, lambda: simulate(scenario, seed=spec.seed))
    return log, outcome, fix_period


def _param_value(value):
    return json.dumps(value) if isinstance(value, (list, tuple, dict)) else value


def row_of_run(run) -> dict:
    """The metric and counter columns of one evaluated run (gridnav.experiment.RunOutput):
    ``<estimator>_<metric>`` for every number of its metrics entry (RMSE, max, final, drift and
    any consistency figures), ``distance_m``, ``grid_vs_dead_reckoning_pct``, ``n_<counter>``."""
    row = {"reference": run.reference}
    for key, value in run.entry.items():
        if isinstance(value, Mapping):
            for metric, number in value.items():
                if metric == "distance_m":
                    row["distance_m"] = number
                elif isinstance(number, (int, float)) and not isinstance(number, bool) or number is None:
                    row[f"{key}_{metric}"] = number
        else:
            row[key] = value
    for key, value in run.result.stats.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            row[f"n_{key}"] = value
        elif key == "gaps" and isinstance(value, (list, tuple)):
            row["n_gap_list"] = len(value)
    return row


def _write_row(rows: str, key: str, row: dict) -> str:
    """rows/<key>.json, atomically (a temporary file renamed over it)."""
    folder = Path(rows)
    folder.mkdir(parents=True, exist_ok=True)
    final = folder / f"{key}.json"
    fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".partial", dir=folder)
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(row, f, default=str, allow_nan=True)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, final)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return str(final)


def run_task(task: Task) -> dict:
    """Run one task and write its row (see the module docstring); never raises for the log's or
    the parameters' fault: the row then has status "failed" and the error text."""
    from .experiment import evaluate
    from .outputs import display_path
    from .pipeline import EstimatorConfig
    start, cpu = time.perf_counter(), time.process_time()
    row = {"key": task.key, "log": task.log.name, "source": display_path(task.log.label),
           "seed": task.log.seed, "scenario": task.log.scenario}
    row.update({f"param_{k}": _param_value(v) for k, v in {**task.fixed, **task.params}.items()})
    try:
        config = EstimatorConfig.from_dict({**task.fixed, **task.params})
        log, outcome, fix_period = _load_task_log(task.log, config, task.cache)
        log.name = task.log.name
        read_s = time.perf_counter() - start
        run = evaluate(log, config, fix_period=fix_period)
        row.update(row_of_run(run))
        row.update(status="ok", error="", cache=outcome, read_s=read_s)
    except Exception as err:  # one bad log or parameter set must not stop the sweep
        from .cli import _failure_reason
        row.update(status="failed", error=_failure_reason(err), cache="",
                   traceback=traceback.format_exc(limit=6))
    row["wall_s"] = time.perf_counter() - start
    row["cpu_s"] = time.process_time() - cpu
    row["worker_pid"] = os.getpid()
    _write_row(task.rows, task.key, row)
    return row


# ---------------------------------------------------------------------------- the client side


def start_client(workers: Optional[int] = None, scheduler: Optional[str] = None, dashboard: bool = True):
    """A Dask client: of the running scheduler at ``scheduler`` (tcp://HOST:PORT), or of a new
    LocalCluster with ``workers`` single-threaded worker processes (default: one per core).
    Returns (client, cluster or None)."""
    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    if workers is None:
        workers = os.cpu_count() or 1
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"--workers must be an integer >= 1, got {workers!r}")
    try:
        import bokeh  # noqa: F401  (the dashboard's dependency)
        address = "127.0.0.1:0" if dashboard else None
    except ImportError:
        address = None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=address)
    return Client(cluster), cluster


class SweepProgress:
    """done/total, failures, elapsed and time left, on stderr (one line on a terminal)."""

    def __init__(self, total: int, enabled: bool = True, skipped: int = 0) -> None:
        self.total, self.enabled, self.skipped = total, enabled, skipped
        self.done = self.failed = 0
        self.start = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self._last = -1.0

    def update(self, failed: bool = False) -> None:
        self.done += 1
        self.failed += int(failed)
        if not self.enabled:
            return
        now = time.perf_counter() - self.start
        if not self.tty and now - self._last < 2.0 and self.done < self.total:
            return
        self._last = now
        left = now / self.done * (self.total - self.done)
        text = (f"sweep: {self.done}/{self.total} tasks" + (f" ({self.failed} failed)" if self.failed else "")
                + f", {now:.1f} s, about {left:.0f} s left")
        sys.stderr.write(("\r" + text + ("\n" if self.done >= self.total else "")) if self.tty else text + "\n")
        sys.stderr.flush()


def _read_row(path: Path) -> Optional[dict]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None  # a foreign or damaged file: the task is run again


def merge_rows(tasks: Sequence[Task]):
    """The rows of ``tasks`` that are on disk, one per task, as a DataFrame (task order)."""
    import pandas as pd
    rows = []
    for task in tasks:
        row = _read_row(Path(task.rows) / f"{task.key}.json")
        if row is not None and row.get("key") == task.key:
            row.pop("traceback", None)
            rows.append(row)
    frame = pd.DataFrame(rows)
    return frame


def finished_row(task: Task) -> Optional[dict]:
    """The task's row on disk when it finished well (status ok), else None."""
    row = _read_row(Path(task.rows) / f"{task.key}.json")
    return row if row is not None and row.get("key") == task.key and row.get("status") == "ok" else None


def evaluate_tasks(client, tasks: Sequence[Task]) -> List[dict]:
    """The rows of ``tasks`` (in order): those finished before from disk, the rest run on the cluster."""
    rows = [finished_row(t) for t in tasks]
    todo = [t for t, r in zip(tasks, rows) if r is None]
    if todo:
        futures = client.map(run_task, todo, key=[f"gridnav-task-{t.key}" for t in todo], pure=False)
        got = iter([_result(f, t) for f, t in zip(futures, todo)])
        rows = [r if r is not None else next(got) for r in rows]
    return rows


def _result(future, task: Task) -> dict:
    """The row of a finished future; a task the cluster gave up on (its workers kept dying, a
    cancelled or lost task) becomes an error row, written by the client."""
    try:
        return future.result()
    except Exception as err:
        from .cli import _failure_reason
        row = {"key": task.key, "log": task.log.name, "source": task.log.label, "seed": task.log.seed,
               "scenario": task.log.scenario, "status": "failed", "cache": "",
               "error": f"the cluster could not run the task: {_failure_reason(err)}"}
        row.update({f"param_{k}": _param_value(v) for k, v in {**task.fixed, **task.params}.items()})
        _write_row(task.rows, task.key, row)
        return row


def _atomic_write(path: Path, writer) -> None:
    from .outputs import atomic_path
    with atomic_path(path) as tmp:
        writer(tmp)


def write_results(frame, out: Path, grid_names: Sequence[str], estimator: str = "grid",
                  heatmap: Optional[Sequence[str]] = None, notes: Sequence[str] = ()) -> List[str]:
    """results.parquet, results.csv, report.md and the figures (see gridnav.sweep.report)."""
    from .sweep_report import write_report
    out = Path(out)
    files = []
    _atomic_write(out / "results.parquet", lambda p: frame.to_parquet(p, index=False))
    files.append(str(out / "results.parquet"))
    _atomic_write(out / "results.csv", lambda p: frame.to_csv(p, index=False))
    files.append(str(out / "results.csv"))
    files += write_report(frame, out, grid_names, estimator=estimator, heatmap=heatmap, notes=notes)
    return files


def _prepare_output(output) -> Path:
    from .outputs import OutputError, display_path
    out = Path(output)
    if out.exists() and not out.is_dir():
        raise OutputError(f"-o/--output: {display_path(out)} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / SWEEP_MARKER).exists():
        raise OutputError(f"-o/--output: {display_path(out)} holds files of something else than a gridnav "
                          "sweep; name a new or empty folder, or a sweep's folder to resume it")
    (out / "rows").mkdir(parents=True, exist_ok=True)
    (out / SWEEP_MARKER).touch()
    return out


def as_log_specs(logs) -> List[LogSpec]:
    """LogSpec per item: a LogSpec, a path (str / PathLike; folders of bags and CSV runs expanded
    as replay does), or a dict {"scenario", "seed", "overrides"} / {"path", "reader"}."""
    from . import batch
    specs, paths = [], []
    for item in logs:
        if isinstance(item, LogSpec):
            specs.append(item)
        elif isinstance(item, Mapping):
            item = dict(item)
            if "scenario" in item:
                specs.append(LogSpec(name=item.get("name") or f"{Path(str(item['scenario'])).stem}_seed"
                                     f"{item.get('seed')}", scenario=str(item["scenario"]), seed=item.get("seed"),
                                     overrides=dict(item.get("overrides") or {}),
                                     reader=dict(item.get("reader") or {})))
            else:
                specs += _path_specs([str(item["path"])], dict(item.get("reader") or {}))
        else:
            paths.append(os.fspath(item))
    if paths:
        specs += _path_specs(paths, {})
    names = batch.unique_run_names([Path(s.path or s.name) for s in specs], [s.name for s in specs])
    for spec, name in zip(specs, names):
        spec.name = name
    return specs


def _path_specs(items: Sequence[str], reader: dict) -> List[LogSpec]:
    from . import batch
    from .cli import _csv_mapping, reader_namespace
    args = reader_namespace(reader)
    mapping = _csv_mapping(args)
    paths, _ = batch.expand_inputs(items, mapping.dvl_suffix, mapping.heading_suffix, args.run)
    return [LogSpec(name=batch.base_name(p, mapping.dvl_suffix, mapping.heading_suffix, args.run), path=str(p),
                    reader=dict(reader)) for p in paths]


def check_reader_options(reader: dict) -> None:
    """Every reader option checked as replay checks it, before any task runs."""
    from .cli import _csv_mapping, _fix_options, _frames, reader_namespace
    args = reader_namespace(reader)
    _frames(args)
    _csv_mapping(args)
    _fix_options(args)


def run(logs, grid: Mapping[str, Sequence], client=None, *, output=None, params: Optional[dict] = None,
        cache=True, workers: Optional[int] = None, fail_fast: bool = False, progress: bool = False,
        estimator: str = "grid", heatmap: Optional[Sequence[str]] = None, fixed_by_log=None,
        report: bool = True, stats: Optional[dict] = None):
    """Run a sweep and return its results (a pandas DataFrame, one row per (log, grid point)).

    logs: paths (anything replay reads), :class:`LogSpec` or dicts (:func:`as_log_specs`).
    grid: {parameter: [values]} of EstimatorConfig fields; params: fixed parameters.
    client: a distributed.Client (default: a LocalCluster of ``workers`` processes, closed at the
    end). output: the sweep's folder (rows, tables, report; default a temporary folder, deleted);
    re-running into the same folder skips the finished tasks. cache: True (``<output>/cache``),
    a folder, or False. fail_fast: stop at the first failed task. stats: a dict that receives
    {"tasks", "skipped", "run", "failed", "cache": {hits, misses, rebuilt}}."""
    from distributed import as_completed
    specs = as_log_specs(logs)
    for reader in {json.dumps(s.reader, sort_keys=True, default=str) for s in specs}:
        check_reader_options(json.loads(reader))
    tmp = None
    if output is None:
        tmp = tempfile.TemporaryDirectory(prefix="gridnav-sweep-")
        output = tmp.name
    try:
        out = _prepare_output(output)
        cache_dir = str(out / "cache") if cache is True else (str(cache) if cache else None)
        tasks = make_tasks(specs, grid, str(out / "rows"), cache_dir, fixed=params, fixed_by_log=fixed_by_log)
        if len({t.key for t in tasks}) != len(tasks):
            raise ValueError("the sweep names the same (log, parameters) pair twice")
        done = {t.key for t in tasks if finished_row(t) is not None}
        todo = [t for t in tasks if t.key not in done]
        summary = {"tasks": len(tasks), "skipped": len(done), "run": 0, "failed": 0,
                   "cache": {"hits": 0, "misses": 0, "rebuilt": 0}}
        if todo:
            own = client is None
            if own:
                client, cluster = start_client(workers)
            try:
                bar = SweepProgress(len(todo), progress, skipped=len(done))
                if progress and getattr(client, "dashboard_link", None):
                    try:
                        import bokeh  # noqa: F401
                        print(f"sweep: Dask dashboard {client.dashboard_link}", file=sys.stderr)
                    except ImportError:
                        pass
                futures = client.map(run_task, todo, key=[f"gridnav-task-{t.key}" for t in todo], pure=False)
                by_key = {t.key: t for t in todo}
                by_future = {f.key: t for f, t in zip(futures, todo)}
                seen = set()
                try:
                    for future in as_completed(futures):
                        row = _result(future, by_future[future.key])
                        if row["key"] in seen:
                            continue
                        seen.add(row["key"])
                        path = Path(by_key[row["key"]].rows) / f"{row['key']}.json"
                        if not path.exists():  # the worker could not write it: the client does
                            _write_row(str(path.parent), row["key"], row)
                        failed = row.get("status") != "ok"
                        summary["run"] += 1
                        summary["failed"] += int(failed)
                        if row.get("cache") in ("hit", "miss", "rebuilt"):
                            summary["cache"][{"hit": "hits", "miss": "misses"}.get(row["cache"], "rebuilt")] += 1
                        bar.update(failed)
                        if failed and fail_fast:
                            summary["stopped"] = f"--fail-fast: {row['log']}: {row.get('error')}"
                            break
                finally:  # Ctrl-C, --fail-fast: what is finished is on disk; the rest is cancelled
                    client.cancel([f for f in futures if not f.done()])
            finally:
                if own:
                    client.close()
                    if cluster is not None:
                        cluster.close()
        frame = merge_rows(tasks)
        if report and len(frame):
            write_results(frame, out, list(grid), estimator=estimator, heatmap=heatmap,
                          notes=[f"{summary['tasks']} tasks, {summary['skipped']} finished before "
                                 f"(skipped), {summary['run']} run now, {summary['failed']} failed."])
        if stats is not None:
            stats.update(summary)
        return frame
    finally:
        if tmp is not None:
            tmp.cleanup()

