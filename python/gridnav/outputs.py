"""Writing results so that a failure never replaces a good result with part of a new one.

Every artefact gridnav writes (metrics.json, report.md, trajectory.csv, summary.json, runs.json,
figures) goes to a temporary file beside its destination, is flushed to disk and then renamed
over the destination (:func:`atomic_path`, :func:`write_text`, :func:`write_json`).  A run
folder is built as a whole under a temporary sibling (``.<name>.partial-XXXX``) and swapped in
only when everything in it was written (:func:`staged_folder`), so a full disk, a crash or a bad
log part-way through leaves the previous complete output exactly as it was.

Every folder gridnav builds as a whole carries a manifest, ``.gridnav-manifest.json``
(:data:`MANIFEST`): each file it wrote there with its size and SHA-256, and each subfolder.
:func:`staged_folder` replaces a folder only when its manifest accounts for everything in it,
unchanged; a folder holding anything else (the user's bags, CSV logs or notes, a file gridnav
wrote and the user edited since) is refused with :class:`OutputError` naming those entries,
never deleted.  A folder without a manifest is replaced only when it is the output of an older
gridnav: it carries that version's marker file ``.gridnav-output`` and nothing but gridnav's
file names; a folder of gridnav-like names without the marker (a user's ``trajectory.csv`` and
``metrics.json``, say) is refused, with what to do.  :func:`check_output_folder` also refuses an
output folder that holds, or lies inside, an input of the run (checked before anything is read).

Pure standard library.
"""
from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import fnmatch
import functools
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterator, List, Sequence, Tuple, Union

__all__ = ["MANIFEST", "MARKER", "OutputError", "atomic_path", "check_inputs_outside",
           "check_output_folder", "display_path", "legacy_output", "staged_folder", "write_json",
           "write_manifest", "write_text"]

PathLike = Union[str, os.PathLike]

#: Name of the marker file in every folder gridnav built as a whole.
MARKER = ".gridnav-output"
#: Name of the manifest in every folder gridnav built as a whole: the files it wrote there
#: (size, SHA-256) and its subfolders (:func:`write_manifest`).
MANIFEST = ".gridnav-manifest.json"
MANIFEST_FORMAT = "gridnav-output-manifest/1"
#: Names of the files gridnav writes into an output folder (an output of a gridnav older than
#: the manifest, with the marker, is replaced only if it holds nothing else).
GRIDNAV_FILES = ("metrics.json", "report.md", "trajectory.csv", "fixes.csv", "summary.json", "runs.json",
                 "*_trajectories.png", "*_errors.png", "*_differences.png", "*_activity.png",
                 "*_activity.gif", "*_fusion.png", "grid.tum", "ekf.tum", "dead_reckoning.tum",
                 "fusion.tum", "smoothed.tum", "reference.tum", "*_ratemaps.png", "*_scores.json", MARKER)


class OutputError(OSError):
    """An output folder cannot be used (empty name, a file, or a folder of someone else's files)."""


def display_path(path: PathLike) -> str:
    """A path as printable text: bytes that are not UTF-8 (kept by Python as surrogate escapes)
    are shown as ``\\xNN``, so the text can be printed, written to JSON, Markdown and plots."""
    text = os.fspath(path)
    if isinstance(text, bytes):
        text = os.fsdecode(text)
    try:
        return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")
    except UnicodeEncodeError:  # a surrogate that no file name byte produced
        return text.encode("utf-8", "backslashreplace").decode("utf-8")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fsync(path: PathLike) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` for a writer to fill; on success it is flushed to
    disk and renamed over ``path`` (atomic on POSIX), on any error it is removed and ``path``
    is left as it was.  The temporary name keeps the extension (``.<stem>.XXXX.partial.png``),
    for writers that choose their format by it.  Creates the parent folders."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".partial{path.suffix}",
                               dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the mode open() would
        _fsync(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text(path: PathLike, text: str, encoding: str = "utf-8") -> str:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_path`); returns the path (str)."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding=encoding, newline="") as fh:
            fh.write(text)
    return os.fspath(path)


def write_json(path: PathLike, doc, **dump_options) -> str:
    """Write ``doc`` as JSON (indent 2, sorted keys unless told) atomically; returns the path."""
    dump_options.setdefault("indent", 2)
    dump_options.setdefault("sort_keys", True)
    return write_text(path, json.dumps(doc, **dump_options) + "\n")


