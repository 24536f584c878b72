"""Bad input gets a clear error naming the file or parameter and what was read (issue 10).

Each test here failed on the code before the fixes (a traceback, a riddle, or silence), except
the non-UTF-8 TOML one, which already named the file and is kept as a guard.
"""
from __future__ import annotations

import dataclasses
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from gridnav import cli
from gridnav.io import LogReadError, bag_info, load_log, read_bag, write_bag
from gridnav.pipeline import EstimatorConfig
from gridnav.sim import load_scenario, simulate

FAST = ["-q", "--param", "settle_steps=50"]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    log = simulate(load_scenario("circle", {"duration_s": 10}), seed=7)
    return write_bag(log, tmp_path_factory.mktemp("bag") / "run.bag")


def _csv_pair(folder: Path, name="r", dvl="time,vx,vy,vz\n0,0.1,0,0\n0.1,0.1,0,0\n0.2,0.1,0,0\n",
              ahrs="time,yaw\n0,0\n0.05,0\n0.1,0\n0.15,0\n0.2,0\n0.25,0\n") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}_dvl.csv").write_text(dvl) if isinstance(dvl, str) else \
        (folder / f"{name}_dvl.csv").write_bytes(dvl)
    (folder / f"{name}_ahrs.csv").write_text(ahrs) if isinstance(ahrs, str) else \
        (folder / f"{name}_ahrs.csv").write_bytes(ahrs)
    return folder / f"{name}_dvl.csv"


# --- parameters: checked before any log is read --------------------------------------------

@pytest.mark.parametrize("param, expected", [
    ("nx=abc", ["nx", "'abc'", "even integer"]),
    ("seed=1.5", ["seed", "1.5", "integer"]),
    ("ekf=maybe", ["ekf", "'maybe'", "true or false"]),
    ("ekf=1", ["ekf", "1", "true or false"]),
    ("sigma=wide", ["sigma", "'wide'", "(0, 2]"]),
    ("method=fast", ["method", "'fast'", "'fft', 'dense'"]),
])
def test_bad_param_is_named_before_any_log_is_read(tmp_path, capsys, param, expected):
    out = tmp_path / "out"
    # The log does not exist: the parameter must be what the error is about.
    assert cli.main(["replay", str(tmp_path / "missing.bag"), "-o", str(out), "-q", "--param", param]) == 2
    err = capsys.readouterr().err
    assert "--param" in err and all(e in err for e in expected), err
    assert "missing.bag" not in err and not out.exists()


_INT_FIELDS = ["nx", "ny", "seed", "settle_steps", "max_settle_steps", "fix_recovery_count", "depth_recovery_count"]
_BOOL_FIELDS = ["ekf", "use_yaw_rate", "fusion", "module_feedback", "align", "align_scale"]
_FLOAT_FIELDS = ["I", "T", "sigma", "tau", "alpha", "beta", "gamma", "max_shift", "default_dvl_std",
                 "default_yaw_std", "default_yaw_rate_std", "heading_bias_std", "dvl_scale_std",
                 "max_speed_mps", "max_gap_s", "max_imu_gap_s", "max_latency_s", "settle_tolerance",
                 "gap_speed_std", "initial_position_std", "initial_z", "heading_offset", "fix_rejection_threshold",
                 "grid_process_noise", "fix_delay_window_s", "default_depth_std", "depth_rejection_threshold",
                 "heading_offset_std",
                 "heading_offset_random_walk", "heading_offset_random_walk_max", "align_heading_std",
                 "dvl_scale_random_walk", "module_ratio", "module_orientation_step",
                 "phase_tolerance", "decode_range_m", "noise_std"]


def test_the_type_lists_cover_every_field():
    names = {f.name for f in dataclasses.fields(EstimatorConfig)}
    assert set(_INT_FIELDS + _BOOL_FIELDS + _FLOAT_FIELDS) | {
        "metric", "method", "attitude", "process_noise_covariance", "initial_estimate_covariance",
        "initial_position", "record_cells", "modules"} == names


@pytest.mark.parametrize("name", _INT_FIELDS)
@pytest.mark.parametrize("value", [1.5, "abc", True, 30.0, None])
def test_int_fields_reject_other_types(name, value):
    with pytest.raises(ValueError) as err:
        EstimatorConfig.from_dict({name: value})
    assert str(err.value).startswith(f"{name} must be") and repr(value) in str(err.value)
    assert "integer" in str(err.value)


