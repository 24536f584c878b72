"""ROS 2 bags (gridnav.io.rosbag2): rosbag2 folders and lone files, sqlite3 and MCAP storage,
read through the ROS 1 path; a ROS 2 replay equals the ROS 1 replay of the same log."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from gridnav import cli
from gridnav.experiment import evaluate
from gridnav.io import LogReadError, bag_info, load_log, read_bag, write_bag
from gridnav.io.bag_types import make_typestore
from gridnav.io.bag_writer import _rosbag2_writer, write_rosbag2
from gridnav.io.rosbag2 import is_rosbag2
from gridnav.sim import load_scenario, simulate

T0 = 1745022366.0  # UNIX times, as a real recording has
FAST = ["-q", "--param", "settle_steps=50"]


def _mcap_writable() -> bool:
    from rosbags.rosbag2 import enums
    return hasattr(getattr(enums, "StoragePlugin", None), "MCAP")


STORAGES = ["sqlite3", pytest.param("mcap", marks=pytest.mark.skipif(
    not _mcap_writable(), reason="the installed rosbags cannot write MCAP rosbag2 storage"))]
SUFFIX = {"sqlite3": ".db3", "mcap": ".mcap"}


@pytest.fixture(scope="module")
def sim_log():
    log = simulate(load_scenario("circle", {"duration_s": 20}), seed=7)
    for series in (log.dvl, log.imu, log.truth):
        series.t = series.t + T0
    return log


@pytest.fixture(scope="module")
def bags(sim_log, tmp_path_factory):
    """{"ros1": the .bag, "sqlite3": rosbag2 folder, "mcap": rosbag2 folder (if writable)}."""
    d = tmp_path_factory.mktemp("ros2")
    out = {"ros1": write_bag(sim_log, d / "run.bag")}
    out["sqlite3"] = write_rosbag2(sim_log, d / "run_db3", storage="sqlite3")
    if _mcap_writable():
        out["mcap"] = write_rosbag2(sim_log, d / "run_mcap", storage="mcap")
    return out


def _same_log(a, b):
    for part in ("dvl", "imu", "truth"):
        x, y = getattr(a, part), getattr(b, part)
        for name in x.__dataclass_fields__:
            u, v = getattr(x, name), getattr(y, name)
            if isinstance(u, np.ndarray):
                assert np.array_equal(u, v, equal_nan=True), f"{part}.{name}"


# --- writing ---------------------------------------------------------------------------------

@pytest.mark.parametrize("storage", STORAGES)
def test_written_bag_is_a_rosbag2_folder_with_ros2_type_names(bags, storage):
    from rosbags.rosbag2 import Reader
    folder = bags[storage]
    assert is_rosbag2(folder)
    assert sorted(p.suffix for p in folder.iterdir()) == sorted([".yaml", SUFFIX[storage]])
    with Reader(folder) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert all(c.msgdef.data for c in reader.connections)  # definitions travel with the bag
    assert types == {"/dvl/twist": "geometry_msgs/msg/TwistWithCovarianceStamped",
                     "/dvl/data": "waterlinked_a50_ros_driver/msg/DVL",
                     "/imu/data": "sensor_msgs/msg/Imu",
                     "/ground_truth/odom": "nav_msgs/msg/Odometry"}
    store = make_typestore(ros2=True)
    with Reader(folder) as reader:
        conn = next(c for c in reader.connections if c.topic == "/dvl/twist")
        conn_, _, data = next(reader.messages(connections=[conn]))
        msg = store.deserialize_cdr(data, conn.msgtype)
    assert not hasattr(msg.header, "seq") and msg.header.frame_id == "dvl_link"


def test_write_rosbag2_refuses_what_it_cannot_write(sim_log, tmp_path):
    with pytest.raises(ValueError, match="storage must be one of sqlite3, mcap"):
        write_rosbag2(sim_log, tmp_path / "x", storage="bag")
    path = write_rosbag2(sim_log, tmp_path / "x")
    with pytest.raises(FileExistsError, match="write_rosbag2"):
        write_rosbag2(sim_log, path)
    write_rosbag2(sim_log, path, overwrite=True)      # replaced as a whole
    assert is_rosbag2(path) and [p.name for p in tmp_path.iterdir()] == ["x"]
    (path / "notes.txt").write_text("mine")
    with pytest.raises(FileExistsError, match=r"more than a ROS 2 bag \(notes.txt\)"):
        write_rosbag2(sim_log, path, overwrite=True)  # someone else's files: never deleted
    assert (path / "notes.txt").read_text() == "mine" and is_rosbag2(path)


def test_an_old_rosbags_writer_without_storage_plugins_gives_a_clear_error(tmp_path):
    class OldWriter:  # rosbags before storage plugins: Writer(path) only
        def __init__(self, path):
            self.path = path
    assert isinstance(_rosbag2_writer(OldWriter, tmp_path / "a", "sqlite3"), OldWriter)
    with pytest.raises(ValueError, match="cannot write mcap rosbag2 storage"):
        _rosbag2_writer(OldWriter, tmp_path / "b", "mcap")


# --- reading: the same log as the ROS 1 bag ----------------------------------------------------

@pytest.mark.parametrize("storage", STORAGES)
def test_ros2_bag_reads_as_the_ros1_bag(bags, storage):
    ros1 = read_bag(bags["ros1"])
    ros2 = read_bag(bags[storage])
    _same_log(ros1, ros2)
    assert ros2.report["format"] == "rosbag2" and ros2.report["storage"] == storage
    assert ros1.report["format"] == "rosbag1"
    assert ros2.report["messages"] == ros1.report["messages"]
    assert ros2.report["dvl_topic"] == "/dvl/twist" and ros2.report["truth_topic"] == "/ground_truth/odom"
    a50 = read_bag(bags[storage], dvl_topic="dvl/data")               # the A50 message too
    _same_log(read_bag(bags["ros1"], dvl_topic="/dvl/data"), a50)
    assert a50.report["dvl_topic"] == "/dvl/data" and np.all(np.isfinite(a50.dvl.fom))
    _same_log(read_bag(bags["ros1"], use_receive_time=True),
              read_bag(bags[storage], use_receive_time=True))


@pytest.mark.parametrize("storage", STORAGES)
def test_ros2_replay_equals_the_ros1_replay(bags, storage, tmp_path):
    ros1 = evaluate(read_bag(bags["ros1"]))
    ros2 = evaluate(read_bag(bags[storage]))
    assert len(ros1.result.t) == len(ros2.result.t) > 100
    for key in ("grid_xy", "ekf_xy", "dr_xy"):
        diff = np.max(np.abs(getattr(ros1.result, key) - getattr(ros2.result, key)))
        assert diff <= 1e-9, (key, diff)
    # and through the command line: the same metrics and trajectory
    outs = {}
    for kind in ("ros1", storage):
        outs[kind] = tmp_path / kind
        assert cli.main(["replay", str(bags[kind]), "-o", str(outs[kind])] + FAST) == 0
    m1 = json.loads((outs["ros1"] / "metrics.json").read_text())
    m2 = json.loads((outs[storage] / "metrics.json").read_text())
    (e1,), (e2,) = m1.values(), m2.values()
    for est in ("grid", "ekf", "dead_reckoning"):
        assert e2[est]["rmse_m"] == pytest.approx(e1[est]["rmse_m"], abs=1e-9)
    t1 = np.loadtxt(outs["ros1"] / "trajectory.csv", delimiter=",", skiprows=1)
    t2 = np.loadtxt(outs[storage] / "trajectory.csv", delimiter=",", skiprows=1)
    assert t1.shape == t2.shape and np.max(np.abs(t1 - t2)) <= 1e-9
    summary = json.loads((outs[storage] / "summary.json").read_text())
    assert summary["reader"]["format"] == "rosbag2" and summary["reader"]["storage"] == storage


@pytest.mark.parametrize("storage", STORAGES)
def test_info_lists_a_ros2_bag(bags, storage, capsys):
    info = bag_info(bags[storage])
    ros1 = bag_info(bags["ros1"])
    assert info["format"] == "rosbag2" and info["storage"] == storage and ros1["format"] == "rosbag1"
    for key in ("start_s", "end_s", "message_count", "topics", "dvl_topic", "imu_topic", "truth_topic"):
        assert info[key] == ros1[key], key
    assert info["problems"] == []
    assert cli.main(["info", str(bags[storage])]) == 0
    out = capsys.readouterr().out
    assert '"format": "rosbag2"' in out and f"gridnav replay {bags[storage]}" in out


@pytest.mark.parametrize("storage", STORAGES)
def test_a_lone_storage_file_and_a_folder_without_metadata(bags, storage, tmp_path):
    ros1 = read_bag(bags["ros1"])
    lone = tmp_path / ("lone" + SUFFIX[storage])
    shutil.copy(next(p for p in bags[storage].iterdir() if p.suffix == SUFFIX[storage]), lone)
    assert is_rosbag2(lone)
    _same_log(ros1, load_log(lone))
    folder = tmp_path / "no_metadata"
    folder.mkdir()
    shutil.copy(lone, folder / lone.name)
    log = read_bag(folder)
    _same_log(ros1, log)
    assert any("has no metadata.yaml" in n for n in log.report["notes"])
    shutil.copy(lone, folder / ("second" + SUFFIX[storage]))
    with pytest.raises(LogReadError, match="metadata.yaml is missing and the folder holds 2 "
                                           "storage files") as err:
        read_bag(folder)
    assert str(folder) in str(err.value) and "ros2 bag reindex" in str(err.value)


def test_a_folder_of_ros2_bags_is_replayed_bag_by_bag(bags, tmp_path):
    folder = tmp_path / "recordings"
    folder.mkdir()
    shutil.copytree(bags["sqlite3"], folder / "a")
    shutil.copy(bags["ros1"], folder / "b.bag")
    out = tmp_path / "out"
    assert cli.main(["replay", str(folder), "-o", str(out)] + FAST) == 0
    assert set(json.loads((out / "metrics.json").read_text())) == {"a", "b"}


def test_the_water_linked_ros2_driver_topics(sim_log, tmp_path):
    """waterlinked_dvl_driver publishes marine_acoustic_msgs/Dvl (not read) and the same velocity as
    an Odometry twist on ~/odom (read); a bag with only the former gets a hint."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import get_types_from_msg
    store = make_typestore(ros2=True)
    store.register(get_types_from_msg("std_msgs/Header header\ngeometry_msgs/Vector3 velocity\n"
                                      "float64[9] velocity_covar\n", "marine_acoustic_msgs/msg/Dvl"))
    ty = store.types

    def write(path, with_odom):
        with _rosbag2_writer(Writer, path, "sqlite3") as writer:
            conns = {"dvl": writer.add_connection("/waterlinked_dvl_driver/velocity_report",
                                                  "marine_acoustic_msgs/msg/Dvl", typestore=store),
                     "imu": writer.add_connection("/imu/data", "sensor_msgs/msg/Imu", typestore=store)}
            if with_odom:
                conns["odom"] = writer.add_connection("/waterlinked_dvl_driver/odom",
                                                      "nav_msgs/msg/Odometry", typestore=store)
            for i in range(20):
                ns = 1_000_000_000 + i * 100_000_000
                hdr = ty["std_msgs/msg/Header"](stamp=ty["builtin_interfaces/msg/Time"](
                    sec=ns // 10 ** 9, nanosec=ns % 10 ** 9), frame_id="dvl")
                v = ty["geometry_msgs/msg/Vector3"](x=0.2, y=0.0, z=0.0)
                writer.write(conns["dvl"], ns, store.serialize_cdr(ty["marine_acoustic_msgs/msg/Dvl"](
                    header=hdr, velocity=v, velocity_covar=np.eye(3).reshape(9) * 1e-4),
                    "marine_acoustic_msgs/msg/Dvl"))
                q = ty["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
                writer.write(conns["imu"], ns, store.serialize_cdr(ty["sensor_msgs/msg/Imu"](
                    header=hdr, orientation=q, orientation_covariance=np.zeros(9),
                    angular_velocity=v, angular_velocity_covariance=np.zeros(9),
                    linear_acceleration=v, linear_acceleration_covariance=np.zeros(9)),
                    "sensor_msgs/msg/Imu"))
                if with_odom:
                    cov = np.zeros(36)
                    cov[[0, 7, 14]] = 1e-4
                    odom = ty["nav_msgs/msg/Odometry"](
                        header=hdr, child_frame_id="dvl",
                        pose=ty["geometry_msgs/msg/PoseWithCovariance"](
                            pose=ty["geometry_msgs/msg/Pose"](
                                position=ty["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                                orientation=q), covariance=np.zeros(36)),
                        twist=ty["geometry_msgs/msg/TwistWithCovariance"](
                            twist=ty["geometry_msgs/msg/Twist"](linear=v, angular=v), covariance=cov))
                    writer.write(conns["odom"], ns, store.serialize_cdr(odom, "nav_msgs/msg/Odometry"))
        return path

    with pytest.raises(LogReadError) as err:
        read_bag(write(tmp_path / "dvl_only", with_odom=False))
    assert "no DVL topic" in str(err.value) and "~/odom" in str(err.value)
    log = read_bag(write(tmp_path / "driver", with_odom=True))
    assert log.report["dvl_topic"] == "/waterlinked_dvl_driver/odom"
    assert np.allclose(log.dvl.v_body[:, 0], 0.2) and np.allclose(log.dvl.cov[:, 0, 0], 1e-4)


# --- damaged bags: the folder and the problem are named ------------------------------------------

def _storage(folder: Path) -> Path:
    return next(p for p in folder.iterdir() if p.suffix in (".db3", ".mcap"))


def _truncate(folder, fraction):
    f = _storage(folder)
    f.write_bytes(f.read_bytes()[: int(f.stat().st_size * fraction)])


DAMAGE = {
    "empty metadata": (lambda f: (f / "metadata.yaml").write_text(""), "metadata.yaml is empty"),
    "bad metadata": (lambda f: (f / "metadata.yaml").write_text("a: [1,\n"),
                     "metadata.yaml is damaged or not rosbag2 metadata"),
    "missing storage": (lambda f: _storage(f).unlink(), "a storage file named in metadata.yaml is missing"),
    "empty storage": (lambda f: _truncate(f, 0), "a storage file is empty"),
    "truncated storage": (lambda f: _truncate(f, 0.5), "looks truncated or corrupt"),
    "unknown plugin": (lambda f: (f / "metadata.yaml").write_text(
        (f / "metadata.yaml").read_text().replace("storage_identifier: sqlite3", "storage_identifier: zarr")
        .replace("storage_identifier: mcap", "storage_identifier: zarr")),
        "its storage plugin 'zarr' cannot be read by the installed rosbags"),
}


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_a_damaged_ros2_bag_names_the_folder_and_the_problem(bags, storage, damage, tmp_path, capsys):
    folder = tmp_path / "damaged"
    shutil.copytree(bags[storage], folder)
    spoil, expected = DAMAGE[damage]
    spoil(folder)
    for call in (read_bag, bag_info, load_log):
        with pytest.raises(LogReadError) as err:
            call(folder)
        assert str(folder) in str(err.value) and expected in str(err.value), str(err.value)
        assert "\n" not in str(err.value)
    assert cli.main(["replay", str(folder), "-o", str(tmp_path / "o"), "-q"]) == 2
    err = capsys.readouterr().err
    assert expected in err
    assert cli.main(["info", str(folder)]) == 2
    assert expected in capsys.readouterr().err
    if damage == "truncated storage":
        assert ("mcap recover" if storage == "mcap" else ".recover") in str(err)


def test_a_ros2_storage_file_named_bag_says_what_to_do(bags, tmp_path):
    path = tmp_path / "really_sqlite.bag"
    shutil.copy(_storage(bags["sqlite3"]), path)
    with pytest.raises(LogReadError, match=r"SQLite file \(a ROS 2 .db3 bag\?\).*rename it to .db3"):
        read_bag(path)


@pytest.mark.skipif(not _mcap_writable(), reason="the installed rosbags cannot write MCAP rosbag2 storage")
def test_an_mcap_with_64_kib_zeroed_mid_file_is_an_error_naming_what_was_read(tmp_path, capsys):
    # As reproduced (a shorter run): the zeroed 64 KiB fall inside chunks the reader skips silently.
    log = simulate(load_scenario("circle", {"duration_s": 50}), seed=3)
    folder = write_rosbag2(log.shifted(1000.0), tmp_path / "zeroed", storage="mcap")
    storage = _storage(folder)
    data = bytearray(storage.read_bytes())
    mid = len(data) // 2
    data[mid:mid + 65536] = bytes(65536)
    storage.write_bytes(bytes(data))
    with pytest.raises(LogReadError, match="fewer messages than metadata.yaml counts") as err:
        read_bag(folder)
    text = str(err.value)
    assert str(folder) in text and "/dvl/twist: " in text and " missing)" in text and "read: " in text, text
    assert cli.main(["replay", str(folder), "-o", str(tmp_path / "o")] + FAST) == 2
    assert "fewer messages than metadata.yaml counts" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("storage", STORAGES)
def test_metadata_counts_are_compared_with_the_messages_read(bags, storage, tmp_path):
    import yaml
    folder = tmp_path / "edited"
    shutil.copytree(bags[storage], folder)
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())
    entries = meta["rosbag2_bagfile_information"]["topics_with_message_count"]
    dvl = [e for e in entries if e["topic_metadata"]["name"] == "/dvl/twist"][0]
    n = dvl["message_count"]
    dvl["message_count"] = n + 7  # the storage lost 7 messages
    (folder / "metadata.yaml").write_text(yaml.safe_dump(meta))
    with pytest.raises(LogReadError, match=rf"/dvl/twist: {n} of {n + 7} \(7 missing\)"):
        read_bag(folder)
    dvl["message_count"] = n - 3  # metadata.yaml out of date: a warning (--strict: exit 3)
    (folder / "metadata.yaml").write_text(yaml.safe_dump(meta))
    log = read_bag(folder)
    assert any(f"/dvl/twist: {n}, listed {n - 3}" in w for w in log.report["warnings"]), log.report["warnings"]
