"""DVL velocities in another unit, and two sensors on one topic (issue 15, items 4 and 6).

Hostile logs: the RoboSub pool log with its velocities in cm/s or mm/s under an m/s mapping, a
simulated bag whose every DVL sample exceeds max_speed_mps, and simulated bags with a second IMU
(90 deg off) or DVL interleaved on the same topic, 5 ms after the first, with another frame id
or the same one."""
from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gridnav.io import LogReadError, load_log, read_bag, read_csv_log, write_bag
from gridnav.io.velocity_units import likely_units, speed_limit_findings
from gridnav.pipeline import EstimatorConfig, run_log
from gridnav.sim import load_scenario, simulate

POOL = Path("/work/shared/data/robosub_pool")
needs_pool = pytest.mark.skipif(not (POOL / "night1_dvl.csv").exists(), reason="pool logs not present")


def _scaled_pool(folder: Path, factor: float) -> Path:
    """night1 with its DVL velocity columns multiplied by factor (m/s written as cm/s: 100)."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(POOL / "night1_dvl.csv", newline="") as src, open(folder / "night1_dvl.csv", "w", newline="") as dst:
        rows = csv.reader(src)
        out = csv.writer(dst)
        out.writerow(next(rows))
        for row in rows:
            out.writerow([row[0]] + [repr(float(x) * factor) for x in row[1:]])
    (folder / "night1_ahrs.csv").write_bytes((POOL / "night1_ahrs.csv").read_bytes())
    return folder / "night1_dvl.csv"


# --- item 4: DVL unit errors --------------------------------------------------------------------

@needs_pool
def test_pool_log_in_cm_per_s_warns_naming_cm_and_strict_exits_3(tmp_path):
    dvl = _scaled_pool(tmp_path / "cm", 100.0)
    cmd = [sys.executable, "-m", "gridnav.cli", "replay", str(dvl), "--csv-mapping", "robosub_pool",
           "-o", str(tmp_path / "out"), "--strict", "-q", "--param", "settle_steps=50"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 3, proc.stderr
    assert "207 of 722 valid DVL samples (28.7 %) are faster than max_speed_mps = 5 m/s" in proc.stderr
    assert "more likely in cm/s" in proc.stderr
    # The unchanged log gives no such warning.
    speeds_ok = load_log(POOL / "night1_dvl.csv", mapping="robosub_pool")
    assert speed_limit_findings(speeds_ok.dvl.v_body, speeds_ok.dvl.valid, 5.0, "night1") == (None, [])


@needs_pool
@pytest.mark.parametrize("factor, unit", [(1000.0, "cm/s"), (1e4, "mm/s")])
def test_csv_speeds_beyond_any_dvl_are_refused_naming_the_unit(tmp_path, factor, unit):
    dvl = _scaled_pool(tmp_path / "x", factor)
    with pytest.raises(LogReadError) as err:
        read_csv_log(dvl, dvl.with_name("night1_ahrs.csv"), "robosub_pool")
    text = str(err.value)
    assert "median horizontal DVL speed is" in text and f"more likely in {unit}" in text
    assert "velocity_unit" in text and str(dvl) in text


@needs_pool
def test_the_knots_unit_reads_a_log_in_knots(tmp_path):
    dvl = _scaled_pool(tmp_path / "kn", 1 / 0.514444)
    base = load_log(POOL / "night1_dvl.csv", mapping="robosub_pool")
    from gridnav.io import load_mapping
    import dataclasses
    knots = dataclasses.replace(load_mapping("robosub_pool"), velocity_unit="knots")
    log = read_csv_log(dvl, dvl.with_name("night1_ahrs.csv"), knots)
    np.testing.assert_allclose(log.dvl.v_body, base.dvl.v_body, rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="module")
def sim_log():
    return simulate(load_scenario("circle", {"duration_s": 12}), seed=5)


def test_a_bag_in_mm_per_s_is_refused_naming_the_unit(sim_log, tmp_path):
    log = sim_log.shifted(0.0)
    log.dvl.v_body = log.dvl.v_body * 1000.0
    log.dvl.cov = log.dvl.cov * 1e6
    path = write_bag(log, tmp_path / "mm.bag")
    with pytest.raises(LogReadError) as err:
        read_bag(path)
    text = str(err.value)
    assert text.startswith(f"{path}: DVL topic /dvl/twist: the median horizontal DVL speed is")
    assert "more likely in cm/s (then median 2." in text and "or mm/s (then median 0.2" in text
    assert "DVL driver" in text


def test_every_sample_over_max_speed_is_an_error_not_a_still_track(sim_log, tmp_path):
    path = write_bag(sim_log, tmp_path / "slow_limit.bag")
    log = read_bag(path)
    speeds = np.hypot(log.dvl.v_body[:, 0], log.dvl.v_body[:, 1])
    limit = 0.5 * float(np.min(speeds[log.dvl.valid]))
    with pytest.raises(ValueError, match=r"\(100\.0 %\) are faster than max_speed_mps = .*not move at all"):
        run_log(log, EstimatorConfig(max_speed_mps=limit, settle_steps=50))
    # The CLI fails the log with the same message (exit 2: nothing replayed), writing nothing.
    cmd = [sys.executable, "-m", "gridnav.cli", "replay", str(path), "-o", str(tmp_path / "out"), "-q",
           "--param", f"max_speed_mps={limit!r}", "--param", "settle_steps=50"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "max_speed_mps" in proc.stderr and "too low" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_likely_units_names_the_largest_plausible_unit():
    rng = np.random.default_rng(0)
    true = np.abs(rng.normal(0.4, 0.2, 500))
    assert [u for u, _, _ in likely_units(true * 100, 5.0)] == ["cm/s", "mm/s"]
    assert [u for u, _, _ in likely_units(true * 10, 5.0)] == ["knots", "cm/s"]  # (not mm/s: 4 mm/s)
    assert [u for u, _, _ in likely_units(true * 10, 2.0)] == ["cm/s"]
    assert [u for u, _, _ in likely_units(true / 0.514444, 0.9)] == ["knots"]
    assert likely_units(true, 5.0)[0][0] == "knots"  # (the findings only ask when samples are over)
    assert likely_units(np.full(10, 0.02), 0.01) == []  # none is a moving vehicle: the limit is low


# --- item 6: two sensors on one topic ------------------------------------------------------------

def _two_sensors(src: Path, dst: Path, topic: str, frame_id: str, change) -> Path:
    """Copy a bag, adding after each message of `topic` a second one 5 ms later with frame id
    `frame_id` and its content changed by change(msg)."""
    from rosbags.rosbag1 import Reader, Writer
    from gridnav.io.bag_types import make_typestore
    store = make_typestore()
    with Reader(src) as reader, Writer(dst) as writer:
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=store) for c in reader.connections}
        for conn, t_ns, data in reader.messages():
            writer.write(conns[conn.id], t_ns, data)
            if conn.topic == topic:
                msg = store.deserialize_ros1(data, conn.msgtype)
                ns = msg.header.stamp.sec * 10 ** 9 + msg.header.stamp.nanosec + 5_000_000
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 10 ** 9)
                msg.header.frame_id = frame_id
                change(msg)
                writer.write(conns[conn.id], t_ns + 5_000_000, store.serialize_ros1(msg, conn.msgtype))
    return dst


def _turn_90(msg) -> None:
    o = msg.orientation  # q' = qz(90 deg) * q
    c = s = math.sqrt(0.5)
    o.x, o.y, o.z, o.w = c * o.x - s * o.y, c * o.y + s * o.x, c * o.z + s * o.w, c * o.w - s * o.z


def _dvl_turn_90(msg) -> None:
    lin = msg.twist.twist.linear
    lin.x, lin.y = -lin.y, lin.x


@pytest.fixture(scope="module")
def good_bag(sim_log, tmp_path_factory):
    return write_bag(sim_log.shifted(1000.0), tmp_path_factory.mktemp("two") / "good.bag")


def test_two_imus_with_frame_ids_are_refused_and_one_can_be_picked(good_bag, tmp_path):
    bag = _two_sensors(good_bag, tmp_path / "imu2.bag", "/imu/data", "imu2_link", _turn_90)
    with pytest.raises(LogReadError) as err:
        read_bag(bag)
    text = str(err.value)
    assert "IMU topic /imu/data" in text and "'imu_link'" in text and "'imu2_link'" in text
    assert "--imu-frame-id" in text
    base = read_bag(good_bag)
    for frame, turn in (("imu_link", 0.0), ("imu2_link", math.pi / 2)):
        log = read_bag(bag, imu_frame_id=frame)
        assert len(log.imu) == len(base.imu)
        assert log.report["imu_other_frame_ids_skipped"] == len(base.imu)
        np.testing.assert_allclose(np.angle(np.exp(1j * (log.imu.yaw - base.imu.yaw - turn))), 0, atol=1e-9)
    with pytest.raises(LogReadError, match=r"no sample with frame id 'imu3' \(--imu-frame-id\).*'imu2_link'"):
        read_bag(bag, imu_frame_id="imu3")


def test_two_imus_with_one_frame_id_are_refused_by_their_values(good_bag, tmp_path):
    bag = _two_sensors(good_bag, tmp_path / "imu_same.bag", "/imu/data", "imu_link", _turn_90)
    with pytest.raises(LogReadError) as err:
        read_bag(bag)
    text = str(err.value)
    assert "IMU topic /imu/data: the heading alternates between two sources" in text
    assert "even and odd samples 90 deg apart" in text and "frame id 'imu_link'" in text


def test_two_dvls_on_one_topic_are_refused_and_one_can_be_picked(good_bag, tmp_path):
    bag = _two_sensors(good_bag, tmp_path / "dvl2.bag", "/dvl/twist", "dvl2_link", lambda msg: None)
    with pytest.raises(LogReadError, match=r"DVL topic /dvl/twist: samples from 2 sources.*'dvl_link'.*"
                                           r"'dvl2_link'.*--dvl-frame-id"):
        read_bag(bag)
    log = read_bag(bag, dvl_frame_id="dvl_link")
    base = read_bag(good_bag)
    np.testing.assert_array_equal(log.dvl.t, base.dvl.t)
    assert log.report["dvl_gaps"] == base.report["dvl_gaps"]
    same = _two_sensors(good_bag, tmp_path / "dvl_same.bag", "/dvl/twist", "dvl_link", _dvl_turn_90)
    with pytest.raises(LogReadError, match="horizontal velocity alternates between two sources"):
        read_bag(same)
    # Two DVLs that agree, with one frame id: a warning (not 120 spurious gaps without a word).
    agree = read_bag(_two_sensors(good_bag, tmp_path / "dvl_agree.bag", "/dvl/twist", "dvl_link", lambda m: None))
    assert len(agree.report["dvl_gaps"]) > 100
    assert any("DVL topic /dvl/twist: the intervals between samples alternate between 5 ms and 95 ms" in w
               and "reported as a gap" in w for w in agree.report["warnings"])
    assert not any("alternate" in w for w in base.report["warnings"])


def test_the_cli_picks_one_imu_by_frame_id(good_bag, tmp_path):
    bag = _two_sensors(good_bag, tmp_path / "imu2.bag", "/imu/data", "imu2_link", _turn_90)
    base = [sys.executable, "-m", "gridnav.cli", "replay", str(bag), "-q", "--param", "settle_steps=50"]
    proc = subprocess.run(base + ["-o", str(tmp_path / "a")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and "--imu-frame-id" in proc.stderr
    proc = subprocess.run(base + ["-o", str(tmp_path / "b"), "--imu-frame-id", "imu_link"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr


def test_a_csv_heading_file_of_two_interleaved_sensors_is_refused(tmp_path):
    t = 1000.0 + np.arange(400) * 0.01
    yaw = 0.1 * np.sin(t)
    yaw[1::2] += math.pi / 2
    with open(tmp_path / "r_ahrs.csv", "w") as f:
        f.write("time,yaw\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, yaw)))
    td = 1000.0 + np.arange(40) * 0.1
    with open(tmp_path / "r_dvl.csv", "w") as f:
        f.write("time,vx,vy,vz\n" + "".join(f"{float(a)!r},0.3,0.0,0.0\n" for a in td))
    with pytest.raises(LogReadError, match="heading file .*r_ahrs.csv: the heading alternates between two sources"
                                           ".*90 deg apart\\): two sensors interleaved in one file.*a file of its own"):
        load_log(tmp_path / "r_dvl.csv")
    # One smooth sensor (a fast turn) and a noisy one pass.
    for clean in (np.unwrap(0.2 * (t - 1000.0) * 20), np.random.default_rng(1).normal(0, 0.05, t.size)):
        wrapped = np.angle(np.exp(1j * clean))
        with open(tmp_path / "r_ahrs.csv", "w") as f:
            f.write("time,yaw\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, wrapped)))
        assert len(load_log(tmp_path / "r_dvl.csv").imu) == t.size


def test_a_csv_source_column_refuses_two_sensors_and_picks_one(tmp_path):
    import dataclasses
    from gridnav.io import CsvMapping
    t = 1000.0 + np.arange(200) * 0.01
    rows = [(float(a), 0.1 * math.sin(a) + (math.pi / 2 if k % 2 else 0.0), "imu_b" if k % 2 else "imu_a")
            for k, a in enumerate(t)]
    with open(tmp_path / "r_ahrs.csv", "w") as f:
        f.write("time,yaw,sensor\n" + "".join(f"{a!r},{b!r},{c}\n" for a, b, c in rows))
    with open(tmp_path / "r_dvl.csv", "w") as f:
        f.write("time,vx,vy,vz\n" + "".join(f"{1000.0 + 0.1 * k!r},0.3,0.0,0.0\n" for k in range(20)))
    mapping = CsvMapping(heading_source_column="sensor")
    with pytest.raises(LogReadError, match=r"heading file .*r_ahrs.csv: samples from 2 sources, told apart by "
                                           r"their column 'sensor': 'imu_a' \(100 samples\), 'imu_b' \(100 "
                                           r"samples\).*source = \"ID\" in the mapping's \[heading\] section"):
        read_csv_log(tmp_path / "r_dvl.csv", tmp_path / "r_ahrs.csv", mapping)
    log = read_csv_log(tmp_path / "r_dvl.csv", tmp_path / "r_ahrs.csv",
                       dataclasses.replace(mapping, heading_source="imu_b"))
    assert len(log.imu) == 100 and log.report["heading_other_sources_skipped"] == 100
    np.testing.assert_allclose(log.imu.yaw, [b for _, b, c in rows if c == "imu_b"], atol=1e-12)
    with pytest.raises(LogReadError, match=r"no sample with source \('sensor'\) 'imu_c' \(\[heading\] source\)"):
        read_csv_log(tmp_path / "r_dvl.csv", tmp_path / "r_ahrs.csv",
                     dataclasses.replace(mapping, heading_source="imu_c"))
    with pytest.raises(ValueError, match=r"\[dvl\] source \('x'\) .* source_column, which is not set"):
        CsvMapping(dvl_source="x")


def test_a_csv_source_column_counts_stay_right_beside_a_depth_file(tmp_path):
    # The depth file's own skip count once replaced the per-source counts (a TypeError on report).
    from gridnav.io import CsvMapping
    t = 1000.0 + np.arange(200) * 0.01
    with open(tmp_path / "r_ahrs.csv", "w") as f:
        f.write("time,yaw,sensor\n" + "".join(f"{float(a)!r},0.1,{'imu_b' if k % 2 else 'imu_a'}\n"
                                               for k, a in enumerate(t)))
    with open(tmp_path / "r_dvl.csv", "w") as f:
        f.write("time,vx,vy,vz\n" + "".join(f"{1000.0 + 0.1 * k!r},0.3,0.0,0.0\n" for k in range(20)))
    with open(tmp_path / "r_depth.csv", "w") as f:
        f.write("time,depth\n" + "".join(f"{1000.0 + 0.1 * k!r},{'nan' if k == 3 else '2.0'}\n" for k in range(20)))
    mapping = CsvMapping(heading_source_column="sensor", heading_source="imu_a")
    log = read_csv_log(tmp_path / "r_dvl.csv", tmp_path / "r_ahrs.csv", mapping, depth_csv=tmp_path / "r_depth.csv")
    assert log.report["heading_other_sources_skipped"] == 100
    assert len(log.depth) == 19
    assert any("1 depth rows had a non-finite depth" in n for n in log.report["notes"])
