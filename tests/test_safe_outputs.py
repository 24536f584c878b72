"""gridnav deletes or replaces only what it wrote (issue 15, item 1): a manifest in every output
folder, a folder holding an input refused before anything is read, a folder of someone else's
files (even under gridnav's names) refused, never emptied."""
from __future__ import annotations

import json
import shutil

import pytest

from gridnav import cli
from gridnav.io import write_bag
from gridnav.outputs import MANIFEST, MARKER, OutputError, check_output_folder, staged_folder
from gridnav.sim import load_scenario, simulate

FAST = ["-q", "--param", "settle_steps=50", "--no-ekf"]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    log = simulate(load_scenario("circle", {"duration_s": 5}), seed=3)
    return write_bag(log, tmp_path_factory.mktemp("bag") / "run.bag")


def _tree(folder):
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_replay_into_the_folder_of_its_own_input_is_refused_and_deletes_nothing(bag, tmp_path, capsys):
    out1 = tmp_path / "out1"
    assert cli.main(["replay", str(bag), "-o", str(out1)] + FAST) == 0
    assert (out1 / MANIFEST).is_file()
    shutil.copyfile(bag, out1 / "mission.bag")
    (out1 / "notes.txt").write_text("my notes\n")
    before = _tree(out1)
    assert cli.main(["replay", str(out1 / "mission.bag"), "-o", str(out1)] + FAST) == 2
    err = capsys.readouterr().err
    assert "holds the input" in err and "mission.bag" in err, err
    assert _tree(out1) == before
    # Without the input inside: still refused, the user's files named.
    assert cli.main(["replay", str(bag), "-o", str(out1)] + FAST) == 2
    err = capsys.readouterr().err
    assert "mission.bag (not written by gridnav)" in err and "notes.txt" in err, err
    assert _tree(out1) == before


def test_a_bag_in_a_run_subfolder_of_a_multi_log_output_is_kept(bag, tmp_path, capsys):
    logs = tmp_path / "logs"
    logs.mkdir()
    for name in ("a", "b"):
        shutil.copyfile(bag, logs / f"{name}.bag")
    out2 = tmp_path / "out2"
    assert cli.main(["replay", str(logs), "-o", str(out2)] + FAST) == 0
    assert (out2 / "a" / MANIFEST).is_file() and (out2 / MANIFEST).is_file()
    shutil.copyfile(bag, out2 / "a" / "keep.bag")
    before = _tree(out2)
    assert cli.main(["replay", str(out2 / "a" / "keep.bag"), "-o", str(out2)] + FAST) == 2
    assert "holds the input" in capsys.readouterr().err
    assert cli.main(["replay", str(logs), "-o", str(out2)] + FAST) == 2
    assert "a/keep.bag (not written by gridnav)" in capsys.readouterr().err
    assert _tree(out2) == before
    # An output inside an input folder is refused too, before anything is read.
    assert cli.main(["replay", str(logs), "-o", str(logs / "out")] + FAST) == 2
    assert "inside the input folder" in capsys.readouterr().err
    assert not (logs / "out").exists()


