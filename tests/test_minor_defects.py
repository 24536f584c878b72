"""Minor defects (issue 15, item 12): each says what it found instead of failing obscurely or
staying silent."""
from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from gridnav import cli
from gridnav.batch import MAX_PARENT_FOLDERS, expand_inputs, unique_run_names
from gridnav.io import LogReadError, bag_info, load_log, read_bag, write_bag
from gridnav.io.bag_writer import write_rosbag2
from gridnav.sim import load_scenario, simulate

FAST = ["-q", "--param", "settle_steps=50", "--no-ekf"]


@pytest.fixture(scope="module")
def log():
    return simulate(load_scenario("circle", {"duration_s": 5}), seed=3).shifted(1000.0)


def test_a_folder_replay_names_the_subfolders_of_logs_it_does_not_replay(log, tmp_path):
    logs = tmp_path / "logs"
    write_bag(log, logs / "a.bag")
    write_bag(log, logs / "day2" / "b.bag")
    write_bag(log, logs / "day2" / "c.bag")
    (logs / "empty").mkdir()
    paths, notes = expand_inputs([str(logs)], "_dvl.csv", "_ahrs.csv")
    assert paths == [logs / "a.bag"]
    assert len(notes) == 1 and "day2: a subfolder holding 2 log(s) (b.bag, c.bag) was not replayed" in notes[0]


def test_a_db3_whose_topic_has_another_type_than_its_metadata_says_both(log, tmp_path):
    folder = write_rosbag2(log, tmp_path / "db", storage="sqlite3")
    db = next(folder.glob("*.db3"))
    con = sqlite3.connect(db)
    con.execute("UPDATE topics SET type = 'geometry_msgs/msg/TwistStamped' WHERE name = '/dvl/twist'")
    con.commit()
    con.close()
    for call in (read_bag, bag_info):
        with pytest.raises(LogReadError) as err:
            call(folder)
        text = str(err.value)
        assert "has no messages" not in text and "/dvl/twist" in text, text
        assert "geometry_msgs/msg/TwistStamped" in text and "geometry_msgs/msg/TwistWithCovarianceStamped" in text


def _csv(folder: Path, fmt: str) -> Path:
    folder.mkdir()
    t = 1745022366.0 + np.arange(0, 20, 0.1)
    (folder / "r_dvl.csv").write_text("time,vx,vy,vz\n" + "".join(f"{x:{fmt}},0.1,0,0\n" for x in t))
    ta = 1745022366.0 + np.arange(0, 20, 0.02)
    (folder / "r_ahrs.csv").write_text("time,yaw\n" + "".join(f"{x:{fmt}},0\n" for x in ta))
    return folder / "r_dvl.csv"


def test_csv_times_in_exponent_notation_are_read_exactly_or_refused(tmp_path, capsys):
    coarse = _csv(tmp_path / "coarse", ".6e")  # 1.745022e+09: a spreadsheet's export
    with pytest.raises(LogReadError, match=r"exponent notation \(line 2: '1.745022e\+09'\) keep 7 significant "
                                           r"digits, a resolution of 1000 s.*199 of 200 rows share"):
        load_log(coarse)
    assert cli.main(["replay", str(coarse), "-o", str(tmp_path / "o")] + FAST) == 2
    assert "exponent notation" in capsys.readouterr().err
    fine = load_log(_csv(tmp_path / "fine", ".12e"))  # every digit there: read exactly
    assert len(fine.dvl) == 200 and fine.dvl.t[1] - fine.dvl.t[0] == pytest.approx(0.1, abs=1e-6)


def test_run_names_never_carry_the_whole_path():
    deep = Path("/data/2024/april/pool/session")
    names = unique_run_names([deep / "run.bag", deep / "run"], ["run", "run"])
    assert names == ["run", "run-2"]
    far = [Path("/m/1/a/b/c/run.bag"), Path("/m/2/a/b/c/run.bag")]  # they differ 4 folders up
    assert unique_run_names(far, ["run", "run"]) == ["run", "run-2"]
    near = [Path("/m/1/a/run.bag"), Path("/m/2/a/run.bag")]
    assert unique_run_names(near, ["run", "run"]) == ["1_a_run", "2_a_run"]
    assert MAX_PARENT_FOLDERS == 3


def test_a_bag_and_a_ros2_bag_of_one_name_side_by_side_get_short_names(log, tmp_path):
    logs = tmp_path / "logs"
    write_bag(log, logs / "run.bag")
    write_rosbag2(log, logs / "run", storage="sqlite3")
    out = tmp_path / "out"
    assert cli.main(["replay", str(logs), "-o", str(out)] + FAST) == 0
    names = [r["name"] for r in json.loads((out / "runs.json").read_text())["runs"]]
    assert sorted(names) == ["run", "run-2"], names


def test_a_fix_std_whose_square_overflows_is_skipped_with_a_warning_not_a_numpy_warning(tmp_path):
    import dataclasses
    import warnings

    from gridnav.io import load_mapping
    folder = tmp_path / "h"
    folder.mkdir()
    t = np.arange(0, 10, 0.1)
    (folder / "r_dvl.csv").write_text("time,vx,vy,vz\n" + "".join(f"{x:.3f},0.1,0,0\n" for x in t))
    (folder / "r_ahrs.csv").write_text("time,yaw\n" + "".join(f"{x:.3f},0\n" for x in np.arange(0, 10, 0.02)))
    (folder / "r_fixes.csv").write_text("time,x,y,std\n1,0.1,0,1e200\n2,0.2,0,0.5\n3,0.3,0,1e155\n")
    mapping = dataclasses.replace(load_mapping("default"), fixes_std_column="std")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # numpy's overflow warning went to stderr
        log = load_log(folder / "r_dvl.csv", mapping=mapping)
    assert len(log.fixes) == 1 and np.all(np.isfinite(log.fixes.cov[:, :2, :2]))
    assert log.report["fixes_std_unbounded_skipped"] == 2
    assert any("2 fix rows" in w and "carries no information" in w for w in log.report["warnings"])
