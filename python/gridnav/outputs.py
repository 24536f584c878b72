"""Writing results so that a failure never replaces a good result with part of a new one.

Every artefact gridnav writes (metrics.json, report.md, trajectory.csv, summary.json, runs.json,
figures) goes to a temporary file beside its destination, is flushed to disk and then renamed
over the destination (:func:`atomic_path`, :func:`write_text`, :func:`write_json`).  A run
folder is built as a whole under a temporary sibling (``.<name>.partial-XXXX``) and swapped in
only when everything in it was written (:func:`staged_folder`), so a full disk, a crash or a bad
log part-way through leaves the previous complete output exactly as it was.

:func:`staged_folder` replaces a folder only when gridnav wrote it (it carries the marker file
``.gridnav-output``, or holds nothing but files gridnav writes); a folder holding anything else
(the user's bags or CSV logs, say) is refused with :class:`OutputError`, never deleted.

Pure standard library.
"""
from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import fnmatch
import functools
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterator, Union

__all__ = ["MARKER", "OutputError", "atomic_path", "check_output_folder", "display_path",
           "staged_folder", "write_json", "write_text"]

PathLike = Union[str, os.PathLike]

#: Name of the marker file in every folder gridnav built as a whole.
MARKER = ".gridnav-output"
#: Names of the files gridnav writes into an output folder (an older output without the marker
#: is recognised by these).
GRIDNAV_FILES = ("metrics.json", "report.md", "trajectory.csv", "fixes.csv", "summary.json", "runs.json",
                 "*_trajectories.png", "*_errors.png", "*_differences.png", "*_activity.png",
                 "*_activity.gif", "*_fusion.png", "grid.tum", "ekf.tum", "dead_reckoning.tum",
                 "fusion.tum", "smoothed.tum", "reference.tum", MARKER)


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


def _foreign_entries(folder: Path, limit: int = 5) -> list:
    """Entries under ``folder`` that gridnav does not write (at most ``limit``)."""
    found = []
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith(".") and ".partial" in entry.name:
            continue  # a staging leftover of an interrupted run
        if entry.is_dir() and not entry.is_symlink():
            if (entry / MARKER).exists():
                continue
            found += [entry / sub for sub in _foreign_entries(entry, limit)]
        elif not (entry.is_file() and _is_gridnav_file(entry.name)):
            found.append(entry)
        if len(found) >= limit:
            break
    return [p.relative_to(folder) for p in found[:limit]]


def check_output_folder(path: PathLike) -> Path:
    """The output folder ``path`` as a Path, if gridnav may build it or replace it as a whole.

    Accepted: a path that does not exist, an empty folder, a folder with the marker file, or a
    folder holding only files gridnav writes (an older output).  Raises :class:`OutputError`
    for an empty path, a file, or a folder with other content (naming a few of those entries).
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
    if path.is_dir() and not (path / MARKER).exists():
        foreign = _foreign_entries(path)
        if foreign:
            listed = ", ".join(display_path(p) for p in foreign)
            raise OutputError(
                f"output folder {display_path(path)} holds files gridnav did not write ({listed}"
                f"{', ...' if len(foreign) >= 5 else ''}); gridnav replaces its output folder as "
                "a whole, so name a new or empty folder, or one that gridnav wrote")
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
def staged_folder(final: PathLike) -> Iterator[Path]:
    """Build the folder ``final`` as a whole: yields a temporary sibling folder to write into;
    when the block ends without an exception the marker file is added and the folder replaces
    ``final`` in one rename (the previous content is deleted only then).  On an exception the
    temporary folder is removed and ``final`` is left exactly as it was.

    ``final`` is checked first with :func:`check_output_folder` (OutputError).  The temporary
    folder lies beside ``final`` (same file system), so its parent must be writable.
    """
    final = check_output_folder(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{final.name}.partial-", dir=final.parent))
    try:
        os.chmod(stage, 0o777 & ~_umask())  # mkdtemp makes 0700; give the mode mkdir would
        yield stage
        write_text(stage / MARKER, "This folder was written by gridnav as a whole; gridnav "
                                   "replaces it as a whole when asked to write here again.\n")
        _swap_in(stage, final)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
