"""A columnar cache of decoded logs: every log is read once into Parquet tables (pyarrow).

An entry is a folder ``<cache>/<key>/`` holding one table per stream of the
:class:`~gridnav.data.SensorLog` (``dvl.parquet``, ``imu.parquet`` and, where the log has them,
``fixes.parquet``, ``depth.parquet``, ``truth.parquet``), ``report.json`` (the reader report and
the log name) and ``manifest.json`` (the schema version, the key's parts and the SHA-256 of every
file).  The key is a hash of

- for a log file or folder: the content of every file the reader may read (the file itself; for
  CSV runs and run files every file of the folder whose name starts with the run name, or the
  whole folder; a ROS 2 bag folder: all its files; a mapping TOML given by path), the reader
  options and the reader version (a hash of the source of ``gridnav.io``, ``gridnav.data`` and
  ``gridnav.tomlfile`` with the gridnav version), so an edited log or reader never hits an old
  entry;
- for a simulated run: the scenario as loaded (its overrides applied), the seed and the
  simulator version (the source of ``gridnav.sim`` and ``gridnav.data``).

Entries are written into a temporary sibling folder and renamed into place (atomic); an entry
whose manifest, checksums or schema do not match is deleted and rebuilt, never trusted.
Floats round-trip exactly (Parquet float64), so a cached log gives bit-identical estimates.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from dataclasses import asdict, is_dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable, Optional, Tuple

import numpy as np

from .data import DepthSamples, DvlSamples, ImuSamples, PositionFixes, SensorLog, Trajectory

__all__ = ["SCHEMA_VERSION", "CacheStats", "LogCache", "file_content_hash", "reader_version",
           "simulator_version"]

#: Bumped whenever the layout of an entry changes.
SCHEMA_VERSION = 1

_PACKAGE = Path(__file__).resolve().parent


def _sources_hash(patterns) -> str:
    from . import __version__
    h = hashlib.sha256(__version__.encode())
    for pattern in patterns:
        for path in sorted(_PACKAGE.glob(pattern)):
            h.update(path.relative_to(_PACKAGE).as_posix().encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


@lru_cache(maxsize=None)
def reader_version() -> str:
    """A hash of the readers' source (gridnav.io, gridnav.data, gridnav.tomlfile) and the version."""
    return _sources_hash(["io/*.py", "data.py", "tomlfile.py", "presets/*.toml"])


@lru_cache(maxsize=None)
def simulator_version() -> str:
    """A hash of the simulator's source (gridnav.sim, gridnav.data) and the gridnav version."""
    return _sources_hash(["sim/*.py", "data.py"])


def _hash_file(path: Path, h) -> None:
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)


def _log_files(path: Path) -> list:
    """Every file the reader may read for the log at ``path`` (a conservative superset)."""
    if path.is_dir():
        return sorted(p for p in path.rglob("*") if p.is_file())
    if path.suffix in (".csv", ".toml"):  # its partners are found by suffix, or named by the run file
        return sorted(p for p in path.parent.iterdir() if p.is_file() and p.suffix in (".csv", ".toml"))
    return [path]


_FILE_HASHES: dict = {}


def _file_digest(path: Path) -> str:
    """SHA-256 of one file, remembered per (path, size, mtime) within the process."""
    st = path.stat()
    memo = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    digest = _FILE_HASHES.get(memo)
    if digest is None:
        h = hashlib.sha256()
        _hash_file(path, h)
        digest = _FILE_HASHES[memo] = h.hexdigest()
    return digest


def file_content_hash(path) -> str:
    """SHA-256 of the name of ``path`` and of the content (and relative names) of every file the log
    at ``path`` consists of: the file; every CSV and TOML file beside a CSV log or run file (the
    name tells the runs of a folder apart); every file of a folder."""
    path = Path(path)
    h = hashlib.sha256(b"input\0" + os.fsencode(path.name) + b"\0")  # which run of a folder of CSV runs
    base = path if path.is_dir() else path.parent
    for f in _log_files(path):
        h.update(f.relative_to(base).as_posix().encode() + b"\0" + _file_digest(f).encode())
    return h.hexdigest()


def _jsonable(value):
    if is_dataclass(value) and not isinstance(value, type):
        return _jsonable(asdict(value))
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return str(value)


