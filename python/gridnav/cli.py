"""Command line: gridnav demo | simulate | replay | sweep | tune | ratemap | info | compare | params | scenarios."""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import List, Optional

__all__ = ["main"]


def _parse_value(text: str):
    if text.startswith("["):  # a JSON / TOML array, e.g. dive.excursions=[[70,30],[165,25]] or []
        import json
        try:
            return json.loads(text)
        except ValueError:
            raise ValueError(f"{text!r} is not an array: write it as JSON, e.g. [[70, 30], [165, 25]]") from None
    if "," in text:  # a list, e.g. initial_position=1.5,0 or a covariance diagonal
        return [_parse_value(part.strip()) for part in text.split(",")]
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if low == "none":
        return None
    return text


def _duration(text: str) -> float:
    """--duration: seconds of simulated time, checked here so the message names the option."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds, got {text!r}") from None
    if not (0.1 <= value <= 1e6):
        raise argparse.ArgumentTypeError(f"must be in [0.1, 1000000] s, got {text}")
    return value


def _parse_sets(items: Optional[List[str]], what: str) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"{what} expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        try:
            out[key.strip()] = _parse_value(value.strip())
        except ValueError as exc:
            raise ValueError(f"{what} {key.strip()}: {exc}") from None
    return out


def _estimator_config(args, build: bool = True):
    """The EstimatorConfig of the command line (ValueError naming the parameter); with build, one
    estimator is built from it too, so that a network that forms no bump is a parameter error
    now rather than an error of every log (a sweep's fixed part alone is not built)."""
    from .pipeline import EstimatorConfig
    values = {}
    if getattr(args, "params_file", None):
        from .tomlfile import read_toml
        table = read_toml(args.params_file).get("estimator")
        if not isinstance(table, dict):
            raise ValueError(f"--params-file {args.params_file}: no [estimator] table")
        values.update(table)
    values.update(_parse_sets(getattr(args, "param", None), "--param"))
    if getattr(args, "no_ekf", False):
        values["ekf"] = False
    offset = getattr(args, "heading_offset", None)
    if offset is not None:
        import math
        if "heading_offset" in values:
            raise ValueError("give the heading offset once: --heading-offset DEG or --param heading_offset=RAD, "
                             "not both")
        if not math.isfinite(offset):
            raise ValueError(f"--heading-offset must be a finite number of degrees, got {offset!r}")
        values["heading_offset"] = math.radians(offset)
    for name in ("process_noise_covariance", "initial_estimate_covariance"):
        text = getattr(args, name, None)
        if text:
            option = "--" + name.replace("_", "-")
            try:
                values[name] = [float(x) for x in text.split(",")]
            except ValueError:
                raise ValueError(f"{option} expects 6 comma-separated numbers, got {text!r}") from None
    try:
        config = EstimatorConfig.from_dict(values)
    except ValueError as err:  # names the parameter, the value and what is accepted
        raise ValueError(f"--param: {err}") from None
    if not build:
        return config
    from .pipeline import StreamingEstimator
    try:  # the network must form its bump with these parameters: said now, not for every log
        StreamingEstimator(config)
    except RuntimeError as err:
        raise ValueError(f"--param: the estimator cannot be built with these parameters: {err}") from None
    return config


def _print_table(doc: dict) -> None:
    from .report import metrics_markdown_table
    print(metrics_markdown_table(doc))


def _inputs(args, *names: str) -> List[str]:
    """The paths the command reads (its arguments ``names`` and any --csv-mapping file) that
    exist: the output folder must neither hold them nor lie inside them."""
    items = []
    for name in names + ("csv_mapping",):
        value = getattr(args, name, None)
        for item in value if isinstance(value, (list, tuple)) else [value]:
            if item and os.path.lexists(item):
                items.append(item)
    return items


def _output_folder(args, inputs=()) -> Path:
    """-o/--output, checked before any work: named, outside every input, and a folder gridnav
    may (re)build (gridnav.outputs.check_output_folder)."""
    from .outputs import OutputError, check_output_folder, legacy_output
    try:
        out = check_output_folder(args.output, inputs)
    except OutputError as err:
        raise OutputError(f"-o/--output: {err}") from None
    if legacy_output(out):
        from .outputs import display_path
        _warn(args.command, f"{display_path(out)} is the output of an older gridnav (no manifest, "
                            "only gridnav's files): it is replaced as a whole")
    return out


def cmd_demo(args) -> int:
    from .experiment import demo
    out = _output_folder(args)
    doc = demo(out, seed=args.seed, show_progress=not args.quiet, animate=args.animate)
    _print_table(doc)
    print(f"\nwrote {out}/metrics.json, {out}/report.md and figures under {out}/")
    return 0


def cmd_simulate(args) -> int:
    from .experiment import run_scenario
    _output_folder(args, _inputs(args, "scenario"))
    if args.bag is not None and not args.bag.strip():
        raise ValueError("--bag must name a file (got an empty string)")
    overrides = _parse_sets(args.set, "--set")
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    if args.dvl_noise is not None:
        overrides["dvl.noise_std"] = args.dvl_noise
    from .fixes import FixSelection
    selection = FixSelection.build(args.fix_period, args.holdout_topic or (), args.holdout_every)
    run = run_scenario(args.scenario, args.output, seed=args.seed, overrides=overrides or None,
                       config=_estimator_config(args), bag=args.bag, show_progress=not args.quiet,
                       animate=args.animate, fix_period=selection, tum=args.tum,
                       bag_frames=_bag_frames(args), smooth=args.smooth)
    _print_table({run.name: run.entry})
    for note in run.notes:
        print(note)
    for warning in systematic_rejection_warnings(run):
        _warn("simulate", warning)
    print(f"\nwrote {len(run.artefacts)} files under {args.output}")
    return 0


def _sensor_frames(args) -> dict:
    """FrameConfig keywords of --dvl-frames / --imu-frames (those given), checked."""
    from .io import frames as fr
    out = {}
    if getattr(args, "dvl_frames", None):
        out["dvl_body"] = fr.parse_dvl_frames(args.dvl_frames)
    if getattr(args, "imu_frames", None):
        out["imu_world"], out["imu_body"] = fr.parse_imu_frames(args.imu_frames)
    return out


def _bag_frames(args):
    """simulate's --bag-dvl-frames / --bag-imu-frames as a FrameConfig (None: neither given)."""
    from .io import FrameConfig
    from .io import frames as fr
    kw = {}
    if args.bag_dvl_frames:
        kw["dvl_body"] = fr.parse_dvl_frames(args.bag_dvl_frames, "--bag-dvl-frames")
    if args.bag_imu_frames:
        kw["imu_world"], kw["imu_body"] = fr.parse_imu_frames(args.bag_imu_frames, "--bag-imu-frames")
    if (kw or args.bag_imu_frames) and args.bag is None:
        raise ValueError("--bag-dvl-frames and --bag-imu-frames apply with --bag")
    return FrameConfig(**kw) if kw else None


def _frames(args):
    from .io import FrameConfig, Mounting
    return FrameConfig(world=args.world or "enu", body=args.body or "flu",
                       dvl_mounting=Mounting.parse(args.dvl_mounting) if args.dvl_mounting else Mounting(),
                       imu_mounting=Mounting.parse(args.imu_mounting) if args.imu_mounting else Mounting(),
                       **_sensor_frames(args))


def _csv_mapping(args):
    """The CSV column mapping, with any frame options (and --fix-std) given on the command line
    applied over it."""
    import dataclasses
    from .io import load_mapping
    mapping = load_mapping(args.csv_mapping or "default")
    overrides = {k: getattr(args, k) for k in ("world", "body", "dvl_mounting", "imu_mounting")
                 if getattr(args, k, None)}
    if getattr(args, "world", None) or getattr(args, "body", None):
        # --world/--body set both sensors: the mapping's per-sensor conventions give way to them
        overrides.update(dvl_frames="", imu_frames="")
    _sensor_frames(args)  # checked, naming the option
    for key in ("dvl_frames", "imu_frames"):
        if getattr(args, key, None):
            overrides[key] = getattr(args, key)
    if getattr(args, "fix_std", None) is not None:
        overrides["fixes_std"] = float(args.fix_std)
    return dataclasses.replace(mapping, **overrides) if overrides else mapping


def _parse_datum(text):
    """--datum LAT,LON[,ALT] (deg, deg, m) -> a tuple, checked (gridnav.io.bag.check_datum)."""
    from .io.bag import check_datum
    if text is None:
        return None
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"--datum expects LAT,LON[,ALT] in deg, deg, m (e.g. 47.6062,-122.349), "
                         f"got {text!r}") from None
    try:
        return check_datum(values)
    except ValueError as err:
        raise ValueError(f"--datum: {err}") from None