def _is_gridnav_file(name: str) -> bool:
    return any(fnmatch.fnmatchcase(name, pattern) for pattern in GRIDNAV_FILES)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _walk(folder: Path) -> Tuple[List[str], List[str], List[str]]:
    """(files, folders, others) under ``folder``, as sorted POSIX paths relative to it; links,
    sockets and the like are "others" (gridnav writes none), never followed."""
    files, folders, others = [], [], []
    for root, dirs, names in os.walk(folder, followlinks=False):
        here = Path(root)
        for d in list(dirs):
            rel = (here / d).relative_to(folder).as_posix()
            if (here / d).is_symlink():
                others.append(rel)
                dirs.remove(d)
            else:
                folders.append(rel)
        for n in names:
            p = here / n
            rel = p.relative_to(folder).as_posix()
            (files if p.is_file() and not p.is_symlink() else others).append(rel)
    return sorted(files), sorted(folders), sorted(others)


def write_manifest(folder: PathLike) -> Path:
    """Write :data:`MANIFEST` into ``folder``: every file under it (name, size, SHA-256) and
    every subfolder, i.e. exactly what gridnav may later delete or replace there."""
    folder = Path(folder)
    files, folders, others = _walk(folder)
    if others:
        raise OutputError(f"{display_path(folder)}: gridnav writes plain files only, found "
                          + ", ".join(display_path(o) for o in others[:5]))
    doc = {"format": MANIFEST_FORMAT,
           "note": "the files and folders gridnav wrote here; gridnav deletes or replaces this "
                   "folder only while it holds exactly these, unchanged",
           "files": {f: {"size": (folder / f).stat().st_size, "sha256": _sha256(folder / f)}
                     for f in files if f != MANIFEST},
           "folders": folders}
    path = folder / MANIFEST
    write_json(path, doc)
    return path


def _read_manifest(folder: Path):
    path = folder / MANIFEST
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        files, folders = doc["files"], doc["folders"]
        if not isinstance(files, dict) or not isinstance(folders, list):
            raise TypeError
        for entry in files.values():
            int(entry["size"]), str(entry["sha256"])
    except (OSError, ValueError, TypeError, KeyError):
        raise OutputError(f"output folder {display_path(folder)}: its manifest {MANIFEST} cannot be "
                          "read or is not gridnav's; gridnav replaces only what a manifest lists, so "
                          "name a new or empty folder (or remove this one yourself)") from None
    return files, set(folders)


def _manifest_problems(folder: Path) -> List[str]:
    """Entries under ``folder`` that its manifest does not account for: files not listed (or
    changed since gridnav wrote them), folders not listed, links and the like."""
    listed, listed_folders = _read_manifest(folder)
    files, folders, others = _walk(folder)
    problems = [f"{o} (not a plain file)" for o in others]
    problems += [f"{d}/ (not written by gridnav)" for d in folders if d not in listed_folders]
    for f in files:
        if f == MANIFEST:
            continue
        entry = listed.get(f)
        if entry is None:
            problems.append(f"{f} (not written by gridnav)")
        elif (folder / f).stat().st_size != int(entry["size"]) or _sha256(folder / f) != entry["sha256"]:
            problems.append(f"{f} (changed since gridnav wrote it)")
    return problems


def _legacy_problems(folder: Path) -> List[str]:
    """Entries of a folder without a manifest that are not the files an older gridnav wrote."""
    files, folders, others = _walk(folder)
    problems = [f"{o} (not a plain file)" for o in others]
    problems += [f for f in files
                 if not _is_gridnav_file(f.rsplit("/", 1)[-1])]
    return problems


def _refuse(folder: Path, problems: List[str], why: str) -> OutputError:
    listed = ", ".join(display_path(p) for p in problems[:5])
    more = f" and {len(problems) - 5} more" if len(problems) > 5 else ""
    return OutputError(f"output folder {display_path(folder)} {why} ({listed}{more}); gridnav "
                       "replaces its output folder as a whole and deletes only files it wrote, so "
                       "name a new or empty folder, or move those entries out")


def legacy_output(path: PathLike) -> bool:
    """True for a folder written by a gridnav older than the manifest (marker file, gridnav's
    file names only, no manifest): :func:`check_output_folder` accepts it."""
    path = Path(path)
    return path.is_dir() and not (path / MANIFEST).exists() and (path / MARKER).is_file()


def check_inputs_outside(output: PathLike, inputs: Sequence[PathLike]) -> None:
    """Raise :class:`OutputError` if the output folder is an input, holds one of ``inputs``
    (files or folders read by the run) or lies inside an input folder: gridnav replaces its
    output folder as a whole, so it must never contain what the run reads."""
    out = Path(os.path.realpath(os.fspath(output)))
    for item in inputs:
        if item is None or os.fspath(item) in ("", b""):
            continue
        p = Path(os.path.realpath(os.fspath(item)))
        if p == out or out in p.parents:
            raise OutputError(f"output folder {display_path(output)} holds the input "
                              f"{display_path(item)}; gridnav replaces its output folder as a whole, "
                              "so name an output folder outside the inputs")
        if p.is_dir() and p in out.parents:
            raise OutputError(f"output folder {display_path(output)} lies inside the input folder "
                              f"{display_path(item)}; name an output folder outside the inputs")