@pytest.mark.parametrize("name", _BOOL_FIELDS)
@pytest.mark.parametrize("value", ["maybe", 1, 0, "true", None, 1.0])
def test_bool_fields_take_true_or_false_only(name, value):
    with pytest.raises(ValueError, match=f"{name} must be true or false, got {value!r}"):
        EstimatorConfig(**{name: value})


@pytest.mark.parametrize("name", _FLOAT_FIELDS)
@pytest.mark.parametrize("value", ["0.2", "abc", True, [0.1]])
def test_float_fields_reject_strings_and_bools(name, value):
    with pytest.raises(ValueError) as err:
        EstimatorConfig(**{name: value})
    assert str(err.value).startswith(f"{name} must be") and repr(value) in str(err.value)


@pytest.mark.parametrize("kwargs, expected", [
    ({"metric": 3}, "metric must be one of 'exact', 'guanella7', got 3"),
    ({"initial_position": "0,0"}, "initial_position must be 2 finite numbers"),
    ({"initial_position": (1.0, "a")}, "initial_position must be 2 finite numbers"),
    ({"process_noise_covariance": ["a"] * 6}, "process_noise_covariance must be None, 6 diagonal"),
    ({"nx": 31}, "nx must be an even integer >= 4"),           # ranges: the core's own checks
    ({"sigma": 5.0}, "sigma must be in (0, 2]"),
    ({"alpha": 200.0}, "network sub-steps"),
    ({"heading_offset_random_walk_max": 0.001}, "heading_offset_random_walk_max must be a finite number >= "
                                                "heading_offset_random_walk"),
    ({"align_heading_std": 0.0}, "align_heading_std must be a number in (0, pi] (rad), got 0"),
    ({"align_heading_std": 4.0}, "align_heading_std must be a number in (0, pi] (rad), got 4"),
])
def test_values_and_ranges_are_named(kwargs, expected):
    with pytest.raises(ValueError) as err:
        EstimatorConfig(**kwargs)
    assert expected in str(err.value)


def test_numpy_numbers_and_integral_ints_for_floats_are_accepted():
    c = EstimatorConfig(nx=np.int64(20), ny=20, sigma=np.float32(0.2), alpha=1, gamma=None,
                        ekf=np.bool_(True), initial_position=np.array([1.0, 2.0]),
                        process_noise_covariance=np.eye(6).tolist())
    assert c.nx == 20 and c.alpha == 1