def key_of(parts: dict) -> str:
    """The cache key of an entry: a SHA-256 of its parts as canonical JSON."""
    text = json.dumps(_jsonable(parts), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


# ---------------------------------------------------------------- (de)serialising a SensorLog

def _columns(obj, spec) -> dict:
    out = {}
    for name, shape in spec:
        a = getattr(obj, name)
        if name == "source":
            out[name] = list(a)
        elif shape:
            a = np.asarray(a).reshape(len(obj), -1)
            for j in range(a.shape[1]):
                out[f"{name}_{j}"] = a[:, j]
        else:
            out[name] = np.asarray(a)
    return out


_SPECS = {
    "dvl": (DvlSamples, [("t", 0), ("v_body", 3), ("valid", 0), ("cov", 9), ("fom", 0), ("altitude", 0)]),
    "imu": (ImuSamples, [("t", 0), ("yaw", 0), ("yaw_rate", 0), ("yaw_var", 0), ("yaw_rate_var", 0),
                         ("roll", 0), ("pitch", 0)]),
    "fixes": (PositionFixes, [("t", 0), ("xyz", 3), ("cov", 9), ("source", 0), ("arrival", 0)]),
    "depth": (DepthSamples, [("t", 0), ("depth", 0), ("var", 0)]),
    "truth": (Trajectory, [("t", 0), ("xy", 2), ("yaw", 0), ("v_body", 2), ("z", 0)]),
}


def _from_table(kind: str, table) -> object:
    cls, spec = _SPECS[kind]
    names = set(table.column_names)
    values = {}
    for name, shape in spec:
        if name == "source":
            values[name] = table.column(name).to_pylist()
        elif shape:
            cols = [f"{name}_{j}" for j in range(shape)]
            missing = [c for c in cols if c not in names]
            if missing:
                raise ValueError(f"{kind} table lacks columns {missing}")
            values[name] = np.column_stack([table.column(c).to_numpy() for c in cols]) if table.num_rows \
                else np.zeros((0, shape))
        else:
            if name not in names:
                raise ValueError(f"{kind} table lacks column {name}")
            values[name] = table.column(name).to_numpy()
    if kind == "dvl":
        values["cov"] = values["cov"].reshape(-1, 3, 3)
    if kind == "fixes":
        values["cov"] = values["cov"].reshape(-1, 3, 3)
    return cls(**values)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    _hash_file(path, h)
    return h.hexdigest()


def write_entry(folder: Path, log: SensorLog, parts: dict) -> None:
    """Write ``log`` as the entry ``folder`` (atomically: built beside it and renamed)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".partial", dir=folder.parent))
    try:
        files = {}
        for kind in _SPECS:
            obj = getattr(log, kind)
            if obj is None:
                continue
            pq.write_table(pa.table(_columns(obj, _SPECS[kind][1])), tmp / f"{kind}.parquet")
            files[f"{kind}.parquet"] = None
        (tmp / "report.json").write_text(json.dumps({"name": log.name, "report": log.report}, default=str))
        files["report.json"] = None
        manifest = {"schema": SCHEMA_VERSION, "parts": _jsonable(parts),
                    "files": {name: _sha256(tmp / name) for name in files}}
        (tmp / "manifest.json").write_text(json.dumps(manifest, sort_keys=True))
        for name in list(files) + ["manifest.json"]:
            fd = os.open(tmp / name, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        try:
            os.rename(tmp, folder)
        except OSError:  # another task wrote the same entry first: keep that one
            if not (folder / "manifest.json").is_file():
                raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def read_entry(folder: Path) -> SensorLog:
    """The log stored in ``folder``; ValueError/OSError when anything does not check out."""
    import pyarrow.parquet as pq
    folder = Path(folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    if manifest.get("schema") != SCHEMA_VERSION:
        raise ValueError(f"schema {manifest.get('schema')!r}, expected {SCHEMA_VERSION}")
    files = manifest["files"]
    for name, digest in files.items():
        if _sha256(folder / name) != digest:
            raise ValueError(f"{name}: checksum mismatch")
    if "dvl.parquet" not in files or "imu.parquet" not in files:
        raise ValueError("entry lacks the DVL or heading table")
    streams = {}
    for kind in _SPECS:
        if f"{kind}.parquet" in files:
            with pq.ParquetFile(folder / f"{kind}.parquet") as table:  # faster than read_table's dataset path
                streams[kind] = _from_table(kind, table.read(use_threads=False))
    meta = json.loads((folder / "report.json").read_text())
    return SensorLog(dvl=streams["dvl"], imu=streams["imu"], truth=streams.get("truth"),
                     fixes=streams.get("fixes"), depth=streams.get("depth"), name=meta["name"],
                     report=meta["report"])


class CacheStats:
    """What a cache served: ``hits``, ``misses`` (built), ``rebuilt`` (a bad entry replaced)."""

    def __init__(self) -> None:
        self.hits = self.misses = self.rebuilt = 0

    def as_dict(self) -> dict:
        return {"hits": self.hits, "misses": self.misses, "rebuilt": self.rebuilt}


class LogCache:
    """A cache folder of decoded logs (see the module docstring)."""

    def __init__(self, folder) -> None:
        if folder is None or not str(folder).strip():
            raise ValueError("cache folder must be named (got an empty path)")
        self.folder = Path(folder)
        self.stats = CacheStats()

    def get(self, parts: dict, build: Callable[[], SensorLog]) -> Tuple[SensorLog, str]:
        """The log of the entry keyed by ``parts``, built by ``build()`` if missing or bad.

        Returns (log, outcome), outcome "hit", "miss" or "rebuilt"."""
        entry = self.folder / key_of(parts)
        outcome = "miss"
        if entry.exists():
            try:
                log = read_entry(entry)
                self.stats.hits += 1
                return log, "hit"
            except Exception:  # corrupt, truncated, another schema: never trusted
                shutil.rmtree(entry, ignore_errors=True)
                outcome = "rebuilt"
        log = build()
        write_entry(entry, log, parts)
        if outcome == "rebuilt":
            self.stats.rebuilt += 1
        else:
            self.stats.misses += 1
        return log, outcome

    def log(self, path, reader_options: dict, build: Callable[[], SensorLog]) -> Tuple[SensorLog, str]:
        """A log file or folder read with ``reader_options`` (a JSON-able dict; a mapping TOML
        named by path in ``csv_mapping`` is hashed by content)."""
        parts = {"kind": "log", "content": file_content_hash(path), "reader": reader_version(),
                 "options": reader_options}
        mapping = reader_options.get("csv_mapping")
        if mapping and Path(str(mapping)).is_file():
            parts["mapping_content"] = file_content_hash(mapping)
        return self.get(parts, build)

    def simulated(self, scenario, seed: Optional[int], build: Callable[[], SensorLog]) -> Tuple[SensorLog, str]:
        """A simulated run: keyed by the scenario as loaded (overrides applied), the seed and the
        simulator version."""
        parts = {"kind": "simulated", "scenario": _jsonable(scenario), "seed": seed,
                 "simulator": simulator_version()}
        return self.get(parts, build)
