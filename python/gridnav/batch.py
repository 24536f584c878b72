"""Replaying many logs in one invocation: which inputs, under which run names, with what outcome.

- :func:`expand_inputs`: command-line items (bags, CSV logs, run files, folders) -> one path per
  log, each log once.
- :func:`unique_run_names`: a run name per log, unique within the invocation (compared without
  regard to case, for case-insensitive file systems): the log's own name (bag stem, CSV run
  name) where that is unique, else with as many parent folder names prefixed (``a_r``,
  ``b_r``) as it takes, up to :data:`MAX_PARENT_FOLDERS` (3), else (the same folders above
  them, or more needed) a ``-2``, ``-3`` suffix, so a name never carries a whole path.
  Names are safe as folder names: bytes that are not UTF-8 become ``_xNN``, path separators
  and control characters ``_``, and a leading dot ``_``.
- :class:`RunRecord`: one input's outcome ("ok", "failed" with the reason, or "skipped" after
  ``--fail-fast``), written to ``runs.json`` by :func:`runs_document`.
"""
from __future__ import annotations

import os
import re
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

from .outputs import display_path

__all__ = ["RunRecord", "base_name", "expand_inputs", "runs_document", "safe_name",
           "unique_run_names"]


@dataclass
class RunRecord:
    """One input of a replay: its path, run name, output folder and outcome."""

    path: Path
    name: str
    status: str = "pending"          # "ok" | "failed" | "skipped"
    reason: str = ""
    folder: Optional[str] = None     # relative to the output folder
    warnings: List[str] = field(default_factory=list)

    @property
    def input(self) -> str:
        return display_path(self.path)

    def as_dict(self) -> dict:
        out = {"input": self.input, "name": self.name, "status": self.status}
        if self.folder is not None:
            out["folder"] = self.folder
        if self.reason:
            out["reason"] = self.reason
        if self.warnings:
            out["warnings"] = list(self.warnings)
        return out


def _csv_run(path: Path, suffixes: Sequence[str]) -> Optional[str]:
    for suffix in suffixes:
        if suffix and path.name.endswith(suffix) and len(path.name) > len(suffix):
            return path.name[:-len(suffix)]
    return None


def _bags_in(folder: Path) -> List[Path]:
    """The bags directly in a folder that is not a ROS 2 bag itself (it has no metadata.yaml):
    ``*.bag``, and ROS 2 bags (subfolders with metadata.yaml, ``.db3`` / ``.mcap`` files)."""
    if (folder / "metadata.yaml").exists():
        return []
    try:
        entries = sorted(folder.iterdir())
    except OSError:
        return []
    return [e for e in entries
            if e.suffix == ".bag" or (e.is_dir() and (e / "metadata.yaml").is_file())
            or (e.is_file() and e.suffix in (".db3", ".mcap"))]


def _skipped_subfolders(folder: Path, taken: Sequence[Path], dvl_suffix: str) -> List[str]:
    """Notes on the subfolders of a replayed folder that hold logs of their own (bags, CSV
    runs): a folder is replayed one level deep, so they are not replayed, and said so."""
    notes = []
    try:
        subs = sorted(e for e in folder.iterdir() if e.is_dir() and e not in taken)
    except OSError:
        return notes
    for sub in subs:
        logs = _bags_in(sub) or sorted(sub.glob(f"*{dvl_suffix}"))
        if logs:
            notes.append(f"{display_path(sub)}: a subfolder holding {len(logs)} log(s) "
                         f"({', '.join(display_path(x.name) for x in logs[:3])}"
                         f"{', ...' if len(logs) > 3 else ''}) was not replayed (a folder is "
                         "replayed one level deep): name it to replay it too")
    return notes


def expand_inputs(items: Sequence[str], dvl_suffix: str, heading_suffix: str,
                  run: Optional[str] = None) -> Tuple[List[Path], List[str]]:
    """Paths of the logs named by ``items``, each log once, and notes on what was merged.

    A folder holding bags gives its bags (sorted): ``*.bag`` files, ROS 2 bags (subfolders with
    ``metadata.yaml``, ``.db3`` / ``.mcap`` files; not inside a ROS 2 bag folder itself, which
    is one log); another folder, without ``run``, its CSV runs (``*<dvl_suffix>``, sorted), or
    itself if it has none (the reader then says why).  A folder named ``*.bag`` is kept as
    given (the reader reads it as a ROS 2 bag or says it is none).
    A log named twice (also as the heading file of a CSV pair) is replayed once.  Subfolders
    of a folder that hold logs of their own are not replayed; a note names each.
    """
    paths: List[Path] = []
    notes: List[str] = []
    for item in items:
        p = Path(item)
        bags = _bags_in(p) if p.is_dir() and p.suffix != ".bag" else []
        if bags:
            paths += bags
            notes += _skipped_subfolders(p, bags, dvl_suffix)
        elif p.is_dir() and p.suffix != ".bag" and not run:
            runs = sorted(p.glob(f"*{dvl_suffix}"))
            paths += runs if runs else [p]
            if runs:
                notes += _skipped_subfolders(p, runs, dvl_suffix)
        else:
            paths.append(p)
    seen = {}
    out = []
    for p in paths:
        key = p
        csv_run = _csv_run(p, (heading_suffix,)) if p.suffix == ".csv" else None
        if csv_run is not None:
            key = p.with_name(csv_run + dvl_suffix)
        try:
            key = key.resolve()
        except (OSError, RuntimeError):
            pass
        if key in seen:
            notes.append(f"{display_path(p)} is the same log as {display_path(seen[key])}; "
                         "replayed once")
            continue
        seen[key] = p
        out.append(p)
    return out, notes


