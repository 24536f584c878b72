"""Tuning estimator parameters over many logs with Optuna, trials evaluated on Dask: ``gridnav tune``.

The objective of a trial is the chosen estimator's RMSE (``<estimator>_rmse_m`` of a sweep row:
against the log's truth, or against the fixes withheld by ``fix_period``), averaged over the
logs; each trial runs one :func:`gridnav.sweep.run_task` per log on the cluster (rows are written
and reused as in a sweep, so a re-run with the same seed repeats nothing).  The first trial of
every study is the defaults (where they lie in the ranges), so a study never ends worse than the
defaults on the logs it tunes on.

k-fold cross-validation over the logs (``folds`` >= 2): the logs are shuffled (``seed``) and split
into ``folds`` groups; each group is held out in turn, a study is run on the others, and its best
parameters and the defaults are evaluated on both sides: train and held-out figures side by side
show over-fitting.  Then a last study on every log gives the parameters written out:
``best.yaml`` (the node's ``estimator:`` section, for ``rosparam load``), ``best.toml`` (an
``[estimator]`` table, for ``gridnav replay --params-file``), ``tune.json`` and ``report.md``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Dict, List, Mapping, Optional, Sequence

import numpy as np

__all__ = ["parse_space", "run"]


def parse_space(items: Sequence[str]) -> Dict[str, tuple]:
    """``--range`` items: ``NAME=LO:HI`` (uniform; integers when both ends are integers and the
    parameter is an integer), ``NAME=LO:HI:log`` (log-uniform), ``NAME=A,B,C`` (choices)."""
    from .config_types import FIELD_TYPES
    from .pipeline import EstimatorConfig
    fields = EstimatorConfig().to_dict()
    space = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--range expects NAME=LO:HI, NAME=LO:HI:log or NAME=A,B,..., got {item!r}")
        name, text = (part.strip() for part in item.split("=", 1))
        if name not in fields:
            raise ValueError(f"--range: unknown parameter {name!r}; accepted: {', '.join(sorted(fields))}")
        if name in space:
            raise ValueError(f"--range {name} given twice")
        if ":" in text:
            parts = text.split(":")
            log = len(parts) == 3 and parts[2].strip().lower() == "log"
            if len(parts) not in (2, 3) or (len(parts) == 3 and not log):
                raise ValueError(f"--range {name}: expected LO:HI or LO:HI:log, got {text!r}")
            try:
                lo, hi = float(parts[0]), float(parts[1])
            except ValueError:
                raise ValueError(f"--range {name}: LO and HI must be numbers, got {text!r}") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi) or (log and lo <= 0):
                raise ValueError(f"--range {name}: need finite LO < HI (LO > 0 for log), got {text!r}")
            is_int = FIELD_TYPES.get(name, ("",))[0] == "int"
            kind = "int" if is_int and lo.is_integer() and hi.is_integer() else "float"
            for value in (lo, hi):  # both ends must be valid values of the parameter
                try:
                    EstimatorConfig.from_dict({name: int(value) if kind == "int" else value})
                except ValueError as err:
                    raise ValueError(f"--range: {err}") from None
            space[name] = (kind, lo, hi, log)
        else:
            from .cli import _parse_value
            choices = _parse_value(text)
            choices = choices if isinstance(choices, list) else [choices]
            for value in choices:
                try:
                    EstimatorConfig.from_dict({name: value})
                except ValueError as err:
                    raise ValueError(f"--range: {err}") from None
            space[name] = ("choice", choices)
    if not space:
        raise ValueError("tune needs at least one --range NAME=LO:HI")
    return space


def _suggest(trial, name: str, spec: tuple):
    if spec[0] == "choice":
        return trial.suggest_categorical(name, spec[1])
    kind, lo, hi, log = spec
    if kind == "int":
        return trial.suggest_int(name, int(lo), int(hi), log=log)
    return trial.suggest_float(name, lo, hi, log=log)


def _defaults_in(space: Mapping[str, tuple]) -> Optional[dict]:
    from .pipeline import EstimatorConfig
    defaults = EstimatorConfig().to_dict()
    point = {}
    for name, spec in space.items():
        value = defaults[name]
        if spec[0] == "choice":
            if value not in spec[1]:
                return None
        elif value is None or not (spec[1] <= value <= spec[2]):
            return None
        point[name] = value
    return point


class _Scorer:
    """Mean RMSE over logs of a parameter set, on the cluster (rows reused)."""

    def __init__(self, client, rows: str, cache: Optional[str], estimator: str, fixed: dict,
                 per_log: Sequence[dict]) -> None:
        self.client, self.rows, self.cache, self.estimator = client, rows, cache, estimator
        self.fixed, self.per_log = fixed, per_log
        self.tasks_run = 0

    def __call__(self, specs, indices: Sequence[int], point: dict) -> float:
        from .sweep import evaluate_tasks, make_tasks
        chosen = [specs[i] for i in indices]
        tasks = make_tasks(chosen, {}, self.rows, self.cache, fixed={**self.fixed, **point},
                           fixed_by_log=[self.per_log[i] for i in indices])
        rows = evaluate_tasks(self.client, tasks)
        self.tasks_run += len(tasks)
        values = [r.get(f"{self.estimator}_rmse_m") if r.get("status") == "ok" else None for r in rows]
        if any(v is None or not math.isfinite(float(v)) for v in values):
            return math.nan  # a failed task or no reference: no score
        return float(np.mean(values))


def _study(scorer: _Scorer, specs, indices, space, trials: int, seed: int) -> dict:
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    defaults = _defaults_in(space)
    if defaults is not None:
        study.enqueue_trial(defaults)

    def objective(trial):
        point = {name: _suggest(trial, name, spec) for name, spec in space.items()}
        return scorer(specs, indices, point)

    study.optimize(objective, n_trials=trials)
    done = [t for t in study.trials if t.value is not None and math.isfinite(t.value)]
    if not done:
        raise ValueError("no trial gave a score: every task failed or no log has a reference (truth, or "
                         "fixes withheld with --fix-period)")
    return {"params": dict(study.best_params), "value": float(study.best_value),
            "trials": [{"number": t.number, "params": dict(t.params),
                        "value": t.value if t.value is not None and math.isfinite(t.value) else None}
                       for t in study.trials]}


def _folds(n: int, folds: int, seed: int) -> List[np.ndarray]:
    order = np.random.default_rng(seed).permutation(n)
    return [np.sort(part) for part in np.array_split(order, folds)]


def _plain(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    return value


def run(logs, space, client=None, *, trials: int = 20, folds: int = 3, params: Optional[dict] = None,
        estimator: str = "grid", output=None, cache=True, workers: Optional[int] = None, seed: int = 0,
        fixed_by_log=None) -> dict:
    """Tune the parameters of ``space`` (``{name: spec}`` of :func:`parse_space`, or
    ``{name: (lo, hi)}`` / ``{name: [choices]}``) over ``logs`` (as :func:`gridnav.sweep.run`).

    Returns the document written as tune.json: "folds" (train and held-out logs, the fold's best
    parameters, train and held-out RMSE of them and of the defaults), "best" (the parameters of
    the study on every log), "best_rmse_m", "defaults_rmse_m", "trials"."""
    import tempfile
    from .sweep import _prepare_output, as_log_specs, check_reader_options, start_client
    if not isinstance(trials, int) or trials < 1:
        raise ValueError(f"--trials must be an integer >= 1, got {trials!r}")
    space = {k: (v if isinstance(v, tuple) and v and v[0] in ("int", "float", "choice") else
                 ("choice", list(v)) if isinstance(v, list) else ("float", float(v[0]), float(v[1]), False))
             for k, v in dict(space).items()}
    specs = as_log_specs(logs)
    for spec in specs:
        check_reader_options(spec.reader)
    n = len(specs)
    if not isinstance(folds, int) or not (folds == 1 or 2 <= folds <= n):
        raise ValueError(f"--folds must be 1 (no cross-validation) or in [2, {n}] (the number of logs), got {folds!r}")
    per_log = list(fixed_by_log) if fixed_by_log is not None else [{}] * n
    tmp = tempfile.TemporaryDirectory(prefix="gridnav-tune-") if output is None else None
    out = _prepare_output(tmp.name if tmp else output)
    own = client is None
    cluster = None
    try:
        if own:
            client, cluster = start_client(workers)
        cache_dir = str(out / "cache") if cache is True else (str(cache) if cache else None)
        scorer = _Scorer(client, str(out / "rows"), cache_dir, estimator, dict(params or {}), per_log)
        defaults = {}
        doc = {"space": {k: list(v) for k, v in space.items()}, "estimator": estimator, "trials_per_study": trials,
               "seed": seed, "logs": [s.name for s in specs], "fixed": dict(params or {}), "folds": []}
        if folds >= 2:
            for k, held in enumerate(_folds(n, folds, seed)):
                train = [i for i in range(n) if i not in set(held.tolist())]
                found = _study(scorer, specs, train, space, trials, seed + k)
                doc["folds"].append({
                    "fold": k, "train": [specs[i].name for i in train], "held_out": [specs[i].name for i in held],
                    "params": {p: _plain(v) for p, v in found["params"].items()},
                    "train_rmse_m": scorer(specs, train, found["params"]),
                    "held_out_rmse_m": scorer(specs, held.tolist(), found["params"]),
                    "defaults_train_rmse_m": scorer(specs, train, defaults),
                    "defaults_held_out_rmse_m": scorer(specs, held.tolist(), defaults)})
        final = _study(scorer, specs, list(range(n)), space, trials, seed + folds)
        doc["best"] = {p: _plain(v) for p, v in final["params"].items()}
        doc["best_rmse_m"] = final["value"]
        doc["defaults_rmse_m"] = scorer(specs, list(range(n)), defaults)
        doc["trials"] = final["trials"]
        doc["tasks_evaluated"] = scorer.tasks_run
        _write_outputs(out, doc, {**dict(params or {}), **doc["best"]})
        return doc
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
        if tmp is not None:
            tmp.cleanup()


def _fmt(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.4f}"


def _write_outputs(out: Path, doc: dict, best: dict) -> None:
    from .outputs import write_json, write_text
    from .tomlfile import dumps_toml
    write_json(out / "tune.json", doc, allow_nan=True, default=str)
    header = (f"# gridnav tune: best parameters (mean {doc['estimator']} RMSE over {len(doc['logs'])} logs "
              f"{_fmt(doc['best_rmse_m'])} m; defaults {_fmt(doc['defaults_rmse_m'])} m)\n")
    yaml = header + "# rosparam load best.yaml /gridnav  (the node's ~estimator parameters)\nestimator:\n"
    yaml += "".join(f"  {k}: {json.dumps(v)}\n" for k, v in best.items())
    write_text(out / "best.yaml", yaml)
    write_text(out / "best.toml", header + "# gridnav replay LOG --params-file best.toml -o OUT\n"
               + dumps_toml({"estimator": best}))
    lines = ["# gridnav tune", "", f"Objective: mean {doc['estimator']} RMSE over the logs [m]; "
             f"{doc['trials_per_study']} trials per study (the first: the defaults); "
             f"{doc['tasks_evaluated']} tasks evaluated.", ""]
    if doc["folds"]:
        lines += ["## Cross-validation over the logs", "",
                  "| fold | held-out logs | parameters | train: tuned | train: defaults | held-out: tuned | "
                  "held-out: defaults |", "|---|---|---|---:|---:|---:|---:|"]
        for f in doc["folds"]:
            found = ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in f["params"].items())
            lines.append(f"| {f['fold']} | {', '.join(f['held_out'])} | {found} | "
                         f"{_fmt(f['train_rmse_m'])} | {_fmt(f['defaults_train_rmse_m'])} | "
                         f"{_fmt(f['held_out_rmse_m'])} | {_fmt(f['defaults_held_out_rmse_m'])} |")
        lines.append("")
    lines += ["## Best parameters (study on every log)", "",
              "".join(f"- {k} = {v!r}\n" for k, v in doc["best"].items()),
              f"Mean RMSE {_fmt(doc['best_rmse_m'])} m (defaults {_fmt(doc['defaults_rmse_m'])} m). "
              "Written to best.yaml (node) and best.toml (replay --params-file)."]
    write_text(out / "report.md", "\n".join(lines) + "\n")
