"""Reading absolute position fixes and depth (issue 9, items 1 and 2): bags (NavSatFix, poses,
points, odometry; FluidPressure, Float64, pose z) and CSV files, with their report counts, the
frames layer (a NED fix converted) and clear errors."""
import math

import numpy as np
import pytest
from rosbags.rosbag1 import Writer

from gridnav.io import LogReadError, bag_info, load_log, read_bag, write_bag
from gridnav.io.bag import convert_depth_fields, convert_fix_fields
from gridnav.io.bag_types import make_typestore
from gridnav.io.frames import FrameConfig
from gridnav.io.geodesy import geodetic_to_local_enu
from gridnav.io.pressure import GRAVITY_M_S2
from gridnav.io import rosmsg
from gridnav.io.rosmsg import seconds_to_ns
from gridnav.sim import load_scenario, simulate

T0 = 1745022366.0
STORE = make_typestore()
TY = STORE.types
POOL = __import__("pathlib").Path("/work/shared/data/robosub_pool")


# --- message builders ------------------------------------------------------------------------

def header(t, frame="odom"):
    sec, nsec = divmod(seconds_to_ns(t), 10 ** 9)
    return TY["std_msgs/msg/Header"](seq=0, stamp=TY["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec),
                                     frame_id=frame)


def vec(x, y, z):
    return TY["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))


def point(x, y, z):
    return TY["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))


def pose(p):
    return TY["geometry_msgs/msg/Pose"](position=point(*p), orientation=TY["geometry_msgs/msg/Quaternion"](
        x=0.0, y=0.0, z=0.0, w=1.0))


def pose_cov(t, p, cov3=None):
    cov = np.zeros((6, 6))
    if cov3 is not None:
        cov[:3, :3] = cov3
    return TY["geometry_msgs/msg/PoseWithCovarianceStamped"](
        header=header(t), pose=TY["geometry_msgs/msg/PoseWithCovariance"](pose=pose(p), covariance=cov.reshape(36)))


def pose_stamped(t, p):
    return TY["geometry_msgs/msg/PoseStamped"](header=header(t), pose=pose(p))


def point_stamped(t, p):
    return TY["geometry_msgs/msg/PointStamped"](header=header(t), point=point(*p))


def odometry(t, p, cov3):
    cov = np.zeros((6, 6))
    cov[:3, :3] = cov3
    return TY["nav_msgs/msg/Odometry"](
        header=header(t), child_frame_id="base_link",
        pose=TY["geometry_msgs/msg/PoseWithCovariance"](pose=pose(p), covariance=cov.reshape(36)),
        twist=TY["geometry_msgs/msg/TwistWithCovariance"](
            twist=TY["geometry_msgs/msg/Twist"](linear=vec(0, 0, 0), angular=vec(0, 0, 0)),
            covariance=np.zeros(36)))


def navsat(t, lat, lon, alt=0.0, status=0, cov=None, cov_type=0):
    return TY["sensor_msgs/msg/NavSatFix"](
        header=header(t, "gps"), status=TY["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=lat, longitude=lon, altitude=alt,
        position_covariance=np.zeros(9) if cov is None else np.asarray(cov, float).reshape(9),
        position_covariance_type=cov_type)


def fluid_pressure(t, pa, var=0.0):
    return TY["sensor_msgs/msg/FluidPressure"](header=header(t, "pressure"), fluid_pressure=float(pa),
                                               variance=float(var))


def float64(value):
    return TY["std_msgs/msg/Float64"](data=float(value))


def twist(t, v):
    return TY["geometry_msgs/msg/TwistStamped"](header=header(t, "dvl_link"), twist=TY["geometry_msgs/msg/Twist"](
        linear=vec(*v), angular=vec(0, 0, 0)))


def imu(t):
    acc = np.zeros(9)
    acc[0] = -1
    return TY["sensor_msgs/msg/Imu"](
        header=header(t, "imu_link"), orientation=TY["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=np.zeros(9), angular_velocity=vec(0, 0, 0), angular_velocity_covariance=np.zeros(9),
        linear_acceleration=vec(0, 0, 0), linear_acceleration_covariance=acc)


def base_entries(duration=4.0):
    """A DVL (TwistStamped, 0.5 m/s forward) and an IMU (facing east) for `duration` s."""
    out = [("/imu/data", imu(T0 + t), None) for t in np.arange(0.0, duration + 0.05, 0.05)]
    out += [("/dvl/twist", twist(T0 + t, (0.5, 0.0, 0.0)), None) for t in np.arange(0.1, duration, 0.2)]
    return out


def write_raw_bag(path, entries):
    """entries: (topic, msg, receive time s or None = the header stamp)."""
    entries = sorted(entries, key=lambda e: e[2] if e[2] is not None else
                     e[1].header.stamp.sec + e[1].header.stamp.nanosec / 1e9)
    with Writer(path) as writer:
        conns = {}
        for topic, msg, receive in entries:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msg.__msgtype__, typestore=STORE)
            t = receive if receive is not None else msg.header.stamp.sec + msg.header.stamp.nanosec / 1e9
            writer.write(conns[topic], seconds_to_ns(t), STORE.serialize_ros1(msg, msg.__msgtype__))
    return path


# --- the simulated bag: round trip -------------------------------------------------------------

@pytest.fixture(scope="module")
def survey(tmp_path_factory):
    """A 5-minute survey_usbl run (GPS at the surface for the first minute, USBL, pressure) and its bag."""
    log = simulate(load_scenario("survey_usbl", {"duration_s": 300.0}), seed=3)
    bag = tmp_path_factory.mktemp("survey") / "survey.bag"
    write_bag(log, bag)
    return log, bag


def test_simulated_bag_round_trip_fixes_and_depth(survey):
    log, bag = survey
    d = log.report["datum"]
    datum = (d["lat_deg"], d["lon_deg"], d["alt_m"])
    back = read_bag(bag, fix_topics=["/usbl/pose", "/gps/fix"], depth_topic="/pressure", datum=datum)
    f, g = back.fixes, log.fixes
    src, back_src = np.array(g.source), np.array(f.source)
    rep = back.report
    assert rep["fix_topics"] == ["/usbl/pose", "/gps/fix"]
    assert rep["fixes_per_topic"] == {"/usbl/pose": int(np.sum(src == "usbl")), "/gps/fix": int(np.sum(src == "gps"))}
    assert rep["fixes_no_fix_skipped"] == {"/usbl/pose": 0, "/gps/fix": 0}
    assert rep["fixes_count"] == len(g) and rep["depth_count"] == len(log.depth)
    assert rep["datum"]["from"] == "--datum"
    assert rep["messages"]["/gps/fix"] == rep["fixes_per_topic"]["/gps/fix"] > 20
    for name, topic in (("usbl", "/usbl/pose"), ("gps", "/gps/fix")):
        a, b = back_src == topic, np.flatnonzero(src == name)
        # A zero header stamp (the simulation starts at t = 0) is read as its receive time.
        want_t = np.where(g.t[b] == 0.0, np.round(g.arrival[b], 9), g.t[b])
        b = b[np.argsort(want_t, kind="stable")]
        np.testing.assert_allclose(f.t[a], np.sort(want_t), atol=1e-9)
        np.testing.assert_allclose(f.arrival[a], g.arrival[b], atol=1e-9)   # arrival = record time
        tol = 1e-9 if name == "usbl" else 0.01                             # NavSatFix -> ENU < 1 cm
        np.testing.assert_allclose(f.xyz[a][:, :2], g.xyz[b][:, :2], atol=tol)
        np.testing.assert_allclose(f.cov[a][:, :2, :2], g.cov[b][:, :2, :2], rtol=1e-9)
        assert np.array_equal(np.isnan(f.xyz[a][:, 2]), np.isnan(g.xyz[b][:, 2]))  # no z stays no z
    # FluidPressure -> depth within 1 mm (and its variance).
    np.testing.assert_array_equal(back.depth.t, log.depth.t)
    assert np.max(np.abs(back.depth.depth - log.depth.depth)) < 1e-3
    np.testing.assert_allclose(back.depth.var, log.depth.var, rtol=1e-9)


def test_simulated_bag_datum_defaults_to_the_first_fix(survey):
    log, bag = survey
    back = read_bag(bag, fix_topics=["/gps/fix"])
    first = back.fixes.xyz[0]
    assert np.allclose(first[:2], 0.0, atol=1e-6)
    assert back.report["datum"]["from"] == "first fix"
    # NavSatFix and poses mixed without --datum: a warning says why they disagree.
    mixed = read_bag(bag, fix_topics=["/gps/fix", "/usbl/pose"])
    assert any("--datum" in w and "/usbl/pose" in w for w in mixed.report["warnings"])


def test_bag_without_fix_topics_reads_no_fixes_and_names_the_candidates(survey):
    _, bag = survey
    log = read_bag(bag)
    assert log.fixes is None and log.depth is None
    notes = " ".join(log.report["notes"])
    assert "/gps/fix, /usbl/pose" in notes and "/pressure" in notes


def test_info_suggests_fix_and_depth_topics_quoted(survey, tmp_path):
    _, bag = survey
    spaced = tmp_path / "my survey.bag"
    spaced.write_bytes(bag.read_bytes())
    info = bag_info(spaced)
    assert info["fix_topics"] == ["/gps/fix", "/usbl/pose"]
    assert info["depth_topic"] == "/pressure"
    assert info["topics"]["/usbl/pose"]["role"] == "fix (suggested)"
    cmd = info["suggested_command"]
    assert f"'{spaced}'" in cmd
    # NavSatFix and pose fixes: the command gives the first valid GPS fix as the datum (what replay
    # takes without one), and a note says the poses' world frame origin is the better choice.
    lat, lon, alt = info["datum"]
    assert (f"--fix-topic /gps/fix --fix-topic /usbl/pose --datum {lat!r},{lon!r},{alt!r} --depth-topic /pressure"
            in cmd)
    assert "LAT" not in cmd
    assert any("give it as --datum instead" in n and "/gps/fix" in n for n in info["notes"])
    gps = read_bag(spaced, fix_topics=["/gps/fix"]).report["datum"]
    # rounded to 1e-10 deg (0.01 mm) and 1 mm of altitude
    assert (lat, lon) == pytest.approx((gps["lat_deg"], gps["lon_deg"]), abs=1e-10)
    assert alt == pytest.approx(gps["alt_m"], abs=5e-4)


# --- hand-built bags ---------------------------------------------------------------------------

def test_navsatfix_no_fix_skipped_and_counted_and_covariance_by_type(tmp_path):
    lat0, lon0 = 47.6062, -122.349
    cov = np.array([[4.0, 1.0, 0.0], [1.0, 9.0, 0.0], [0.0, 0.0, 16.0]])
    entries = base_entries() + [
        ("/gps/fix", navsat(T0 + 0.5, lat0 + 1e-3, lon0, status=-1), None),            # NO_FIX: skipped
        ("/gps/fix", navsat(T0 + 1.0, lat0, lon0, cov=cov, cov_type=2), None),          # the datum
        ("/gps/fix", navsat(T0 + 1.5, lat0 + 1e-5, lon0, cov=cov, cov_type=3), None),
        ("/gps/fix", navsat(T0 + 2.0, lat0, lon0 + 1e-5, status=-1), None),             # NO_FIX
        ("/gps/fix", navsat(T0 + 2.5, lat0, lon0 + 1e-5), None),                        # UNKNOWN: --fix-std
        ("/gps/fix", navsat(T0 + 3.0, lat0, lon0, cov=cov, cov_type=1, status=2), None),  # GBAS fix
    ]
    bag = write_raw_bag(tmp_path / "gps.bag", entries)
    log = read_bag(bag, fix_topics=["/gps/fix"], fix_std=3.0)
    r = log.report
    assert r["fixes_no_fix_skipped"] == {"/gps/fix": 2}
    assert r["fixes_per_topic"] == {"/gps/fix": 4}
    assert r["fixes_default_cov"] == {"/gps/fix": 1}
    assert r["messages"]["/gps/fix"] == 6
    assert any("2 NavSatFix messages with status NO_FIX" in n for n in r["notes"])
    assert r["datum"] == {"lat_deg": lat0, "lon_deg": lon0, "alt_m": 0.0, "from": "first fix"}
    f = log.fixes
    np.testing.assert_allclose(f.t - T0, [1.0, 1.5, 2.5, 3.0], atol=1e-6)
    np.testing.assert_allclose(f.xyz[0], 0.0, atol=1e-9)
    enu = geodetic_to_local_enu(lat0 + 1e-5, lon0, 0.0, (lat0, lon0, 0.0))
    np.testing.assert_allclose(f.xyz[1], enu, atol=1e-9)
    assert f.xyz[1, 1] == pytest.approx(1.112, abs=0.01)                   # 1e-5 deg of latitude
    np.testing.assert_array_equal(f.cov[0], np.diag([4.0, 9.0, 16.0]))     # DIAGONAL_KNOWN: diagonal only
    np.testing.assert_array_equal(f.cov[1], cov)                           # KNOWN: as given
    np.testing.assert_array_equal(f.cov[2], 9.0 * np.eye(3))               # UNKNOWN: fix_std^2
    np.testing.assert_array_equal(f.cov[3], cov)                           # APPROXIMATED: as given
    assert f.source == ["/gps/fix"] * 4
    np.testing.assert_allclose(f.arrival, f.t)


def test_ned_fix_is_converted_to_enu(tmp_path):
    cov = np.array([[1.0, 0.5, 0.0], [0.5, 4.0, 0.0], [0.0, 0.0, 9.0]])   # north, east, down
    entries = base_entries() + [
        ("/usbl/pose", pose_cov(T0 + 1.0, (10.0, 5.0, 3.0), cov), T0 + 1.8),    # arrives 0.8 s later
        ("/odom/usbl", odometry(T0 + 2.0, (-2.0, 7.0, 4.0), cov), None),
    ]
    bag = write_raw_bag(tmp_path / "ned.bag", entries)
    log = read_bag(bag, frames=FrameConfig(world="ned", body="frd"), fix_topics=["/usbl/pose", "/odom/usbl"],
                   depth_topic="/usbl/pose")
    f = log.fixes
    np.testing.assert_allclose(f.xyz, [[5.0, 10.0, -3.0], [7.0, -2.0, -4.0]])  # (e, n, -d)
    want = np.array([[4.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 9.0]])
    np.testing.assert_allclose(f.cov[0], want)
    np.testing.assert_allclose(f.cov[1], want)
    assert f.source == ["/usbl/pose", "/odom/usbl"]
    assert f.t[0] - T0 == pytest.approx(1.0, abs=1e-6)                         # measurement time
    assert f.arrival[0] - T0 == pytest.approx(1.8, abs=1e-6)                   # record time
    # The same topic as depth: NED z down is the depth itself, with the pose's z variance.
    np.testing.assert_allclose(log.depth.depth, [3.0])
    np.testing.assert_allclose(log.depth.var, [9.0])
    # The same message in an ENU bag: no change.
    enu = read_bag(bag, fix_topics=["/usbl/pose"], depth_topic="/usbl/pose")
    np.testing.assert_allclose(enu.fixes.xyz, [[10.0, 5.0, 3.0]])
    np.testing.assert_allclose(enu.depth.depth, [-3.0])                        # z up 3 m: 3 m above


def test_point_and_pose_stamped_take_fix_std(tmp_path):
    entries = base_entries() + [
        ("/marker/point", point_stamped(T0 + 1.0, (1.0, 2.0, -5.0)), None),
        ("/marker/pose", pose_stamped(T0 + 2.0, (3.0, 4.0, -5.0)), None),
        ("/usbl/pose", pose_cov(T0 + 3.0, (5.0, 6.0, -5.0)), None),             # all-zero covariance
    ]
    bag = write_raw_bag(tmp_path / "markers.bag", entries)
    log = read_bag(bag, fix_topics=["/marker/point", "/marker/pose", "/usbl/pose"], fix_std=0.7)
    np.testing.assert_allclose(log.fixes.cov, np.broadcast_to(0.49 * np.eye(3), (3, 3, 3)))
    np.testing.assert_allclose(log.fixes.xyz, [[1, 2, -5], [3, 4, -5], [5, 6, -5]])
    assert log.report["fixes_default_cov"] == {"/marker/point": 1, "/marker/pose": 1, "/usbl/pose": 1}
    assert log.report["fix_std_m"] == 0.7
    default = read_bag(bag, fix_topics=["/marker/point"])
    np.testing.assert_allclose(default.fixes.cov[0], 4.0 * np.eye(3))          # DEFAULT_FIX_STD 2 m


def test_unmeasured_z_gives_a_fix_without_z():
    fields = rosmsg.fix_fields(pose_cov(T0, (1.0, 2.0, 0.0), np.diag([1.0, 1.0, 1e6])), rosmsg.POSE_COV)
    out = convert_fix_fields([(T0, fields)], FrameConfig(world="ned"))
    np.testing.assert_allclose(out["xyz"][0, :2], [2.0, 1.0])
    assert math.isnan(out["xyz"][0, 2]) and np.all(np.isnan(out["cov"][0, 2]))
    np.testing.assert_allclose(out["cov"][0, :2, :2], np.eye(2))


def test_fluid_pressure_depth_with_density_and_atmosphere(tmp_path):
    rho, p_atm = 997.0, 100_000.0
    depths = np.array([0.0, 0.5, 2.0, 10.0])
    entries = base_entries() + [("/bar30", fluid_pressure(T0 + 0.5 + i * 0.5, p_atm + rho * GRAVITY_M_S2 * d,
                                                          var=(rho * GRAVITY_M_S2 * 0.01) ** 2), None)
                                for i, d in enumerate(depths)]
    bag = write_raw_bag(tmp_path / "bar30.bag", entries)
    log = read_bag(bag, depth_topic="/bar30", water_density=rho, atmospheric_pressure=p_atm)
    assert np.max(np.abs(log.depth.depth - depths)) < 1e-3
    np.testing.assert_allclose(log.depth.var, 1e-4)
    assert log.report["depth_count"] == 4 and log.report["water_density_kg_m3"] == rho
    # The defaults (sea water, 101325 Pa) read the same pressures deeper by the density ratio.
    sea = read_bag(bag, depth_topic="/bar30")
    np.testing.assert_allclose(sea.depth.depth, (depths * rho * GRAVITY_M_S2 + p_atm - 101325.0)
                               / (1025.0 * GRAVITY_M_S2), atol=1e-9)


def test_fluid_pressure_in_hpa_is_refused_naming_the_unit(tmp_path):
    entries = base_entries() + [("/pressure", fluid_pressure(T0 + 1.0 + 0.1 * i, 1013.25 + i), None) for i in range(5)]
    bag = write_raw_bag(tmp_path / "hpa.bag", entries)
    with pytest.raises(LogReadError, match="hPa/mbar") as err:
        read_bag(bag, depth_topic="/pressure")
    assert "/pressure" in str(err.value)
    log = read_bag(bag, depth_topic="/pressure", atmospheric_pressure=0.0)  # gauge pressure: read as it is
    assert len(log.depth) == 5


def test_float64_depth_has_no_header_and_takes_the_receive_time(tmp_path):
    entries = base_entries() + [("/depth", float64(1.0 + 0.1 * i), T0 + 1.0 + 0.1 * i) for i in range(6)]
    bag = write_raw_bag(tmp_path / "f64.bag", entries)
    log = read_bag(bag, depth_topic="/depth")
    np.testing.assert_allclose(log.depth.depth, 1.0 + 0.1 * np.arange(6))
    np.testing.assert_allclose(log.depth.t - T0, 1.0 + 0.1 * np.arange(6), atol=1e-6)
    assert np.all(np.isnan(log.depth.var))
    assert any("no header" in n for n in log.report["notes"])


def test_fix_and_depth_topic_errors_name_the_topic_and_the_accepted_types(tmp_path):
    bag = write_raw_bag(tmp_path / "b.bag", base_entries() + [("/depth", float64(1.0), T0 + 1.0),
                                                              ("/odom", odometry(T0 + 1, (0, 0, 0), np.eye(3)), None)])
    with pytest.raises(LogReadError, match="no topic '/usbl'"):
        read_bag(bag, fix_topics=["/usbl"])
    with pytest.raises(LogReadError, match="not a fix type; accepted: sensor_msgs/NavSatFix"):
        read_bag(bag, fix_topics=["/imu/data"])
    with pytest.raises(LogReadError, match="not a depth type"):
        read_bag(bag, depth_topic="/imu/data")
    with pytest.raises(LogReadError, match="two roles"):
        read_bag(bag, fix_topics=["/odom"], dvl_topic="/odom")
    with pytest.raises(LogReadError, match="two roles"):
        read_bag(bag, fix_topics=["/odom"], truth_topic="/odom")
    with pytest.raises(ValueError, match="fix_std"):
        read_bag(bag, fix_topics=["/depth"], fix_std=0.0)
    with pytest.raises(ValueError, match="g/cm"):
        read_bag(bag, depth_topic="/depth", water_density=1.025)


def test_conversions_are_row_by_row_alike_for_the_node():
    """convert_fix_fields / convert_depth_fields give a message alone what they give it in a batch."""
    frames = FrameConfig(world="ned")
    msgs = [(T0 + i, rosmsg.fix_fields(navsat(T0 + i, 47.6 + 1e-4 * i, -122.3 + 2e-4 * i, 3.0 * i,
                                                 cov=np.diag([1.0, 2.0, 3.0]), cov_type=2), rosmsg.NAVSATFIX))
            for i in range(5)]
    batch = convert_fix_fields(msgs, frames)
    for i, m in enumerate(msgs):
        one = convert_fix_fields([m], frames, datum=batch["datum"])
        np.testing.assert_array_equal(one["xyz"][0], batch["xyz"][i])
        np.testing.assert_array_equal(one["cov"][0], batch["cov"][i])
    raw = [(T0, rosmsg.depth_fields(fluid_pressure(T0, 120000.0, 25.0), rosmsg.FLUID_PRESSURE)),
           (T0 + 1, rosmsg.depth_fields(float64(2.5), rosmsg.FLOAT64))]
    out = convert_depth_fields(raw, frames)
    assert out["depth"][0] == pytest.approx((120000.0 - 101325.0) / (1025.0 * GRAVITY_M_S2))
    assert out["depth"][1] == 2.5 and np.isnan(out["var"][1])


# --- CSV ---------------------------------------------------------------------------------------

def csv_run(tmp_path, fixes=None, depth=None, run="r1"):
    (tmp_path / f"{run}_dvl.csv").write_text("time,vx,vy,vz\n" + "\n".join(
        f"{10 + 0.1 * i:.1f},0.5,0.0,0.0" for i in range(40)) + "\n")
    (tmp_path / f"{run}_ahrs.csv").write_text("time,yaw\n" + "\n".join(
        f"{9.95 + 0.05 * i:.2f},0.0" for i in range(90)) + "\n")
    if fixes is not None:
        (tmp_path / f"{run}_fixes.csv").write_text(fixes)
    if depth is not None:
        (tmp_path / f"{run}_depth.csv").write_text(depth)
    return tmp_path / f"{run}_dvl.csv"


def test_csv_fixes_and_depth_files_are_found_by_suffix(tmp_path):
    dvl = csv_run(tmp_path, fixes="time,x,y\n10.5,1.0,2.0\n11.5,1.5,2.0\n12.0,nan,2.0\n",
                  depth="time,depth\n10.0,1.0\n10.5,1.2\n11.0,1.4\n")
    log = load_log(dvl)
    np.testing.assert_allclose(log.fixes.xyz[:, :2], [[1.0, 2.0], [1.5, 2.0]])
    assert np.all(np.isnan(log.fixes.xyz[:, 2]))
    np.testing.assert_allclose(log.fixes.cov[:, :2, :2], np.broadcast_to(4.0 * np.eye(2), (2, 2, 2)))
    assert log.fixes.source == ["r1_fixes.csv"] * 2
    assert log.report["fixes_nonfinite_skipped"] == 1 and log.report["fixes_count"] == 2
    np.testing.assert_allclose(log.depth.depth, [1.0, 1.2, 1.4])
    assert np.all(np.isnan(log.depth.var))                   # std 0: unknown
    assert log.report["depth_count"] == 3


def test_csv_fixes_in_ned_with_std_column_and_z(tmp_path):
    mapping = tmp_path / "m.toml"
    mapping.write_text('[frames]\nworld = "ned"\nbody = "frd"\n'
                       '[fixes]\ntime_column = "t"\nx_column = "north"\ny_column = "east"\nz_column = "down"\n'
                       'std_column = "sigma"\nstd = 1.5\n'
                       '[depth]\ntime_column = "t"\ndepth_column = "z_up"\nunit = "cm"\npositive = "up"\nstd = 0.02\n')
    dvl = csv_run(tmp_path, fixes="t,north,east,down,sigma\n10.5,10,5,3,0.5\n11.0,10,6,3,-1\n",
                  depth="t,z_up\n10.0,-150\n10.5,-160\n")
    log = load_log(dvl, mapping=mapping)
    np.testing.assert_allclose(log.fixes.xyz, [[5, 10, -3], [6, 10, -3]])
    np.testing.assert_allclose(np.diagonal(log.fixes.cov, axis1=1, axis2=2), [[0.25] * 3, [2.25] * 3])
    assert log.report["fixes_default_cov"] == 1
    np.testing.assert_allclose(log.depth.depth, [1.5, 1.6])
    np.testing.assert_allclose(log.depth.var, 4e-4)


def test_csv_fix_and_depth_errors_name_file_line_and_column(tmp_path):
    dvl = csv_run(tmp_path, fixes="time,x,y\n10.5,1.0,2.0\n11.5,one,2.0\n")
    with pytest.raises(LogReadError) as err:
        load_log(dvl)
    text = str(err.value)
    assert "fix file" in text and "r1_fixes.csv" in text and "line 3" in text and "'x'" in text
    (tmp_path / "r1_fixes.csv").write_text("time,east,north\n10.5,1.0,2.0\n")
    with pytest.raises(LogReadError, match=r"missing column\(s\) 'x', 'y' for position fixes"):
        load_log(dvl)
    (tmp_path / "r1_fixes.csv").unlink()
    (tmp_path / "r1_depth.csv").write_text("time,depth\n10.0,1500000\n10.5,1500100\n")
    with pytest.raises(LogReadError, match="deeper than the ocean.*cm"):
        load_log(dvl)
    (tmp_path / "r1_depth.csv").write_text("time,depth\n10.0,-5.0\n10.5,-5.2\n")
    log = load_log(dvl)
    assert any('positive = "up"' in w for w in log.report["warnings"])


def test_csv_mapping_fix_and_depth_keys_are_checked():
    from gridnav.io import CsvMapping, load_mapping
    from gridnav.io.csvlog import mapping_to_toml
    with pytest.raises(ValueError, match=r"depth_positive must be one of \['down', 'up'\].*\[depth\] positive"):
        CsvMapping(depth_positive="sideways")
    with pytest.raises(ValueError, match=r"\[fixes\] std"):
        CsvMapping(fixes_std=0.0)
    with pytest.raises(ValueError, match="must differ"):
        CsvMapping(depth_suffix="_dvl.csv")
    assert "[fixes]" in mapping_to_toml(load_mapping("default"))


@pytest.mark.skipif(not (POOL / "night1_depth.csv").exists(), reason="RoboSub pool logs not present")
@pytest.mark.parametrize("run,rows", [("night1", 1441), ("stationary", 1198)])
def test_robosub_preset_reads_the_depth_files_positive_down(run, rows):
    log = load_log(POOL / f"{run}_dvl.csv", mapping="robosub_pool")
    assert len(log.depth) == rows and log.fixes is None
    assert 0.84 < log.depth.depth.min() and log.depth.depth.max() < 0.93    # just under the surface
    np.testing.assert_allclose(log.depth.var, 1e-4)
    assert log.report["depth_file"].endswith(f"{run}_depth.csv")