def test_a_file_gridnav_wrote_and_the_user_changed_is_not_replaced(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as stage:
        (stage / "metrics.json").write_text("{}")
        (stage / "run").mkdir()
        (stage / "run" / "trajectory.csv").write_text("t\n0\n")
    doc = json.loads((out / MANIFEST).read_text())
    assert sorted(doc["files"]) == [MARKER, "metrics.json", "run/trajectory.csv"] and doc["folders"] == ["run"]
    assert check_output_folder(out) == out
    (out / "run" / "trajectory.csv").write_text("t\n1\n")  # same size, other content
    with pytest.raises(OutputError, match=r"run/trajectory.csv \(changed since gridnav wrote it\)"):
        check_output_folder(out)
    (out / "run" / "trajectory.csv").write_text("t\n0\n")
    (out / "mine").mkdir()
    with pytest.raises(OutputError, match=r"mine/ \(not written by gridnav\)"):
        with staged_folder(out) as stage:
            (stage / "metrics.json").write_text("{}")
    assert (out / "mine").is_dir()


def test_entries_added_while_a_run_is_made_are_not_deleted(tmp_path):
    out = tmp_path / "out"
    with staged_folder(out) as stage:
        (stage / "metrics.json").write_text("1")
    with pytest.raises(OutputError, match="late.bag"):
        with staged_folder(out) as stage:
            (stage / "metrics.json").write_text("2")
            (out / "late.bag").write_text("the user's")
    assert (out / "late.bag").read_text() == "the user's" and (out / "metrics.json").read_text() == "1"


def test_gridnav_like_names_without_manifest_or_marker_are_refused(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "trajectory.csv").write_text("t,x\n0,0\n")
    (mine / "metrics.json").write_text("{}")
    with pytest.raises(OutputError, match="neither gridnav's manifest") as info:
        check_output_folder(mine)
    assert "remove it yourself" in str(info.value)
    with pytest.raises(OutputError):
        with staged_folder(mine):
            pass
    assert sorted(p.name for p in mine.iterdir()) == ["metrics.json", "trajectory.csv"]


def test_an_older_gridnav_output_with_its_marker_is_replaced_with_a_warning(bag, tmp_path, capsys):
    old = tmp_path / "old"
    (old / "run").mkdir(parents=True)
    (old / "ratemaps").mkdir()  # an older demo's rate maps
    for name in (MARKER, "metrics.json", "report.md", "run/trajectory.csv", "run/run_errors.png", "run/" + MARKER,
                 "ratemaps/circle_ratemaps.png", "ratemaps/modules_scores.json"):
        (old / name).write_text("x")
    assert check_output_folder(old) == old
    assert cli.main(["replay", str(bag), "-o", str(old)] + FAST) == 0
    assert "output of an older gridnav" in capsys.readouterr().err
    assert (old / MANIFEST).is_file() and not (old / "run").exists()
    (old.parent / "old2").mkdir()
    for name in (MARKER, "metrics.json", "notes.txt"):
        (old.parent / "old2" / name).write_text("x")
    with pytest.raises(OutputError, match=r"did not write \(notes.txt\)"):
        check_output_folder(old.parent / "old2")


def test_simulate_and_ratemap_refuse_an_output_that_holds_their_input(tmp_path, capsys):
    folder = tmp_path / "work"
    folder.mkdir()
    scenario = folder / "my.toml"
    scenario.write_text('base = "circle"\nduration_s = 2\n')
    assert cli.main(["simulate", str(scenario), "-o", str(folder), "-q"]) == 2
    assert "holds the input" in capsys.readouterr().err
    assert cli.main(["ratemap", str(scenario), "-o", str(folder), "-q"]) == 2
    assert "holds the input" in capsys.readouterr().err
    assert sorted(p.name for p in folder.iterdir()) == ["my.toml"]


@pytest.mark.parametrize("command", ["sweep", "tune"])
def test_sweep_and_tune_refuse_a_folder_that_holds_their_logs(bag, tmp_path, capsys, command):
    from gridnav.sweep import SWEEP_MARKER
    logs = tmp_path / "logs"
    logs.mkdir()
    shutil.copyfile(bag, logs / "a.bag")
    (logs / SWEEP_MARKER).touch()  # a sweep folder the user then put a log into
    extra = ["--grid", "sigma=0.1,0.2"] if command == "sweep" else ["--range", "sigma=0.1:0.2"]
    assert cli.main([command, str(logs / "a.bag"), "-o", str(logs), "-q", "--no-cache", "--workers", "1"]
                    + extra) == 2
    assert "holds the input" in capsys.readouterr().err
    assert sorted(p.name for p in logs.iterdir()) == sorted(["a.bag", SWEEP_MARKER])
