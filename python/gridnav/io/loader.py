"""``load_log(path, **options)``: one entry point for bags, CSV files, run files and directories.

Dispatch on ``path``:

- ``*.bag``, and ROS 2 bags (a folder with ``metadata.yaml`` or ``.db3`` / ``.mcap`` storage,
  or a ``.db3`` / ``.mcap`` file; :func:`is_bag`): :func:`gridnav.io.bag.read_bag` (options:
  dvl_topic, imu_topic, truth_topic, frames, use_receive_time, progress, dvl_default_std,
  dvl_gap_threshold, imu_gap_threshold, name, fix_topics, depth_topic, fix_std, datum,
  water_density, atmospheric_pressure, dvl_frame_id, imu_frame_id).
- ``*.csv``: a DVL or a heading CSV; its partner is found by the mapping's suffixes:
  ``<run>_dvl.csv`` <-> ``<run>_ahrs.csv`` (and ``<run>_reference.csv``, ``<run>_fixes.csv``,
  ``<run>_depth.csv`` where present), with the default suffixes. Options: mapping (preset
  name, TOML path or CsvMapping; default "default"), reference, fixes, depth (CSV paths in
  place of the files found by suffix), name, dvl_gap_threshold, imu_gap_threshold.
- a directory: the run whose DVL file is ``<run>_dvl.csv``; option ``run`` picks one when the
  directory holds several (the error lists them).
- ``*.toml``: a run file::

      mapping = "robosub_pool"            # preset name or TOML path (relative to this file)
      name = "night1"                     # optional
      dvl_csv = "night1_dvl.csv"          # paths relative to this file
      heading_csv = "night1_ahrs.csv"
      reference_csv = ""                  # optional
      fixes_csv = ""                      # optional
      depth_csv = ""                      # optional
      [frames]                            # optional overrides, preset layout
      world = "enu"

  A TOML without ``dvl_csv`` is a mapping, not a run: pass it as ``mapping=``.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Optional

from .bag import read_bag
from ..tomlfile import read_toml
from .csvlog import CsvMapping, load_mapping, mapping_overrides, read_csv_log
from .errors import LogReadError
from .rosbag2 import is_rosbag2

_CSV_OPTIONS = {"mapping", "reference", "fixes", "depth", "name", "run", "dvl_gap_threshold",
                "imu_gap_threshold"}


def _check_options(options: dict, accepted: set, kind: str) -> None:
    unknown = sorted(set(options) - accepted)
    if unknown:
        raise TypeError(f"load_log: option(s) {', '.join(unknown)} do not apply to {kind}; "
                        f"accepted: {', '.join(sorted(accepted))}")


def _csv_pair(dvl: Path, mapping: CsvMapping, reference: Optional[str], name, gaps: dict,
              fixes: Optional[str] = None, depth: Optional[str] = None):
    run = dvl.name[:-len(mapping.dvl_suffix)]
    heading = dvl.with_name(run + mapping.heading_suffix)
    if not heading.exists():
        raise LogReadError(f"{dvl}: no matching heading file {heading.name} beside it (mapping "
                           f"{mapping.name!r} pairs <run>{mapping.dvl_suffix} with "
                           f"<run>{mapping.heading_suffix})")

    def beside(given, suffix):
        if given is not None:
            return given
        candidate = dvl.with_name(run + suffix)
        return str(candidate) if candidate.is_file() else None

    return read_csv_log(dvl, heading, mapping, reference_csv=beside(reference, mapping.reference_suffix),
                        name=name or run, fixes_csv=beside(fixes, mapping.fixes_suffix),
                        depth_csv=beside(depth, mapping.depth_suffix), **gaps)


def is_bag(path) -> bool:
    """True for a path read as a bag: ``*.bag`` (a ROS 1 bag, or a folder so named, which the
    reader explains) or an existing ROS 2 bag (folder or storage file)."""
    path = Path(path)
    return path.suffix == ".bag" or is_rosbag2(path)


def load_log(path, **options):
    """Read a log from a bag, a CSV file, a run directory or a run TOML file (see module doc)."""
    path = Path(path)
    if not path.exists():
        raise LogReadError(f"{path}: no such file or directory")
    if is_bag(path):  # a folder named *.bag that is no ROS 2 bag gets read_bag's message
        return read_bag(path, **options)

    if path.is_file() and path.suffix == ".toml":
        _check_options(options, {"name", "dvl_gap_threshold", "imu_gap_threshold"}, "run files")
        return _load_run_file(path, **options)

    _check_options(options, _CSV_OPTIONS, "CSV logs")
    mapping = load_mapping(options.get("mapping"))
    gaps = {k: options[k] for k in ("dvl_gap_threshold", "imu_gap_threshold") if k in options}
    name = options.get("name")
    reference = options.get("reference")
    extra = {k: options.get(k) for k in ("fixes", "depth")}

    if path.is_dir():
        runs = sorted(p.name[:-len(mapping.dvl_suffix)] for p in path.iterdir()
                      if p.is_file() and p.name.endswith(mapping.dvl_suffix))
        run = options.get("run")
        if run is None:
            if len(runs) != 1:
                raise LogReadError(
                    f"{path}: {'no' if not runs else 'several'} runs (files "
                    f"<run>{mapping.dvl_suffix}){': ' + ', '.join(runs) if runs else ''}; "
                    "pick one with run=...")
            run = runs[0]
        elif run not in runs:
            raise LogReadError(f"{path}: no run {run!r}; runs: {', '.join(runs) or 'none'}")
        return _csv_pair(path / (run + mapping.dvl_suffix), mapping, reference, name, gaps, **extra)

    if path.suffix == ".csv":
        if path.name.endswith(mapping.dvl_suffix):
            return _csv_pair(path, mapping, reference, name, gaps, **extra)
        if path.name.endswith(mapping.heading_suffix):
            run = path.name[:-len(mapping.heading_suffix)]
            return _csv_pair(path.with_name(run + mapping.dvl_suffix), mapping, reference, name,
                             gaps, **extra)
        raise LogReadError(f"{path}: a CSV log file must end in {mapping.dvl_suffix} or "
                           f"{mapping.heading_suffix} (mapping {mapping.name!r}) so its partner "
                           "can be found; or call read_csv_log(dvl_csv, heading_csv, mapping)")
    raise LogReadError(f"{path}: unsupported log type; expected a .bag, a ROS 2 bag (folder, .db3 "
                       "or .mcap), a .csv, a run .toml or a directory of CSV runs")


def _load_run_file(path: Path, name=None, **gaps):
    data = read_toml(path)
    if "dvl_csv" not in data:
        raise LogReadError(f"{path}: a run file needs dvl_csv and heading_csv; a TOML without "
                           "them is a mapping: pass it as mapping= with the CSV path")
    base = path.parent

    def rel(value):
        p = Path(value)
        return p if p.is_absolute() else base / p

    mapping_ref = data.get("mapping", "default")
    mapping_path = rel(mapping_ref)
    mapping = load_mapping(mapping_path if str(mapping_ref).endswith(".toml") else mapping_ref)
    overrides = mapping_overrides(data, str(path),
                                  ignore=("mapping", "name", "dvl_csv", "heading_csv",
                                          "reference_csv", "fixes_csv", "depth_csv"))
    if overrides:
        try:
            mapping = dataclasses.replace(mapping, **overrides)
        except (TypeError, ValueError) as err:
            raise ValueError(f"{path}: {err}") from err
    if "heading_csv" not in data:
        raise LogReadError(f"{path}: heading_csv is missing")
    reference = data.get("reference_csv") or None
    fixes = data.get("fixes_csv") or None
    depth = data.get("depth_csv") or None
    return read_csv_log(rel(data["dvl_csv"]), rel(data["heading_csv"]), mapping,
                        reference_csv=rel(reference) if reference else None,
                        name=name or data.get("name") or path.stem, fixes_csv=rel(fixes) if fixes else None,
                        depth_csv=rel(depth) if depth else None, **gaps)