def check_output_folder(path: PathLike, inputs: Sequence[PathLike] = ()) -> Path:
    """The output folder ``path`` as a Path, if gridnav may build it or replace it as a whole.

    Accepted: a path that does not exist, an empty folder, a folder whose manifest
    (:data:`MANIFEST`) lists every file and subfolder in it, each file unchanged (same size and
    SHA-256), or an output of a gridnav older than the manifest: the marker file
    :data:`MARKER` and nothing but gridnav's file names (:func:`legacy_output`).  Raises
    :class:`OutputError` for an empty path, a file, the current folder or one above it, a
    folder that holds or lies inside one of ``inputs``, or a folder with anything else in it
    (naming up to five of those entries).
    """
    text = os.fspath(path)
    if text in ("", b""):
        raise OutputError("the output folder must be named (got an empty string)")
    path = Path(path)
    if path.is_symlink():
        path = Path(os.path.realpath(path))  # build beside the folder the link points to
    if path.exists() and not path.is_dir():
        raise OutputError(f"output folder {display_path(path)} exists and is not a folder")
    here = Path.cwd().resolve()
    if path.resolve() == Path(path.resolve().anchor) or path.resolve() in (here, *here.parents):
        raise OutputError(f"output folder {display_path(path)} is the current folder, one above "
                          "it or a root; gridnav replaces its output folder as a whole, so name "
                          "a folder for the output")
    check_inputs_outside(path, inputs)
    if not path.is_dir() or not any(path.iterdir()):
        return path
    if (path / MANIFEST).exists():
        problems = _manifest_problems(path)
        if problems:
            raise _refuse(path, problems, "holds entries gridnav did not write")
        return path
    if not (path / MARKER).is_file():
        problems = _legacy_problems(path)
        if problems:
            raise _refuse(path, problems, "holds files gridnav did not write")
        raise OutputError(
            f"output folder {display_path(path)} holds only files named like gridnav's, but neither "
            f"gridnav's manifest ({MANIFEST}) nor the marker of an older gridnav ({MARKER}), so "
            "they may be someone else's; if it is an old gridnav output you no longer need, remove "
            "it yourself (or name a new folder); gridnav replaces only folders it knows it wrote")
    problems = _legacy_problems(path)
    if problems:
        raise _refuse(path, problems, "(an older gridnav output, without a manifest) holds files "
                                      "gridnav did not write")
    return path


# renameat2(RENAME_EXCHANGE) swaps two paths in one step (Linux >= 3.15, glibc >= 2.28).
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


@functools.lru_cache(maxsize=1)
def _renameat2():
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return None
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    return renameat2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically; False where the system cannot (the caller falls back)."""
    renameat2 = _renameat2()
    if renameat2 is None:
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, f"cannot swap {display_path(a)} and {display_path(b)}: {os.strerror(err)}")


def _swap_in(stage: Path, final: Path) -> None:
    if not final.exists():
        os.rename(stage, final)
        return
    if _exchange(stage, final):
        shutil.rmtree(stage, ignore_errors=True)  # now holds the previous output
        return
    old = Path(tempfile.mkdtemp(prefix=f".{final.name}.old-", dir=final.parent))
    os.rmdir(old)
    os.rename(final, old)
    try:
        os.rename(stage, final)
    except BaseException:
        os.rename(old, final)
        raise
    shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def staged_folder(final: PathLike, inputs: Sequence[PathLike] = ()) -> Iterator[Path]:
    """Build the folder ``final`` as a whole: yields a temporary sibling folder to write into;
    when the block ends without an exception the marker file and the manifest (every file
    written, :func:`write_manifest`) are added and the folder replaces ``final`` in one rename
    (the previous content is deleted only then).  On an exception the temporary folder is
    removed and ``final`` is left exactly as it was.

    ``final`` is checked with :func:`check_output_folder` (OutputError; ``inputs``: the paths
    the run reads, which it must not hold) first and again just before the swap, so entries
    that appeared in it meanwhile are never deleted.  The temporary folder lies beside ``final``
    (same file system), so its parent must be writable.
    """
    final = check_output_folder(final, inputs)
    final.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{final.name}.partial-", dir=final.parent))
    try:
        os.chmod(stage, 0o777 & ~_umask())  # mkdtemp makes 0700; give the mode mkdir would
        yield stage
        write_text(stage / MARKER, "This folder was written by gridnav as a whole; gridnav "
                                   f"replaces it as a whole when asked to write here again, as long "
                                   f"as it holds only what {MANIFEST} lists.\n")
        write_manifest(stage)
        check_output_folder(final, inputs)  # nothing was added to it while the run was made
        _swap_in(stage, final)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
