"""gridnav.outputs: files renamed into place, folders built beside and swapped in, never a
folder of someone else's files replaced."""
import errno
import os

import pytest

from gridnav import outputs
from gridnav.outputs import MARKER, OutputError, atomic_path, check_output_folder, staged_folder, write_text


def test_atomic_file_replaces_only_when_complete(tmp_path):
    path = tmp_path / "sub" / "a.txt"
    write_text(path, "old\n")
    with pytest.raises(OSError):
        with atomic_path(path) as tmp:
            tmp.write_text("half")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in path.parent.iterdir()) == ["a.txt"]
    write_text(path, "new\n")
    assert path.read_text() == "new\n"
    assert oct(path.stat().st_mode & 0o777) == oct(0o666 & ~outputs._umask())


@pytest.mark.parametrize("exchange", [True, False])
def test_staged_folder_swaps_in_whole_or_not_at_all(tmp_path, monkeypatch, exchange):
    if not exchange:  # the fallback without renameat2: rename aside, rename in, delete
        monkeypatch.setattr(outputs, "_exchange", lambda a, b: False)
    final = tmp_path / "out"
    with staged_folder(final) as stage:
        (stage / "metrics.json").write_text("1")
        (stage / "run").mkdir()
        (stage / "run" / "trajectory.csv").write_text("t\n")
    assert (final / MARKER).exists() and (final / "metrics.json").read_text() == "1"
    with pytest.raises(RuntimeError):
        with staged_folder(final) as stage:
            (stage / "metrics.json").write_text("2")
            raise RuntimeError("a bad log")
    assert (final / "metrics.json").read_text() == "1" and (final / "run" / "trajectory.csv").exists()
    with staged_folder(final) as stage:
        (stage / "metrics.json").write_text("3")
    assert (final / "metrics.json").read_text() == "3" and not (final / "run").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_folders_gridnav_did_not_write_are_refused(tmp_path, monkeypatch):
    mine = tmp_path / "logs"
    mine.mkdir()
    (mine / "night1_dvl.csv").write_text("time,vx\n")
    (mine / "metrics.json").write_text("{}")
    with pytest.raises(OutputError, match=r"holds files gridnav did not write \(night1_dvl.csv\)"):
        check_output_folder(mine)
    old = tmp_path / "old_output"  # an output of an older gridnav: its marker, gridnav's names only
    (old / "run").mkdir(parents=True)
    for name in (MARKER, "metrics.json", "report.md", "run/trajectory.csv", "run/summary.json", "run/run_errors.png"):
        (old / name).write_text("x")
    assert check_output_folder(old) == old
    with pytest.raises(OutputError, match="must be named"):
        check_output_folder("")
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="not a folder"):
        check_output_folder(tmp_path / "file")
    monkeypatch.chdir(old / "run")
    with pytest.raises(OutputError, match="current folder"):
        check_output_folder(old)
    assert os.path.exists(old / "metrics.json")