def _fix_options(args) -> dict:
    """The fix and depth options of replay, checked before any log is read: read_bag keywords
    (fix_topics, depth_topic, fix_std, datum, water_density, atmospheric_pressure; only those
    given) and fix_period (a gridnav.fixes.FixSelection of --fix-period, --holdout-topic and
    --holdout-every)."""
    from .fixes import FixSelection
    from .io.bag import check_depth_parameters, check_fix_std
    out = {}
    topics = getattr(args, "fix_topic", None) or []
    for topic in topics:
        if not str(topic).strip():
            raise ValueError("--fix-topic must name a topic (got an empty string)")
    if topics:
        out["fix_topics"] = list(topics)
    depth = getattr(args, "depth_topic", None)
    if depth is not None:
        if not str(depth).strip():
            raise ValueError("--depth-topic must name a topic (got an empty string)")
        out["depth_topic"] = depth
    if getattr(args, "fix_std", None) is not None:
        try:
            out["fix_std"] = check_fix_std(args.fix_std)
        except ValueError as err:
            raise ValueError(f"--fix-std: {err}") from None
    datum = _parse_datum(getattr(args, "datum", None))
    if datum is not None:
        out["datum"] = datum
    density = getattr(args, "water_density", None)
    pressure = getattr(args, "atmospheric_pressure", None)
    if density is not None or pressure is not None:
        from .io.pressure import ATMOSPHERIC_PA, WATER_DENSITY_KG_M3
        rho, p_atm = check_depth_parameters(WATER_DENSITY_KG_M3 if density is None else density,
                                            ATMOSPHERIC_PA if pressure is None else pressure)
        if density is not None:
            out["water_density"] = rho
        if pressure is not None:
            out["atmospheric_pressure"] = p_atm
    out["fix_period"] = FixSelection.build(getattr(args, "fix_period", None),  # names the options
                                           getattr(args, "holdout_topic", None) or (),
                                           getattr(args, "holdout_every", None))
    return out


#: replay options that apply to bags only (a CSV log's mapping says where its fixes and depth are).
_BAG_ONLY = {"fix_topics": "--fix-topic", "depth_topic": "--depth-topic", "datum": "--datum",
             "water_density": "--water-density", "atmospheric_pressure": "--atmospheric-pressure"}


def _load(args, path: Path, config, frames, mapping, fix_options=None):
    from .io import load_log
    from .io.loader import is_bag
    from .progress import ProgressBar, bag_progress
    fix_options = {k: v for k, v in (fix_options or {}).items() if k != "fix_period"}
    if is_bag(path):  # ROS 1 or ROS 2
        return load_log(path, dvl_topic=args.dvl_topic, imu_topic=args.imu_topic, truth_topic=args.truth_topic,
                        frames=frames, use_receive_time=args.receive_time, dvl_frame_id=args.dvl_frame_id,
                        imu_frame_id=args.imu_frame_id,
                        dvl_default_std=config.default_dvl_std,
                        progress=bag_progress(ProgressBar(f"read {path.name}", not args.quiet)), **fix_options)
    if args.receive_time:
        raise ValueError("--receive-time applies to bags only; CSV logs carry one time column per file")
    frame_options = [o for o, v in (("--dvl-frame-id", args.dvl_frame_id), ("--imu-frame-id", args.imu_frame_id))
                     if v is not None]
    if frame_options:
        raise ValueError(f"{', '.join(frame_options)} appl{'ies' if len(frame_options) == 1 else 'y'} to bags only "
                         "(a CSV file names its rows' sensor in a column: set source_column and source in the "
                         "mapping's [dvl] / [heading] section)")
    given = [option for key, option in _BAG_ONLY.items() if key in fix_options]
    if given:
        raise ValueError(f"{', '.join(given)} appl{'ies' if len(given) == 1 else 'y'} to bags only; a CSV log's "
                         "fixes and depth are <run>_fixes.csv and <run>_depth.csv, read by the mapping's [fixes] "
                         "and [depth] sections (--fix-std sets its [fixes] std)")
    options = {"mapping": mapping}
    if args.run:
        options["run"] = args.run
    return load_log(path, **options)


def _check_dvl_speeds(log, config) -> None:
    """Too many DVL samples over max_speed_mps: ValueError (most of them) or a reader warning."""
    from .io.velocity_units import speed_limit_findings
    error, warnings = speed_limit_findings(log.dvl.v_body, log.dvl.valid, config.max_speed_mps, log.name)
    if error is not None:
        raise ValueError(error)
    log.report.setdefault("warnings", []).extend(warnings)


#: replay's reader options (argparse destinations): how a log is read.  fix_period is applied when
#: the estimators run (gridnav.experiment.evaluate), not by the reader.
READER_KEYS = ("dvl_topic", "imu_topic", "truth_topic", "dvl_frame_id", "imu_frame_id", "world", "body",
               "dvl_frames", "imu_frames", "dvl_mounting", "imu_mounting",
               "receive_time", "csv_mapping", "run", "fix_topic", "fix_std", "datum", "depth_topic",
               "water_density", "atmospheric_pressure", "fix_period", "holdout_topic", "holdout_every")
#: READER_KEYS that choose which fixes are fed (applied by evaluate, not by the reader).
SELECTION_KEYS = ("fix_period", "holdout_topic", "holdout_every")