@pytest.mark.parametrize("toml, expected", [
    ('[dvl]\nvalid_column = false\n', "[dvl] valid_column must be a column name"),
    ('[heading]\nyaw_column = ""\n', "[heading] yaw_column (heading_column) must not be empty"),
    ('[dvl]\nvelocity_columns = "vx"\n', "[dvl] velocity_columns must name 3 columns"),
    ('[dvl]\nvelocity_std = true\n', "[dvl] velocity_std must be a finite number > 0"),
    ('[heading]\nunit = 1\n', "[heading] unit (heading_unit) must be a string"),
])
def test_bad_mapping_values_are_named_before_any_log_is_read(tmp_path, capsys, toml, expected):
    mapping = tmp_path / "m.toml"
    mapping.write_text(toml)
    dvl = _csv_pair(tmp_path / "logs")
    assert cli.main(["replay", str(dvl), "--csv-mapping", str(mapping), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert str(mapping) in err and expected in err, err


# --- files that are not what their name says ------------------------------------------------

def test_a_folder_named_bag_gets_the_message_info_gives(tmp_path, capsys):
    folder = tmp_path / "run.bag"     # a ROS 2 bag folder (metadata.yaml) so named: read as one
    folder.mkdir()
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    assert cli.main(["info", str(folder)]) == 2
    info_err = capsys.readouterr().err.split("error: ", 1)[1]
    assert cli.main(["replay", str(folder), "-o", str(tmp_path / "o"), "-q"]) == 2
    replay_err = capsys.readouterr().err
    assert info_err.strip() in replay_err and "cannot open the ROS 2 bag" in replay_err
    assert "metadata.yaml is damaged" in replay_err and "'version'" in replay_err
    with pytest.raises(LogReadError, match="metadata.yaml is damaged"):
        load_log(folder)
    (folder / "metadata.yaml").unlink()  # neither ROS 1 nor ROS 2: says what a bag folder holds
    with pytest.raises(LogReadError, match="is a directory but not a ROS 2 bag"):
        load_log(folder)


@pytest.mark.parametrize("content, expected", [
    (bytes(range(255, 0, -1)) * 20, "it is not a ROS 1 bag"),
    (b"", "the file is empty"),
    (b"#ROSBAG V1.2\n" + bytes(200), "old format '#ROSBAG V1.2'"),
    (b"SQLite format 3\x00" + bytes(200), "SQLite file (a ROS 2 .db3 bag?)"),
])
def test_random_bytes_named_bag(tmp_path, capsys, content, expected):
    path = tmp_path / "noise.bag"
    path.write_bytes(content)
    for call in (read_bag, bag_info):
        with pytest.raises(LogReadError) as err:
            call(path)
        assert str(path) in str(err.value) and expected in str(err.value)
    assert cli.main(["replay", str(path), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and expected in err and "codec" not in err


def test_a_truncated_bag_whose_connection_record_lacks_conn(bag, tmp_path):
    from gridnav.io.bag_salvage import scan_bag
    data = bytearray(bag.read_bytes())
    op = data.index(b"op=\x07")                      # the first connection record, in a chunk
    conn = data.index(b"conn=", op)
    data[conn:conn + 5] = b"cXnn="
    crafted = tmp_path / "crafted.bag"
    crafted.write_bytes(bytes(data[: len(data) // 2]))
    scan = scan_bag(crafted)                          # used to raise KeyError: 'conn'
    assert not scan["complete"] and scan["messages"] == {}
    with pytest.raises(LogReadError, match="truncated or corrupt"):
        read_bag(crafted)
    whole = tmp_path / "whole.bag"                    # not truncated: the scan names the field
    whole.write_bytes(bytes(data))
    scan = scan_bag(whole)
    assert not scan["complete"] and "conn" in scan["problem"]


def test_a_csv_field_over_the_csv_limit_names_file_and_line(tmp_path, capsys):
    dvl = _csv_pair(tmp_path, dvl="time,vx,vy,vz\n0,0.1,0,0\n0.1,\"" + "x" * 200_000 + "\",0,0\n")
    with pytest.raises(LogReadError) as err:
        load_log(dvl)
    assert str(dvl) in str(err.value) and "line 3" in str(err.value) and "field larger" in str(err.value)
    assert cli.main(["replay", str(dvl), "-o", str(tmp_path / "o"), "-q"]) == 2
    assert str(dvl) in capsys.readouterr().err


def test_a_non_utf8_csv_names_file_line_and_byte(tmp_path):
    ahrs = "time,yaw\n0,0\n0.1,0\n".encode() + "0.2,0.0 \u00b0\n".encode("latin-1")
    dvl = _csv_pair(tmp_path, ahrs=ahrs)
    with pytest.raises(LogReadError) as err:
        load_log(dvl)
    text = str(err.value)
    assert "r_ahrs.csv" in text and "line 4" in text and "0xb0" in text and "UTF-8" in text


def test_a_non_utf8_toml_names_the_file(tmp_path, capsys):
    mapping = tmp_path / "latin.toml"
    mapping.write_bytes('name = "caf\u00e9"\n'.encode("latin-1"))
    dvl = _csv_pair(tmp_path / "logs")
    assert cli.main(["replay", str(dvl), "--csv-mapping", str(mapping), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert str(mapping) in err and "not UTF-8" in err


@pytest.mark.skipif(os.name != "posix", reason="byte file names")
def test_a_file_name_with_a_non_utf8_byte(bag, tmp_path, capsys):
    folder = os.path.join(os.fsencode(tmp_path), b"logs")
    os.makedirs(folder)
    shutil.copyfile(bag, os.path.join(folder, b"r\xff.bag"))
    out = tmp_path / "out"
    assert cli.main(["replay", os.fsdecode(folder), "-o", str(out)] + FAST) == 0
    printed = capsys.readouterr().out
    assert "r\\xff.bag -> r_xff" in printed
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics) == ["r_xff"]
    assert (out / "r_xff_trajectories.png").read_bytes()[:4] == b"\x89PNG"
    assert "r\\xff.bag" in (out / "report.md").read_text(encoding="utf-8")


# --- units a user gets wrong ------------------------------------------------------------------

def _deg_heading_rows(n=300):
    t = np.arange(n) * 0.05
    yaw = (np.arange(n) * 3.0 + 170.0 + 180.0) % 360.0 - 180.0   # turning, wraps at +-180 deg
    return "time,yaw\n" + "".join(f"{a:.3f},{b:.3f}\n" for a, b in zip(t, yaw))


def test_a_heading_in_degrees_under_a_radian_mapping(tmp_path, capsys):
    dvl = _csv_pair(tmp_path, dvl="time,vx,vy,vz\n" + "".join(f"{0.1 * i:.1f},0.2,0,0\n" for i in range(100)),
                    ahrs=_deg_heading_rows())
    with pytest.raises(LogReadError) as err:
        load_log(dvl)
    text = str(err.value)
    assert "r_ahrs.csv" in text and "column 'yaw'" in text and "likely in degrees" in text
    assert 'unit = "deg"' in text
    deg = tmp_path / "deg.toml"
    deg.write_text('[heading]\nunit = "deg"\n')
    assert len(load_log(dvl, mapping=str(deg)).imu) == 300


def test_an_unwrapped_radian_yaw_beyond_two_pi_is_a_warning(tmp_path):
    t = np.arange(400) * 0.05
    dvl = _csv_pair(tmp_path, dvl="time,vx,vy,vz\n" + "".join(f"{0.1 * i:.1f},0.2,0,0\n" for i in range(200)),
                    ahrs="time,yaw\n" + "".join(f"{a:.3f},{0.05 * i:.4f}\n" for i, a in enumerate(t)))
    log = load_log(dvl)
    assert any("exceed 2 pi" in w and "unwrapped" in w for w in log.report["warnings"])


@pytest.mark.parametrize("times, unit, expected", [
    (1745022366980 + 100 * np.arange(50), "s", "likely in 'ms'"),        # ms since the epoch
    (1745022366.98 + 0.1 * np.arange(50), "ms", "likely in 's'"),        # s read as ms: 10 kHz+
    (1745022366.98e9 + 1e8 * np.arange(50), "us", "likely in 'ns'"),
])
def test_time_in_the_wrong_unit_is_refused_naming_the_likely_one(tmp_path, times, unit, expected):
    rows = "".join(f"{t:.3f},0.1,0,0\n" for t in times)
    dvl = _csv_pair(tmp_path, dvl="time,vx,vy,vz\n" + rows)
    mapping = tmp_path / "m.toml"
    mapping.write_text(f'[dvl]\ntime_unit = "{unit}"\n')
    with pytest.raises(LogReadError) as err:
        load_log(dvl, mapping=str(mapping))
    assert "r_dvl.csv" in str(err.value) and "column 'time'" in str(err.value)
    assert expected in str(err.value)


def test_relative_milliseconds_read_as_seconds_are_a_warning(tmp_path):
    dvl = _csv_pair(tmp_path, dvl="time,vx,vy,vz\n" + "".join(f"{100 * i},0.1,0,0\n" for i in range(50)),
                    ahrs="time,yaw\n" + "".join(f"{20 * i},0\n" for i in range(260)))
    log = load_log(dvl)
    warnings = log.report["warnings"]
    assert any("r_dvl.csv" in w and "implausibly slow" in w and "likely in 'ms'" in w for w in warnings)


# --- the command line ---------------------------------------------------------------------------

@pytest.mark.parametrize("argv", [["replay", "x.bag"], ["simulate", "circle"], ["demo"]])
def test_an_empty_output_folder_name_is_refused(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    assert cli.main(argv + ["-o", "", "-q"]) == 2
    assert "-o/--output" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_an_output_folder_of_someone_elses_files_is_refused(bag, tmp_path, capsys):
    mine = tmp_path / "bags"
    shutil.copytree(bag.parent, mine)
    assert cli.main(["replay", str(mine / "run.bag"), "-o", str(mine)] + FAST) == 2
    assert "holds the input" in capsys.readouterr().err
    assert cli.main(["replay", str(bag), "-o", str(mine)] + FAST) == 2
    assert "holds files gridnav did not write (run.bag" in capsys.readouterr().err
    assert (mine / "run.bag").read_bytes() == bag.read_bytes()


def test_info_quotes_paths_in_the_command_it_suggests(bag, tmp_path, capsys):
    import shlex
    odd = tmp_path / "my logs" / "run 1;rm.bag"
    odd.parent.mkdir()
    shutil.copyfile(bag, odd)
    assert cli.main(["info", str(odd)]) == 0
    line = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("suggested:")][0]
    words = shlex.split(line.split("suggested: ", 1)[1])
    assert words[:3] == ["gridnav", "replay", str(odd)] and words[4] == "out/run 1;rm"
    csv = _csv_pair(tmp_path / "csv logs")
    assert cli.main(["info", str(csv)]) == 0
    line = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("suggested:")][0]
    assert shlex.split(line.split("suggested: ", 1)[1])[2] == str(csv)