def base_name(path: Path, dvl_suffix: str, heading_suffix: str, run: Optional[str] = None) -> str:
    """The name a log would have on its own: the bag stem, the CSV run name (file name without
    the mapping's suffix), ``run`` or the folder name for a run folder, a run file's ``name``."""
    if path.suffix == ".csv":
        return _csv_run(path, (dvl_suffix, heading_suffix)) or path.stem
    if path.is_dir() and path.suffix != ".bag":
        return run or path.name
    if path.suffix == ".toml":
        try:
            from .tomlfile import read_toml
            name = read_toml(path).get("name")
            if isinstance(name, str) and name:
                return name
        except (OSError, ValueError):
            pass  # the reader reports the problem
    return path.stem or path.name


_UNSAFE = re.compile(r"[\x00-\x1f\x7f/\\]")


def safe_name(text: str) -> str:
    """A run name usable as a folder name and printable: see the module docstring."""
    text = display_path(text).replace("\\x", "_x")
    text = _UNSAFE.sub("_", text).strip()
    if text.startswith("."):
        text = "_" + text[1:]
    return text or "log"


def _parents(path: Path) -> List[str]:
    """Folder names above ``path``, nearest first."""
    try:
        path = path.resolve()
    except (OSError, RuntimeError):
        path = Path(os.path.abspath(path))
    return [p.name for p in path.parents if p.name]


#: A run name carries at most this many parent folder names (then it is numbered instead).
MAX_PARENT_FOLDERS = 3


def _parents_tell_apart(group, extend, depth, parents, bases) -> bool:
    """Whether prefixing up to MAX_PARENT_FOLDERS parent folders to the names ``extend`` of a
    clashing ``group`` can make the group's names differ."""
    for d in range(1, MAX_PARENT_FOLDERS + 1):
        names = set()
        for i in group:
            k = min(max(depth[i], d) if i in extend else depth[i], len(parents[i]))
            names.add("_".join(list(reversed(parents[i][:k])) + [bases[i]]).casefold())
        if len(names) == len(group):
            return True
    return False


def unique_run_names(paths: Sequence[Path], bases: Sequence[str]) -> List[str]:
    """A unique, folder-safe run name per path (see the module docstring).

    Colliding names get their nearest parent folder prefixed, then the next one, and so on;
    within a collision, names that already carry more parent folders than others are extended
    first, so a log whose own name is unique keeps it."""
    bases = [safe_name(b) for b in bases]
    parents = [[safe_name(p) for p in _parents(Path(path))] for path in paths]
    depth = [0] * len(bases)

    def name(i: int) -> str:
        return "_".join(list(reversed(parents[i][:depth[i]])) + [bases[i]])

    names = [name(i) for i in range(len(bases))]
    while True:
        groups = defaultdict(list)
        for i, n in enumerate(names):
            groups[n.casefold()].append(i)
        clashes = [g for g in groups.values() if len(g) > 1]
        if not clashes:
            return names
        progressed = False
        for group in clashes:
            low = min(depth[i] for i in group)
            extend = [i for i in group if depth[i] > low] or group
            if not _parents_tell_apart(group, extend, depth, parents, bases):
                continue  # the same folders above them (run.bag and run/ side by side): numbered
            for i in extend:
                if depth[i] < min(len(parents[i]), MAX_PARENT_FOLDERS):
                    depth[i] += 1
                    names[i] = name(i)
                    progressed = True
        if not progressed:  # no parent folders (within MAX_PARENT_FOLDERS) tell them apart: number them
            for group in clashes:
                for k, i in enumerate(group[1:], start=2):
                    names[i] = f"{names[i]}-{k}"


def runs_document(records: Sequence[RunRecord], **extra) -> dict:
    """The content of runs.json: every input with its run name, folder and outcome."""
    doc = {"runs": [r.as_dict() for r in records],
           "succeeded": sum(r.status == "ok" for r in records),
           "failed": sum(r.status == "failed" for r in records),
           "skipped": sum(r.status == "skipped" for r in records)}
    doc.update(extra)
    return doc