def reader_namespace(options: Optional[dict] = None, quiet: bool = True) -> argparse.Namespace:
    """The namespace replay would parse for these reader options (READER_KEYS; the rest at replay's
    defaults), to read a log exactly as ``gridnav replay`` does.  An unknown key is a ValueError."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(READER_KEYS))
    if unknown:
        raise ValueError(f"unknown reader option(s) {', '.join(unknown)}; accepted: {', '.join(READER_KEYS)}")
    args = build_parser().parse_args(["replay", "LOG", "-o", "OUT"])
    for key, value in options.items():
        if key in ("fix_topic", "holdout_topic", "fix_period") and isinstance(value, (str, int, float)) \
                and not isinstance(value, bool):
            value = [value]
        setattr(args, key, value)
    args.quiet = quiet
    return args


def read_log(args, path: Path, config, frames, mapping, fix_options, cache=None):
    """Read one log as replay does (``_load``); through ``cache`` (a gridnav.logcache.LogCache)
    when given.  Returns (log, cache outcome: "hit", "miss", "rebuilt" or "" without a cache)."""
    def build():
        return _load(args, path, config, frames, mapping, fix_options)
    if cache is None:
        return build(), ""
    from .io.loader import is_bag
    options = {k: getattr(args, k, None) for k in READER_KEYS if k not in SELECTION_KEYS}
    if is_bag(path):  # the bag reader fills DVL covariances from it
        options["default_dvl_std"] = config.default_dvl_std
    return cache.log(path, options, build)


#: Exit statuses of ``gridnav replay`` (see README, "Robustness").
EXIT_OK, EXIT_SOME_FAILED, EXIT_ERROR, EXIT_WARNINGS = 0, 1, 2, 3


class _NothingReplayed(Exception):
    pass


def _failure_reason(err: BaseException) -> str:
    from .io import LogReadError
    from .outputs import display_path
    if isinstance(err, (LogReadError, ValueError, OSError, RuntimeError, OverflowError)):
        return display_path(str(err))
    return display_path(f"internal error ({type(err).__name__}: {err}); please report it")


def _with_input(record) -> str:
    """'input: reason', without repeating the input where the reason already starts with it."""
    reason = str(record.reason)
    return reason if reason.startswith(f"{record.input}:") else f"{record.input}: {reason}"


def _warn(command: str, text: str) -> None:
    from .outputs import display_path
    print(f"gridnav {command}: warning: {display_path(text)}", file=sys.stderr)


def _write_run(folder: Path, run, log, record, path: Path, tum: bool = False) -> List[str]:
    from .experiment import write_fixes_csv, write_run_artefacts, write_trajectory_csv
    from .outputs import display_path, write_json
    files = [write_trajectory_csv(folder / "trajectory.csv", run, log)]
    files += [f for f in [write_fixes_csv(folder / "fixes.csv", run)] if f]
    files += write_run_artefacts(folder, run, log)
    if tum:  # --tum: each estimator's trajectory and the reference, for evo
        from .experiment import write_tum_files
        files += write_tum_files(folder, run, log)
    summary = {"log": display_path(path), "run_name": record.name, "reader": log.report,
               "warnings": list(record.warnings),
               "estimator": {k: v for k, v in run.result.stats.items() if k != "reader"},
               "config": run.config.to_dict() if run.config is not None else None,
               "innovation": run.innovation}
    files.append(write_json(folder / "summary.json", summary, default=str))
    return files


def cmd_replay(args) -> int:
    from . import batch
    from . import metrics as gm
    from . import report
    from .experiment import evaluate, _stats_notes
    from .outputs import display_path, staged_folder, write_json
    from .progress import ProgressBar
    # Everything the command line says is checked before any log is read.
    inputs = _inputs(args, "logs")
    out = _output_folder(args, inputs)
    config = _estimator_config(args)
    fix_options = _fix_options(args)
    mapping = _csv_mapping(args)
    frames = _frames(args)
    cache = None
    if args.cache is not None:
        from .logcache import LogCache
        cache_path = Path(os.path.realpath(os.fspath(args.cache)))
        out_path = Path(os.path.realpath(os.fspath(out)))
        if cache_path == out_path or out_path in cache_path.parents:
            raise ValueError(f"--cache {args.cache}: the cache folder lies inside the output folder "
                             f"{display_path(out)}, which a replay replaces as a whole; name a cache "
                             "folder outside it")
        try:
            cache = LogCache(args.cache)
        except ValueError as err:
            raise ValueError(f"--cache: {err}") from None
    paths, input_notes = batch.expand_inputs(args.logs, mapping.dvl_suffix, mapping.heading_suffix, args.run)
    bases = [batch.base_name(p, mapping.dvl_suffix, mapping.heading_suffix, args.run) for p in paths]
    records = [batch.RunRecord(p, n) for p, n in zip(paths, batch.unique_run_names(paths, bases))]
    single = len(records) == 1
    print("runs (input -> run name):")
    for r in records:
        print(f"  {r.input} -> {r.name}")
    for note in input_notes:
        print(note)

    doc, files, warnings, run_notes, reader_reports = {}, [], [], {}, {}
    try:
        with staged_folder(out, inputs) as stage:
            stop = False
            for record in records:
                if stop:
                    record.status, record.reason = "skipped", "not attempted (--fail-fast)"
                    continue
                try:
                    log, _ = read_log(args, record.path, config, frames, mapping, fix_options, cache)
                    log.name = record.name
                    _check_dvl_speeds(log, config)
                    record.warnings = [str(w) for w in log.report.get("warnings", [])]
                    for w in record.warnings:
                        _warn("replay", f"{record.input}: {w}")
                    run = evaluate(log, config, progress=ProgressBar(f"estimate {record.name}", not args.quiet),
                                   fix_period=fix_options["fix_period"], smooth=args.smooth)
                    for w in systematic_rejection_warnings(run):
                        record.warnings.append(w)
                        _warn("replay", f"{record.input}: {w}")
                    if single:
                        run_files = _write_run(stage, run, log, record, record.path, tum=args.tum)
                        record.folder = "."
                    else:
                        with staged_folder(stage / record.name) as sub:  # swapped in when complete
                            written = _write_run(sub, run, log, record, record.path, tum=args.tum)
                        run_files = [str(stage / record.name / Path(f).relative_to(sub)) for f in written]
                        record.folder = record.name
                except Exception as err:  # one bad log must not cost the others their results
                    record.status, record.reason = "failed", _failure_reason(err)
                    print(f"gridnav replay: error: {_with_input(record)}", file=sys.stderr)
                    stop = args.fail_fast
                    continue
                record.status = "ok"
                doc[record.name] = run.entry
                files += run_files
                prefix = f"{record.name}: "
                run_notes[record.name] = {
                    "hints": [str(n) for n in log.report.get("notes", [])],
                    "notes": [n[len(prefix):] if n.startswith(prefix) else n for n in _stats_notes(run)]}
                reader_reports[record.name] = log.report
                warnings += [f"{record.name}: {w}" for w in record.warnings]
            if not doc:
                raise _NothingReplayed()
            failures = [(r.input, r.reason) for r in records if r.status != "ok"]
            write_json(stage / "runs.json", batch.runs_document(records, strict=bool(args.strict)))
            files.append(gm.write_metrics_json(doc, stage / "metrics.json"))
            mapping_notes = [f"input {r.input} -> run {r.name}" + ("" if r.status == "ok" else f" ({r.status})")
                             for r in records]
            report.write_report(stage, doc, files, mapping_notes + input_notes, title="gridnav replay",
                                warnings=warnings, failures=failures, run_notes=run_notes,
                                reader_reports=reader_reports)
    except _NothingReplayed:
        print(f"gridnav replay: error: no input could be replayed; {display_path(out)} was left as it was",
              file=sys.stderr)
        return EXIT_ERROR
    except OSError as err:  # writing the run set failed (a full disk ...): nothing was replaced
        print(f"gridnav replay: error: {display_path(str(err))}; {display_path(out)} was left as it was",
              file=sys.stderr)
        return EXIT_ERROR
    _print_table(doc)
    for name, items in run_notes.items():  # every run's hints and notes, grouped by run
        print(f"\n{name}:", file=sys.stderr)
        for hint in items["hints"]:
            print(f"  hint: {display_path(hint)}", file=sys.stderr)
        for note in items["notes"]:
            print(f"  {display_path(note)}", file=sys.stderr)
    if cache is not None:
        c = cache.stats
        print(f"log cache {display_path(cache.folder)}: {c.hits} hits, {c.misses} read and cached, {c.rebuilt} rebuilt")
    where = f"{display_path(out)}/" if single else f"{display_path(out)}/<run>/"
    print(f"\nwrote {display_path(out)}/metrics.json, runs.json, report.md; trajectory.csv, summary.json"
          f"{', *.tum' if args.tum else ''} and figures under {where}")
    failed = [r for r in records if r.status != "ok"]
    if failed:
        print(f"\ngridnav replay: {sum(r.status == 'failed' for r in failed)} of {len(records)} inputs failed"
              + (f", {sum(r.status == 'skipped' for r in failed)} not attempted (--fail-fast)"
                 if any(r.status == "skipped" for r in failed) else "") + ":", file=sys.stderr)
        for r in failed:
            print(f"  {_with_input(r)}", file=sys.stderr)
        return EXIT_SOME_FAILED
    if warnings:
        print(f"\ngridnav replay: {len(warnings)} warning(s); see report.md and summary.json:", file=sys.stderr)
        for w in warnings:
            print(f"  {display_path(w)}", file=sys.stderr)
        if args.strict:
            print("gridnav replay: --strict: exit status 3 because of the warnings above", file=sys.stderr)
            return EXIT_WARNINGS
    return EXIT_OK


def systematic_rejection_warnings(run) -> list:
    """gridnav.fixes.systematic_rejections of a run's fed fixes (fixes.csv's decisions)."""
    from . import fixes as gf
    if run.fixes is None:
        return []
    return gf.systematic_rejections(gf.decision_tally(run.fix_table()))


def _grid_option(items) -> dict:
    """--grid KEY=V1,V2,... (repeatable) -> {KEY: [values]}."""
    grid = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--grid expects KEY=V1,V2,..., got {item!r}")
        key, text = item.split("=", 1)
        key = key.strip()
        if key in grid:
            raise ValueError(f"--grid {key} given twice")
        value = _parse_value(text.strip())
        grid[key] = value if isinstance(value, list) else [value]
    return grid


def _fixed_params(args) -> dict:
    """The estimator options of the command line (--param, --no-ekf ...) that differ from the defaults."""
    from .pipeline import EstimatorConfig
    defaults = EstimatorConfig().to_dict()
    # Not built: the sweep's grid values complete these parameters.
    return {k: v for k, v in _estimator_config(args, build=False).to_dict().items() if v != defaults[k]}


def _reader_from_args(args) -> dict:
    return {k: getattr(args, k) for k in READER_KEYS if getattr(args, k, None) not in (None, False)}


def _sweep_file(path, reader: dict, fixed: dict):
    """A TOML sweep file -> (log specs, fixed parameters per log, grid, fixed parameters):

        [grid]                     # parameter -> values
        alpha = [0.5, 1, 2]
        [params]                   # fixed parameters of every task
        fusion = false
        [[logs]]                   # a group of logs (paths relative to this file) ...
        paths = ["dives/", "extra/night1.bag"]
        reader = {fix_topic = ["/usbl/pose"], fix_period = 10}   # ... with replay's reader options
        params = {fix_rejection_threshold = 5}                   # ... and its own fixed parameters
        [[scenarios]]              # simulated runs
        name = "lawnmower"
        seeds = "1-5"
        set = {duration_s = 120}
    """
    from .sweep import LogSpec, as_log_specs, parse_seeds
    from .tomlfile import read_toml
    path = Path(path)
    doc = read_toml(path)
    unknown = sorted(set(doc) - {"grid", "params", "logs", "scenarios"})
    if unknown:
        raise ValueError(f"{path}: unknown table(s) {', '.join(unknown)}; accepted: grid, params, logs, scenarios")
    grid = {k: (v if isinstance(v, list) else [v]) for k, v in dict(doc.get("grid", {})).items()}
    fixed = {**fixed, **dict(doc.get("params", {}))}
    specs, per_log = [], []
    for i, group in enumerate(doc.get("logs", [])):
        extra = sorted(set(group) - {"paths", "reader", "params"})
        if extra or "paths" not in group:
            raise ValueError(f"{path}: [[logs]] #{i + 1} takes paths (required), reader and params; got "
                             f"{', '.join(sorted(group))}")
        paths = [str(p if Path(p).is_absolute() else path.parent / p) for p in group["paths"]]
        group_reader = {**reader, **dict(group.get("reader", {}))}
        if group_reader.get("csv_mapping") and not Path(group_reader["csv_mapping"]).is_absolute() \
                and (path.parent / group_reader["csv_mapping"]).is_file():
            group_reader["csv_mapping"] = str(path.parent / group_reader["csv_mapping"])
        got = as_log_specs([{"path": p, "reader": group_reader} for p in paths])
        specs += got
        per_log += [dict(group.get("params", {}))] * len(got)
    for i, group in enumerate(doc.get("scenarios", [])):
        extra = sorted(set(group) - {"name", "seeds", "set", "reader", "params"})
        if extra or "name" not in group:
            raise ValueError(f"{path}: [[scenarios]] #{i + 1} takes name (required), seeds, set, reader and params;"
                             f" got {', '.join(sorted(group))}")
        name = str(group["name"])
        if name.endswith(".toml") and not Path(name).is_absolute():
            name = str(path.parent / name)
        for seed in parse_seeds(group.get("seeds", 1)):
            specs.append(LogSpec(name=f"{Path(name).stem}_seed{seed}", scenario=name, seed=seed,
                                 overrides=dict(group.get("set", {})), reader=dict(group.get("reader", {}))))
            per_log.append(dict(group.get("params", {})))
    return specs, per_log, grid, fixed


def _sweep_inputs(args):
    """(log specs, fixed parameters per log, grid, fixed parameters) of the sweep/tune command line."""
    from .sweep import LogSpec, as_log_specs, parse_seeds
    reader = _reader_from_args(args)
    fixed = _fixed_params(args)
    grid = _grid_option(getattr(args, "grid", None))
    specs, per_log = [], []
    if getattr(args, "config", None):
        specs, per_log, file_grid, fixed = _sweep_file(args.config, reader, fixed)
        for key in grid:
            if key in file_grid:
                raise ValueError(f"--grid {key} is also in the [grid] of {args.config}; give it once")
        grid = {**file_grid, **grid}
    if args.logs:
        got = as_log_specs([{"path": p, "reader": reader} for p in args.logs])
        specs += got
        per_log += [{}] * len(got)
    overrides = _parse_sets(args.set, "--set")
    if args.duration is not None:
        overrides["duration_s"] = args.duration
    if (overrides or args.seeds) and not args.scenario:
        raise ValueError("--seeds, --set and --duration apply to --scenario")
    sim_reader = {k: getattr(args, k) for k in SELECTION_KEYS if getattr(args, k, None) is not None}
    for name in args.scenario or []:
        for seed in parse_seeds(args.seeds or "1"):
            specs.append(LogSpec(name=f"{Path(name).stem}_seed{seed}", scenario=name, seed=seed,
                                 overrides=dict(overrides), reader=dict(sim_reader)))
            per_log.append({})
    if not specs:
        raise ValueError("no logs: name logs, --scenario NAME or a --config sweep file with [[logs]] or [[scenarios]]")
    names = [s.name for s in specs]
    from . import batch
    for spec, name in zip(specs, batch.unique_run_names([Path(s.path or s.name) for s in specs], names)):
        spec.name = name
    return specs, per_log, grid, fixed


def _sweep_output_outside_inputs(args, specs) -> None:
    """A sweep or tune folder must neither hold nor lie inside the logs, sweep file or scenario
    files it reads (gridnav.outputs.check_inputs_outside), checked before any task runs."""
    from .outputs import OutputError, check_inputs_outside
    inputs = [s.path for s in specs if getattr(s, "path", None)] + _inputs(args, "logs", "config", "scenario")
    try:
        check_inputs_outside(args.output, inputs)
    except OutputError as err:
        raise OutputError(f"-o/--output: {err}") from None


def cmd_sweep(args) -> int:
    from . import sweep
    from .outputs import display_path
    specs, per_log, grid, fixed = _sweep_inputs(args)
    _sweep_output_outside_inputs(args, specs)
    if args.heatmap:
        pair = [p.strip() for p in args.heatmap.split(",")]
        if len(pair) != 2 or any(p not in grid for p in pair):
            raise ValueError(f"--heatmap expects two grid parameters A,B (grid: {', '.join(grid) or 'none'}), "
                             f"got {args.heatmap!r}")
    else:
        pair = None
    if args.estimator not in sweep.ESTIMATORS:
        raise ValueError(f"--estimator must be one of {', '.join(sweep.ESTIMATORS)}, got {args.estimator!r}")
    cache = False if args.no_cache else (args.cache or True)
    client = None
    if args.scheduler:
        client, _ = sweep.start_client(scheduler=args.scheduler)
    stats = {}
    try:
        frame = sweep.run(specs, grid, client, output=args.output, params=fixed, cache=cache, workers=args.workers,
                          fail_fast=args.fail_fast, progress=not args.quiet, estimator=args.estimator,
                          heatmap=pair, fixed_by_log=per_log, stats=stats)
    except KeyboardInterrupt:
        print(f"gridnav sweep: interrupted; every finished task's row is kept under "
              f"{display_path(args.output)}/rows/: run the same command again to resume", file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    out = display_path(args.output)
    print(f"sweep: {stats['tasks']} tasks: {stats['skipped']} finished before, {stats['run']} run, "
          f"{stats['failed']} failed; log cache: {stats['cache']['hits']} hits, {stats['cache']['misses']} read, "
          f"{stats['cache']['rebuilt']} rebuilt")
    print(f"wrote {out}/results.parquet, results.csv, report.md (rows under {out}/rows/)")
    if "stopped" in stats:
        print(f"gridnav sweep: stopped by {stats['stopped']}", file=sys.stderr)
    if len(frame) and (frame["status"] != "ok").any():
        bad = frame[frame["status"] != "ok"]
        print(f"gridnav sweep: {len(bad)} task(s) failed (see report.md):", file=sys.stderr)
        for _, r in bad.head(10).iterrows():
            print(f"  {r['log']}: {r['error']}", file=sys.stderr)
        return EXIT_SOME_FAILED
    return EXIT_SOME_FAILED if "stopped" in stats else EXIT_OK


def cmd_tune(args) -> int:
    from . import sweep, tune
    from .outputs import display_path
    specs, per_log, grid, fixed = _sweep_inputs(args)
    _sweep_output_outside_inputs(args, specs)
    if grid:
        raise ValueError("tune searches --range NAME=LO:HI; a [grid] belongs to gridnav sweep")
    if args.estimator not in sweep.ESTIMATORS:
        raise ValueError(f"--estimator must be one of {', '.join(sweep.ESTIMATORS)}, got {args.estimator!r}")
    space = tune.parse_space(args.range)
    cache = False if args.no_cache else (args.cache or True)
    client = None
    if args.scheduler:
        client, _ = sweep.start_client(scheduler=args.scheduler)
    try:
        doc = tune.run(specs, space, client, trials=args.trials, folds=args.folds, params=fixed,
                       estimator=args.estimator, output=args.output, cache=cache, workers=args.workers,
                       seed=args.seed, fixed_by_log=per_log)
    finally:
        if client is not None:
            client.close()
    for f in doc["folds"]:
        print(f"fold {f['fold']}: held-out {', '.join(f['held_out'])}: train {f['train_rmse_m']:.4f} m "
              f"(defaults {f['defaults_train_rmse_m']:.4f}), held-out {f['held_out_rmse_m']:.4f} m "
              f"(defaults {f['defaults_held_out_rmse_m']:.4f})")
    print("best: " + ", ".join(f"{k}={v!r}" for k, v in doc["best"].items())
          + f"; mean RMSE {doc['best_rmse_m']:.4f} m (defaults {doc['defaults_rmse_m']:.4f} m)")
    out = display_path(args.output)
    print(f"wrote {out}/best.yaml, best.toml, tune.json, report.md")
    return EXIT_OK


def _ratemap_source_is_log(args) -> bool:
    p = Path(args.source)
    return bool(args.log) or (p.exists() and (p.is_dir() or p.suffix in (".bag", ".csv", ".db3", ".mcap")))


def _trim_to_reference(record, t_lo: float, t_hi: float) -> None:
    """Keep only the samples of `record` (an ActivityRecord) within [t_lo, t_hi] s."""
    keep = (record.t >= t_lo) & (record.t <= t_hi)
    record.t, record.position, record.activity, record.dt = (record.t[keep], record.position[keep],
                                                              record.activity[keep], record.dt[keep])


def cmd_ratemap(args) -> int:
    """Rate maps, autocorrelograms and grid scores of chosen cells along a simulated or logged run.

    With several grid modules (--param modules=M), --module chooses the modules (default all) and
    --cells / --n-cells the cells within each chosen module's sheet; the estimator records them
    (EstimatorConfig.record_cells, module m's cell j as m nx ny + j)."""
    import dataclasses
    import math
    import numpy as np
    from .analysis import parse_cells, parse_modules, replay_run, spread_cells
    from .analysis.cellmaps import analyse_cells, write_cell_maps, write_module_cell_maps
    from .experiment import evaluate
    from .progress import ProgressBar
    from .analysis.ratemap import check_bin_size
    from .outputs import staged_folder
    out = _output_folder(args, _inputs(args, "source"))
    if not (math.isfinite(args.bin_size) and args.bin_size > 0):
        raise ValueError(f"--bin-size must be a finite number of metres > 0, got {args.bin_size!r}")
    config = _estimator_config(args)
    if args.cells is not None and args.n_cells is not None:
        raise ValueError("give either --cells or --n-cells, not both")
    specs = config.module_specs()
    n_modules = max(1, len(specs))
    several = len(specs) > 1
    modules = parse_modules(args.module, n_modules) if args.module is not None else list(range(n_modules))
    size = config.nx * config.ny
    if args.cells is not None:
        cells = parse_cells(args.cells, size)
    else:
        n = 4 if args.n_cells is None else args.n_cells
        if not 1 <= n <= size:
            raise ValueError(f"--n-cells must be in [1, {size}] (the sheet has {config.nx} x {config.ny} cells), "
                             f"got {n}")
        cells = spread_cells(config.nx, config.ny, n)
    if several:  # the estimator records the cells: its modules are re-anchored, no replay reproduces them
        flat = [m * size + int(c) for m in modules for c in cells]
        recorded = [int(c) for c in config.record_cells]
        config = dataclasses.replace(config, record_cells=recorded + [c for c in flat if c not in recorded])
    if _ratemap_source_is_log(args):
        if args.set or args.seed is not None or args.duration is not None:
            raise ValueError("--set, --seed and --duration apply to simulated scenarios, not to logs")
        path = Path(args.source)
        log = _load(args, path, config, _frames(args), _csv_mapping(args))
        from .io.loader import is_bag
        if is_bag(path):
            log.name = path.stem
        source = {"kind": "log", "path": str(path), "name": log.name}
    else:
        from .sim import load_scenario, simulate
        overrides = _parse_sets(args.set, "--set")
        if args.duration is not None:
            overrides["duration_s"] = args.duration
        scenario = load_scenario(args.source, overrides or None)
        log = simulate(scenario, seed=args.seed, progress=ProgressBar(f"simulate {scenario.name}", not args.quiet))
        source = {"kind": "scenario", "scenario": args.source, "name": scenario.name,
                  "seed": scenario.seed if args.seed is None else args.seed, "overrides": overrides}
    run = evaluate(log, config, progress=ProgressBar(f"estimate {log.name}", not args.quiet), n_snapshots=0)
    records = [replay_run(run.result, cells, module=m) for m in modules] if several else [replay_run(run.result, cells)]
    if args.positions == "truth":
        if log.truth is None or len(log.truth) < 2:
            raise ValueError(f"--positions truth needs a reference; {log.name!r} has none (use grid or dead-reckoning)")
        for record in records:
            if record.t[0] < log.truth.t[0] or record.t[-1] > log.truth.t[-1]:
                _trim_to_reference(record, log.truth.t[0], log.truth.t[-1])
    results = []
    for record in records:
        if args.positions == "grid":
            xy = record.position
        elif args.positions == "dead-reckoning":
            xy = np.asarray(run.result.dr_xy, dtype=float)
        else:
            xy = np.column_stack([np.interp(record.t, log.truth.t, log.truth.xy[:, 0]),
                                  np.interp(record.t, log.truth.t, log.truth.xy[:, 1])])
        if len(xy):  # the grid of bins is bounded before it is built (rate_map checks it too)
            span = np.ptp(np.asarray(xy, dtype=float), axis=0)
            check_bin_size(args.bin_size, float(span[0]), float(span[1]), name="--bin-size")
        results.append(analyse_cells(xy, record, bin_size=args.bin_size, smoothing=args.smoothing,
                                     min_occupancy=args.min_occupancy))
    record, result = records[0], results[0]
    cfg = run.result.config
    own_positions = args.positions == "grid"
    info = {"source": source, "positions": args.positions,
            "duration_s": float(record.t[-1] - record.t[0]) if len(record.t) else 0.0,
            "estimator": cfg.to_dict(),
            "parameters": {"cells_chosen": "--cells" if args.cells is not None else "spread_cells"}}
    if several:
        info["modules"] = [{"module": r.module, "spacing_m": r.input_spacing_m, "beta_rad": r.beta,
                            "orientation_rad": r.field_orientation_rad,
                            "orientation_deg": math.degrees(r.field_orientation_rad), "first_flat_cell": r.flat_offset}
                           for r in records]
        info["parameters"]["modules_chosen"] = "--module" if args.module is not None else "all"
        info["network_fields"] = {"note": "module m's fields form a hexagonal lattice of spacing 1/alpha_m = "
                                          "module_ratio^m / alpha metres (or the m-th spacing of modules=[...]) "
                                          "oriented at -beta_m (mod 60 deg), beta_m = beta + m "
                                          "module_orientation_step"}
    else:
        alpha, beta = cfg.first_module_gain()
        info["network_fields"] = {"spacing_m_in_input_frame": 1.0 / alpha,
                                  "spacing_m_in_grid_estimate_frame": record.gamma,
                                  "orientation_rad": (-beta) % (math.pi / 3),
                                  "note": "fields form a hexagonal lattice oriented at -beta (mod 60 deg)"}
    title = (f"{log.name}: {args.positions} positions, bins {result.maps.bin_size:g} m, "
             f"smoothing {result.maps.smoothing:g} m")
    predicted = own_positions and not args.no_predicted
    with staged_folder(out, _inputs(args, "source")) as stage:  # swapped in as a whole when written
        if several:
            doc, files = write_module_cell_maps(stage, list(zip(results, records)), nx=cfg.nx, title=title,
                                                info=info, predicted=predicted, own_positions=own_positions)
        else:
            doc, files = write_cell_maps(stage, result, record, nx=cfg.nx, title=title, info=info,
                                         predicted=predicted, own_positions=own_positions)

    def f(v, width, digits):
        return f"{'n/a':>{width}}" if v is None else f"{v:{width}.{digits}f}"
    module_head = f"{'module':>6} {'expected [m]':>12} " if several else ""
    print(f"{module_head}{'cell':>6} {'ix':>4} {'iy':>4} {'gridness':>9} {'spacing [m]':>12} "
          f"{'orientation [deg]':>18} {'peaks':>6}")
    for entry in doc["cells"]:
        module_cols = f"{entry['module']:>6} {entry['expected_spacing_m']:>12.3f} " if several else ""
        print(f"{module_cols}{entry['cell']:>6} {entry['ix']:>4} {entry['iy']:>4} {f(entry['gridness'], 9, 3)} "
              f"{f(entry['spacing_m'], 12, 3)} {f(entry['orientation_deg'], 18, 1)} {entry['n_peaks']:>6}")
    print(f"\ncoverage {doc['coverage']:.2f} of the bins in the extent; wrote {len(files)} files under {out}")
    return 0


def _rate(n: int, span: Optional[float]) -> str:
    return f"{(n - 1) / span:.1f}" if span and n > 1 else "-"


def _print_rows(header: List[str], rows: List[List[str]], right=()) -> None:
    """A plain text table, columns as wide as their widest cell; ``right``: right-aligned columns."""
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    for row in [header] + rows:
        print("  ".join(str(c).rjust(w) if i in right else str(c).ljust(w)
                        for i, (c, w) in enumerate(zip(row, widths))).rstrip())


def _print_notes(notes: List[str], title: str = "notes") -> None:
    from .outputs import display_path
    if notes:
        print(f"\n{title}:")
        for note in notes:
            print(f"  - {display_path(str(note))}")


def _info_csv(args, path: Path) -> int:
    import shlex

    import numpy as np
    from .io import load_log
    from .io.csvlog import matching_presets
    from .outputs import display_path
    mapping, why = args.csv_mapping, ""
    if mapping is None:  # the default mapping, or the preset whose columns this file has
        presets = matching_presets(path)
        if presets and "default" not in presets:
            mapping = presets[0]
            why = (" (its columns match this file; the default mapping's do not"
                   + (f"; also matching: {', '.join(presets[1:])}" if presets[1:] else "") + ")")
    log = load_log(path, **({"mapping": mapping} if mapping else {}))
    rep = log.report
    if args.json:
        print(json.dumps(rep, indent=2, default=str))
    else:
        print(display_path(f"{path}: CSV log {log.name}, read with mapping {rep.get('mapping', mapping)}{why}"))
        print(f"frames: {rep.get('frames', '')}")
        rows = []
        for role, key, samples in (("DVL", "dvl_file", log.dvl), ("heading", "heading_file", log.imu),
                                   ("depth", "depth_file", log.depth), ("fixes", "fixes_file", log.fixes),
                                   ("reference", "reference_file", log.truth)):
            if samples is None or not rep.get(key):
                continue
            t = np.asarray(samples.t, dtype=float)
            span = float(t[-1] - t[0]) if len(t) else None
            rows.append([role, Path(rep[key]).name, str(len(t)), f"{t[0]:.3f}" if len(t) else "-",
                         f"{span:.1f}" if span is not None else "-", _rate(len(t), span)])
        print()
        _print_rows(["role", "file", "rows", "first t (s)", "span (s)", "rate (Hz)"], rows, right=(2, 3, 4, 5))
        _print_notes(rep.get("notes", []))
    for warning in rep.get("warnings", []):
        _warn("info", f"{path}: {warning}")
    option = f" --csv-mapping {shlex.quote(mapping)}" if mapping else ""
    print(display_path(f"\nsuggested: gridnav replay {shlex.quote(str(path))}{option} "
                       f"-o {shlex.quote('out/' + log.name)}"))
    return 0


def cmd_info(args) -> int:
    from .io import bag_info
    from .io.loader import is_bag
    from .outputs import display_path
    path = Path(args.log)
    if not is_bag(path):  # ROS 1 and ROS 2 bags get the bag listing
        return _info_csv(args, path)
    if args.csv_mapping:
        raise ValueError("--csv-mapping applies to CSV logs; this is a bag")
    info = bag_info(path)
    if args.json:
        print(json.dumps({k: v for k, v in info.items() if k != "suggested_command"}, indent=2, default=str))
    else:
        kind = "ROS 1 bag" if info["format"] == "rosbag1" else f"ROS 2 bag ({info.get('storage')})"
        start = f", from t = {info['start_s']:.3f} s" if info.get("start_s") is not None else ""
        print(display_path(f"{path}: {kind}, {info['duration_s']:.1f} s{start}, {info['message_count']} messages"))
        rows = [[topic, t["type"], str(t["count"]), _rate(t["count"], info["duration_s"]), t["role"] or ""]
                for topic, t in info["topics"].items()]
        print()
        _print_rows(["topic", "type", "count", "rate (Hz)", "role"], rows, right=(2, 3))
        if info.get("datum"):
            lat, lon, alt = info["datum"]
            print(f"\ndatum (first valid NavSatFix): lat {lat!r} deg, lon {lon!r} deg, alt {alt!r} m")
        _print_notes(info["notes"])
        _print_notes(info["problems"], "problems")
    if info.get("suggested_command"):
        print("\nsuggested:", display_path(info["suggested_command"]))
    return 0


def cmd_compare(args) -> int:
    from .compare import compare_runs
    from .outputs import display_path
    inputs = _inputs(args, "runs")
    out = _output_folder(args, inputs) if args.output is not None else None
    result = compare_runs(args.runs, out, estimator=args.estimator, inputs=inputs)
    print(result["markdown"])
    if out is not None:
        print(f"\nwrote {display_path(out)}/compare.md, compare.json, trajectories.png")
    return 0


def _default_text(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_default_text(v) for v in value) + "]"
    return str(value)


def parameter_table() -> List[dict]:
    """Every estimator parameter: name, default (EstimatorConfig), unit and meaning
    (config_types.FIELD_DOCS), accepted values (config_types.FIELD_TYPES: the C++ core's ranges)."""
    from dataclasses import fields
    from .config_types import FIELD_DOCS, FIELD_TYPES
    from .pipeline import EstimatorConfig
    defaults = EstimatorConfig().to_dict()
    rows = []
    for f in fields(EstimatorConfig):
        kind, accepted = FIELD_TYPES[f.name]
        meaning, unit = FIELD_DOCS.get(f.name, ("", ""))  # tests/test_user_cli.py: every field has one
        rows.append({"name": f.name, "default": defaults[f.name], "unit": unit, "meaning": meaning,
                     "accepted": ("one of " + ", ".join(accepted)) if kind == "choice" else accepted})
    return rows


def cmd_params(args) -> int:
    rows = parameter_table()
    if args.name:
        from .config_types import FIELD_DOCS, unknown_names_message
        names = [r["name"] for r in rows]
        unknown = [n for n in args.name if n not in names]
        if unknown:
            raise ValueError(unknown_names_message(unknown, names, "estimator parameter",
                                                   {k: v[0] for k, v in FIELD_DOCS.items()}))
        rows = [r for r in rows if r["name"] in args.name]
    if args.json:
        print(json.dumps(rows, indent=2, default=list))
        return 0
    for r in rows:
        unit = f" [{r['unit']}]" if r["unit"] else ""
        print(f"{r['name']} = {_default_text(r['default'])}{unit}")
        print(f"    {r['meaning']}")
        print(f"    accepted: {r['accepted']}")
    if not args.name:
        print(f"\n{len(rows)} parameters; set them with --param NAME=VALUE or --params-file FILE.toml "
              "([estimator] table), in the node under ~estimator/ (ros1_node/config/gridnav.yaml)")
    return 0


def cmd_scenarios(args) -> int:
    from .sim import builtin_scenarios, load_scenario
    for name in builtin_scenarios():
        sc = load_scenario(name)
        print(f"{name:18s} {getattr(sc, 'description', '')}")
    return 0


DVL_TOPIC_HELP = ("DVL topic: TwistWithCovarianceStamped, TwistStamped, Odometry or the A50's DVL (default: "
                  "/dvl/twist or /dvl/data if present, else the only DVL-type topic; gridnav info lists them)")
IMU_TOPIC_HELP = ("IMU topic, sensor_msgs/Imu with orientation (default: /imu/data if present, else the only "
                  "Imu topic)")
IMU_MOUNTING_HELP = 'IMU mounting rotation R_body_imu, as --dvl-mounting (e.g. "0,0,90deg")'

TUM_HELP = ("also write each estimator's trajectory (grid.tum, ekf.tum, dead_reckoning.tum, fusion.tum where "
            "the fusion took fixes, smoothed.tum with --smooth) and the reference (reference.tum: the truth, "
            "or else the fixes withheld by --fix-period) in TUM format, for evo_ape / evo_rpe")
SMOOTH_HELP = ("also run the offline fixed-interval RTS smoother over the grid-Kalman fusion (needs fixes): the "
               "'smoothed' estimator in metrics.json, smoothed_x, smoothed_y in trajectory.csv, the figures; "
               "withheld fixes never reach it")


def evaluation_options(p) -> None:
    """--fix-period, --holdout-topic, --holdout-every: which fixes are fed and which withheld."""
    p.add_argument("--fix-period", action="append", default=None, metavar="[SOURCE=]S",
                   help="feed at most one fix per S seconds of each source (the first in each of its windows) and "
                        "withhold the rest; SOURCE=S (repeatable) gives one source (a fix topic; simulated: usbl, "
                        "gps) its own period, the plain S stays that of the others; without a truth the withheld "
                        "fixes are the metrics' reference")
    p.add_argument("--holdout-topic", action="append", default=None, metavar="SOURCE",
                   help="feed none of this source's fixes (repeatable): all of them are the reference, the other "
                        "sources are fed")
    p.add_argument("--holdout-every", type=int, default=None, metavar="N",
                   help="withhold every Nth fix of each source (N >= 2) as the reference, feed the others")


def frame_options(p) -> None:
    """--dvl-frames and --imu-frames: per-sensor conventions over --world/--body."""
    p.add_argument("--dvl-frames", default=None, metavar="BODY",
                   help="the DVL's own axes, frd or flu (a Water Linked A50: frd); default --body")
    p.add_argument("--imu-frames", default=None, metavar="WORLD/BODY",
                   help="the IMU's conventions, e.g. ned/frd (ArduSub's raw IMU) or enu/flu (REP-103, the "
                        "autopilot bridge); default --world/--body")


def reader_options(p) -> None:
    """replay's reader options (shared by sweep and tune) and --fail-fast."""
    log_options(p)
    p.add_argument("--fail-fast", action="store_true",
                   help="stop at the first log that fails (default: go on with the others and list the failures)")


def log_options(p) -> None:
    """How a log is read: topics, frames, mountings, CSV mapping (replay, sweep, tune, ratemap)."""
    p.add_argument("--dvl-topic", default=None, help=DVL_TOPIC_HELP)
    p.add_argument("--imu-topic", default=None, help=IMU_TOPIC_HELP)
    p.add_argument("--truth-topic", default=None, help='reference topic ("" for none)')
    p.add_argument("--dvl-frame-id", default=None, metavar="ID",
                   help="bags: read only the DVL messages with this header.frame_id (two DVLs on one topic)")
    p.add_argument("--imu-frame-id", default=None, metavar="ID",
                   help="bags: read only the IMU messages with this header.frame_id (two IMUs on one topic)")
    p.add_argument("--world", choices=["enu", "ned"], default=None,
                   help="world frame of IMU orientations (bags: default enu; CSV: overrides the mapping)")
    p.add_argument("--body", choices=["flu", "frd"], default=None,
                   help="axis convention of the sensors (bags: default flu; CSV: overrides the mapping)")
    frame_options(p)
    p.add_argument("--dvl-mounting", default=None, help='DVL mounting rotation, e.g. "0,0,180deg" or "quat:0,0,1,0"')
    p.add_argument("--imu-mounting", default=None, help=IMU_MOUNTING_HELP)
    p.add_argument("--receive-time", action="store_true", help="use bag receive time instead of header stamps")
    p.add_argument("--csv-mapping", default=None, help="CSV column mapping preset or TOML file")
    p.add_argument("--run", default=None, help="run name in a folder of CSV runs (<run>_dvl.csv ...)")
    g = p.add_argument_group("absolute fixes and depth (bags; CSV logs: the mapping's [fixes] and [depth])")
    g.add_argument("--fix-topic", action="append", default=None, metavar="TOPIC",
                   help="position-fix topic (repeatable): sensor_msgs/NavSatFix, geometry_msgs/"
                        "PoseWithCovarianceStamped, PoseStamped, PointStamped or nav_msgs/Odometry, in the "
                        "--world frame; each fix's source is its topic")
    g.add_argument("--fix-std", type=float, default=None, metavar="M",
                   help="std (m, per axis) of fixes without a usable covariance (PoseStamped, PointStamped, "
                        "NavSatFix of unknown covariance); default 2")
    g.add_argument("--datum", default=None, metavar="LAT,LON[,ALT]",
                   help="origin (deg, deg, m) of the local ENU frame for NavSatFix fixes; default the first "
                        "fix (give the world frame's origin when NavSatFix and pose fixes are mixed)")
    g.add_argument("--depth-topic", default=None, metavar="TOPIC",
                   help="depth topic: sensor_msgs/FluidPressure (absolute Pa), std_msgs/Float64 (m, positive "
                        "down) or the z of a pose (depth = -z up)")
    g.add_argument("--water-density", type=float, default=None, metavar="KG_M3",
                   help="water density for FluidPressure depth, kg/m^3 (default 1025, sea water; fresh 997)")
    g.add_argument("--atmospheric-pressure", type=float, default=None, metavar="PA",
                   help="surface pressure for FluidPressure depth, Pa (default 101325; 0 for gauge pressure)")
    evaluation_options(g)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gridnav", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    def estimator_options(p):
        p.add_argument("--param", action="append", metavar="KEY=VALUE",
                       help="estimator parameter (gridnav.pipeline.EstimatorConfig; `gridnav params` lists every one "
                            "with its meaning, unit, default and range), e.g. sigma=0.2, alpha=0.5; "
                            "fix_rejection_threshold (default 3.717) is the fixes' Mahalanobis gate in standard "
                            "deviations: 3.717 = chi-square, 2 dof, 99.9 %%")
        p.add_argument("--no-ekf", action="store_true", help="run grid cells and dead reckoning only")
        p.add_argument("--process-noise-covariance", metavar="D1,..,D6",
                       help="EKF process noise diagonal (x, y, yaw, vx, vy, vyaw), per second")
        p.add_argument("--initial-estimate-covariance", metavar="D1,..,D6", help="EKF initial covariance diagonal")
        p.add_argument("--heading-offset", type=float, default=None, metavar="DEG",
                       help="known heading offset in degrees, added to every AHRS yaw for every estimator "
                            "(EstimatorConfig.heading_offset, in rad; e.g. magnetic declination)")
        p.add_argument("--params-file", default=None, metavar="FILE.toml",
                       help="estimator parameters from the [estimator] table of a TOML file (gridnav tune's "
                            "best.toml); --param and the options above override them")
        p.add_argument("-q", "--quiet", action="store_true", help="no progress bars")

    p = sub.add_parser("demo", help="both paper experiments in simulation: plots, metrics, report")
    p.add_argument("-o", "--output", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--seed", type=int, default=1, help="seed of the simulations (default 1)")
    p.add_argument("--animate", action="store_true", help="also write a GIF of the network activity per scenario")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("simulate", help="simulate one scenario (built-in name or TOML file) and run the estimators")
    p.add_argument("scenario", help="built-in scenario name (gridnav scenarios lists them) or a scenario TOML file")
    p.add_argument("-o", "--output", required=True,
                   help="output folder: metrics.json, report.md, trajectory.csv, summary.json and figures")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the simulated sensor noise (default: the scenario's seed)")
    p.add_argument("--duration", type=_duration, default=None, help="seconds of simulated time")
    p.add_argument("--dvl-noise", type=float, default=None, help="DVL white noise std, m/s")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="scenario override, e.g. dvl.rate_hz=5")
    p.add_argument("--bag", default=None,
                   help="also write the run as a ROS 1 bag (stamps from 1000 s: ROS time 0 means unset)")
    p.add_argument("--bag-dvl-frames", default=None, metavar="BODY",
                   help="axes of the bag's DVL messages (/dvl/data A50 and /dvl/twist): flu (default) or frd "
                        "(as a Water Linked A50 publishes)")
    p.add_argument("--bag-imu-frames", default=None, metavar="WORLD/BODY",
                   help="conventions of the bag's /imu/data: enu/flu (default, REP-103) or ned/frd (ArduSub's "
                        "raw IMU); fixes, truth and odometry stay ENU")
    p.add_argument("--animate", action="store_true", help="also write a GIF of the network activity")
    evaluation_options(p)
    p.add_argument("--tum", action="store_true", help=TUM_HELP)
    p.add_argument("--smooth", action="store_true", help=SMOOTH_HELP)
    estimator_options(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("replay",
                       help="replay ROS 1 / ROS 2 bags or CSV logs through grid cells, EKF and dead reckoning")
    p.add_argument("logs", nargs="+", help="bag files, ROS 2 bags (folders, .db3 or .mcap files), folders of "
                                          "bags, CSV logs or run folders")
    p.add_argument("-o", "--output", required=True,
                   help="output folder: metrics.json, runs.json, report.md; with several logs one sub-folder "
                        "per run (trajectory.csv, summary.json, figures)")
    reader_options(p)
    p.add_argument("--strict", action="store_true",
                   help="exit with status 3 when a log was read with warnings (a clock jump worked around, "
                        "a unit that looks wrong ...), even though results were written")
    p.add_argument("--cache", default=None, metavar="DIR",
                   help="columnar log cache (gridnav.logcache): read each log once into Parquet tables under DIR "
                        "and reuse them while the log, the reader options and the reader are unchanged")
    p.add_argument("--tum", action="store_true", help=TUM_HELP)
    p.add_argument("--smooth", action="store_true", help=SMOOTH_HELP)
    estimator_options(p)
    p.set_defaults(func=cmd_replay)

    def sweep_options(p):
        p.add_argument("logs", nargs="*", help="logs, as for replay (bags, ROS 2 bags, folders, CSV logs, run files)")
        p.add_argument("-o", "--output", required=True,
                       help="sweep folder: rows/, results.parquet, results.csv, report.md (re-run to resume)")
        p.add_argument("--config", default=None, metavar="SWEEP.toml",
                       help="sweep file: [grid], [params], [[logs]] groups with reader options, [[scenarios]]")
        p.add_argument("--scenario", action="append", default=None, metavar="NAME",
                       help="simulated runs of this scenario (built-in name or TOML file; repeatable)")
        p.add_argument("--seeds", default=None, help="seeds of the simulated runs, e.g. 1-20 or 1,3,5 (default 1)")
        p.add_argument("--set", action="append", metavar="KEY=VALUE", help="scenario override, e.g. duration_s=60")
        p.add_argument("--duration", type=_duration, default=None, help="scenario duration, s")
        p.add_argument("--workers", type=int, default=None,
                       help="worker processes of the local Dask cluster (default: one per core)")
        p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help="use this running Dask scheduler (dask scheduler / dask worker) instead of a local cluster")
        p.add_argument("--cache", default=None, metavar="DIR",
                       help="columnar log cache folder (default OUTPUT/cache; workers must see it)")
        p.add_argument("--no-cache", action="store_true", help="read every log for every task")
        p.add_argument("--estimator", default="grid", help="estimator whose RMSE ranks the parameters: grid, ekf, "
                                                            "dead_reckoning or fusion (default grid)")
        reader_options(p)
        estimator_options(p)

    p = sub.add_parser("sweep", help="run the estimators over many logs times a parameter grid, on Dask")
    sweep_options(p)
    p.add_argument("--grid", action="append", default=None, metavar="KEY=V1,V2,..",
                   help="parameter values to sweep (repeatable; the grid is their product)")
    p.add_argument("--heatmap", default=None, metavar="A,B", help="the two grid parameters of heatmap.png")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("tune", help="tune estimator parameters over many logs (Optuna on Dask, k-fold "
                                    "cross-validation); writes a node YAML and a replay TOML")
    sweep_options(p)
    p.add_argument("--range", action="append", default=None, metavar="NAME=LO:HI[:log]|NAME=A,B",
                   help="a parameter to tune and its range or choices (repeatable)")
    p.add_argument("--trials", type=int, default=20, help="trials per study (default 20; the first: the defaults)")
    p.add_argument("--folds", type=int, default=3,
                   help="k of the k-fold cross-validation over the logs (default 3; 1: none)")
    p.add_argument("--seed", type=int, default=0, help="seed of the fold split and the sampler (default 0)")
    p.set_defaults(func=cmd_tune)

    p = sub.add_parser("ratemap", help="rate maps, autocorrelograms and gridness of grid cells along a run",
                       description="Rate maps (occupancy-normalized, Gaussian-smoothed), spatial autocorrelograms and "
                                   "grid scores (gridness, spacing, orientation; gridnav.analysis) of chosen cells "
                                   "along a simulated scenario or a replayed log. Writes cell_<j>.png per cell, "
                                   "ratemaps.png (up to 6 cells) and scores.json; with several grid modules "
                                   "(--param modules=M) module<m>_cell_<j>.png, ratemaps.png (up to 6 cells in all) "
                                   "or ratemaps_module<m>.png per module, and scores.json with each cell's module "
                                   "and its expected spacing and orientation.")
    p.add_argument("source", help="scenario (built-in name or TOML file; simulated) or log (.bag, .csv, a run folder)")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--log", action="store_true", help="read SOURCE as a log even if it is a .toml run file")
    p.add_argument("--seed", type=int, default=None, help="scenario seed")
    p.add_argument("--duration", type=_duration, default=None, help="scenario duration, s")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="scenario override, e.g. path.lanes=30")
    p.add_argument("--cells", default=None, metavar="J1,J2,..",
                   help="flat cell indices iy*nx+ix within a module's sheet, e.g. 0,17,230 (with several modules: "
                        "these cells of every module chosen by --module)")
    p.add_argument("--n-cells", type=int, default=None,
                   help="this many cells spread over the sheet (default 4; with several modules, from each)")
    p.add_argument("--module", default=None, metavar="M1,M2,..",
                   help="with several grid modules (--param modules=M): the modules whose cells --cells / "
                        "--n-cells name, indices in [0, M) (default: every module); files module<m>_cell_<j>.png")
    p.add_argument("--bin-size", type=float, default=0.05, help="square bin side, m (default 0.05)")
    p.add_argument("--smoothing", type=float, default=0.05, help="Gaussian smoothing std, m (default 0.05; 0: none)")
    p.add_argument("--min-occupancy", type=float, default=0.0,
                   help="s; bins with no more time than this are unvisited (NaN; default 0)")
    p.add_argument("--positions", choices=["grid", "truth", "dead-reckoning"], default="grid",
                   help="trajectory the maps are drawn over: the grid-cell estimate (default), the reference, "
                        "or dead reckoning")
    p.add_argument("--no-predicted", action="store_true", help="do not mark the predicted field centres")
    log_options(p)
    estimator_options(p)
    p.set_defaults(func=cmd_ratemap)

    p = sub.add_parser("info", help="list a log's topics and types and suggest a command line")
    p.add_argument("log", help="a ROS 1 / ROS 2 bag, a CSV log (its DVL file) or a run folder")
    p.add_argument("--csv-mapping", default=None,
                   help="CSV column mapping preset or TOML file (default: the preset whose columns match)")
    p.add_argument("--json", action="store_true", help="print what was found as JSON instead of a table")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("compare", help="runs side by side: metrics, parameter differences, one trajectory overlay",
                       description="Compare runs written by gridnav replay or simulate: each RUN_DIR is an -o folder "
                                   "(a multi-log replay folder stands for all its runs) or one run's sub-folder. "
                                   "Prints the metrics side by side (metrics.json) and the estimator parameters "
                                   "that differ (summary.json's config); with -o also writes compare.md, "
                                   "compare.json and trajectories.png (one estimator's trajectories overlaid, "
                                   "from trajectory.csv).")
    p.add_argument("runs", nargs="+", metavar="RUN_DIR", help="output folders of gridnav replay / simulate")
    p.add_argument("-o", "--output", default=None,
                   help="also write compare.md, compare.json and trajectories.png into this folder")
    p.add_argument("--estimator", default="grid", choices=["grid", "ekf", "dead_reckoning", "fusion"],
                   help="whose trajectories the figure overlays (default grid)")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("params", help="every estimator parameter: meaning, unit, default and accepted range")
    p.add_argument("name", nargs="*", help="only these parameters (default: all)")
    p.add_argument("--json", action="store_true", help="print a JSON list (name, default, unit, meaning, accepted)")
    p.set_defaults(func=cmd_params)

    p = sub.add_parser("scenarios", help="list built-in scenarios")
    p.set_defaults(func=cmd_scenarios)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError, OverflowError, RuntimeError) as err:
        from .outputs import display_path
        print(f"gridnav {args.command}: error: {display_path(str(err))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"gridnav {args.command}: interrupted; outputs not finished were not written "
              "(a previous output is left as it was)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
