"""Tests of the simulator's absolute sensors (USBL, GPS at the surface, pressure depth), the dive
profile, the survey scenarios and their ROS 1 bag topics.

Sensor statistics are checked against the parameters with tolerances of about four standard
errors of the estimate, on fixed seeds (so a pass is reproducible, not lucky).
"""
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.distance import pdist

from gridnav.io.geodesy import geodetic_to_local_enu
from gridnav.io.pressure import ATMOSPHERIC_PA, depth_to_pressure, pressure_to_depth
from gridnav.io.rosmsg import seconds_to_ns
from gridnav.sim import describe_parameters, load_scenario, simulate
from gridnav.sim.depth_profile import DepthProfile
from gridnav.sim.fix_sensors import gauss_markov, measure_usbl, outage_mask
from gridnav.sim.params import DiveParams, UsblParams

ROOT = Path(__file__).resolve().parents[1]
DEG = math.pi / 180.0


def quiet_usbl(**changes):
    """USBL parameters with every error source off, then ``changes``."""
    p = UsblParams(enabled=True, transceiver_xy=(0.0, 0.0), transceiver_z_m=-1.0, range_std_m=0.0,
                   bearing_std_deg=0.0, wander_std_m=0.0, jump_prob=0.0, dropout_prob=0.0,
                   outage_rate_per_h=0.0)
    for k, v in changes.items():
        setattr(p, k, v)
    return p


def static_run(p, n, rate_hz=1.0, xyz=(60.0, 20.0, -10.0), seed=7):
    """USBL fixes of a vehicle standing at xyz for n pings."""
    t = np.arange(n) / rate_hz
    truth = np.tile(np.asarray(xyz, float), (n, 1))
    fixes, jumps, info = measure_usbl(t, truth, p, float(t[-1]), np.random.SeedSequence(seed))
    return t, truth, fixes, jumps, info


def short_survey(tmp_path, name="short_survey"):
    """survey_usbl cut down to two 20 m lanes and 10 s at the surface at either end (~3 min)."""
    path = tmp_path / f"{name}.toml"
    path.write_text('base = "survey_usbl"\n[path]\nlanes = 2\nlane_length_m = 20.0\n'
                    '[dive]\nsurface_start_s = 10.0\nsurface_end_s = 10.0\n')
    return path


@pytest.fixture(scope="module")
def survey_log():
    return simulate(load_scenario("survey_usbl"))


@pytest.fixture(scope="module")
def surface_log():
    """A vehicle idling at the surface (no dive profile, depth 0) for 3000 s: GPS all the time."""
    return simulate(load_scenario("survey_usbl", {
        "path.kind": "idle", "duration_s": 3000.0, "dive.enabled": False,
        "disturbance.vehicle_depth_m": 0.0, "disturbance.current_speed_mps": 0.0,
        "usbl.enabled": False}))


# ----------------------------------------------------------------------------- USBL

def test_usbl_range_and_bearing_errors_match_parameters():
    p = quiet_usbl(range_std_m=0.5, bearing_std_deg=2.0)
    n = 20000
    _, truth, fixes, _, _ = static_run(p, n)
    rel_true = truth - np.array([0.0, 0.0, -1.0])
    rel = fixes.xyz - np.array([0.0, 0.0, -1.0])
    rho = np.linalg.norm(rel, axis=1)
    rho_true = np.linalg.norm(rel_true, axis=1)
    az = np.arctan2(rel[:, 1], rel[:, 0]) - np.arctan2(rel_true[:, 1], rel_true[:, 0])
    el = (np.arctan2(rel[:, 2], np.hypot(rel[:, 0], rel[:, 1]))
          - np.arctan2(rel_true[:, 2], np.hypot(rel_true[:, 0], rel_true[:, 1])))
    tol = 4.0 / math.sqrt(2 * n)  # relative standard error of a std estimate, 4 sigma
    assert abs(np.std(rho - rho_true) / 0.5 - 1.0) < tol
    assert abs(np.std(az) / (2.0 * DEG) - 1.0) < tol
    assert abs(np.std(el) / (2.0 * DEG) - 1.0) < tol
    assert abs(np.mean(rho - rho_true)) < 4 * 0.5 / math.sqrt(n)
    # Reported covariance: s^2 I, s^2 = range_std^2 + (measured range sin(bearing_std))^2.
    s2 = 0.5 ** 2 + (rho * math.sin(2.0 * DEG)) ** 2
    np.testing.assert_allclose(fixes.cov, s2[:, None, None] * np.eye(3), rtol=1e-12)
    # ... which bounds the acoustic error in every axis (std of e / s at most 1; the axis across
    # the line of sight comes close).
    normalized = (fixes.xyz - truth) / np.sqrt(s2)[:, None]
    assert np.all(np.std(normalized, axis=0) < 1.0)
    assert np.max(np.std(normalized, axis=0)) > 0.9
    assert fixes.source == ["usbl"] * n


def test_usbl_wander_is_gauss_markov_with_about_6_m_in_26_minutes():
    """Defaults: 2.5 m per axis, tau 30 min. Stationary std, the 26-min increment
    E|db|^2 = 4 sigma^2 (1 - exp(-T / tau)), and the span over 26-min windows (~6 m [CS-GPS])."""
    p = quiet_usbl(wander_std_m=UsblParams().wander_std_m, wander_tau_s=UsblParams().wander_tau_s)
    assert (p.wander_std_m, p.wander_tau_s) == (2.5, 1800.0)
    rate = 0.2  # one ping every 5 s over 400 h: 288 000 pings
    t, truth, fixes, _, info = static_run(p, 288000, rate_hz=rate)
    b = fixes.xyz[:, :2] - truth[:, :2]
    np.testing.assert_allclose(fixes.xyz[:, 2], truth[:, 2], atol=1e-9)  # horizontal only
    # 400 h / 30 min = 800 correlation times: std known to ~ 1/sqrt(400) = 5 %.
    assert abs(np.std(b) / 2.5 - 1.0) < 0.12
    lag = int(round(1560 * rate))
    inc = np.sum((b[lag:] - b[:-lag]) ** 2, axis=1)
    expected = 4 * 2.5 ** 2 * (1 - math.exp(-1560 / 1800))
    assert abs(np.mean(inc) / expected - 1.0) < 0.12
    spans = [pdist(b[i:i + lag + 1]).max() for i in range(0, len(b) - lag, lag)]
    assert 5.0 < np.mean(spans) < 7.0, np.mean(spans)
    assert info["usbl_wander_max_m"] > 0.0


def test_gauss_markov_starts_stationary_and_follows_its_autocorrelation():
    t = np.arange(200000) * 2.0
    b = gauss_markov(t, 1.5, 100.0, np.random.default_rng(3), dims=1)[:, 0]
    assert abs(np.std(b) / 1.5 - 1.0) < 0.05
    rho = np.corrcoef(b[50:], b[:-50])[0, 1]  # lag 100 s = tau
    assert abs(rho - math.exp(-1.0)) < 0.03
    starts = [gauss_markov(t[:2], 1.5, 100.0, np.random.default_rng(s), dims=1)[0, 0]
              for s in range(2000)]
    assert abs(np.std(starts) / 1.5 - 1.0) < 0.07


def test_usbl_jumps_rate_size_and_truth_flags():
    p = quiet_usbl(jump_prob=0.005)
    n = 100000
    _, truth, fixes, jumps, info = static_run(p, n)
    err = np.hypot(*(fixes.xyz[:, :2] - truth[:, :2]).T)
    expected, sd = n * 0.005, math.sqrt(n * 0.005 * 0.995)
    assert abs(jumps.sum() - expected) < 4 * sd
    assert info["usbl_jumps"] == jumps.sum()
    assert np.all((err[jumps] >= 20.0 - 1e-9) & (err[jumps] <= 50.0 + 1e-9))
    assert np.all(err[~jumps] < 1e-9)
    np.testing.assert_allclose(fixes.xyz[jumps, 2], truth[jumps, 2], atol=1e-9)
    # Uniform in length and direction.
    assert abs(np.mean(err[jumps]) - 35.0) < 4 * (30 / math.sqrt(12)) / math.sqrt(jumps.sum())
    ang = np.arctan2(*(fixes.xyz[jumps, 1::-1] - truth[jumps, 1::-1]).T)
    assert abs(np.mean(np.cos(ang))) < 0.15 and abs(np.mean(np.sin(ang))) < 0.15


def test_usbl_dropouts_and_outages():
    n = 100000
    p = quiet_usbl(dropout_prob=0.05)
    _, _, fixes, _, info = static_run(p, n)
    sd = math.sqrt(n * 0.05 * 0.95)
    assert abs((n - len(fixes)) - n * 0.05) < 4 * sd
    assert info["usbl_dropped_random"] == n - len(fixes) and info["usbl_dropped_outage"] == 0

    # Outages: Poisson count, exponential lengths, covered fraction 1 - exp(-rate * mean).
    t = np.arange(0.0, 2000 * 3600.0, 1.0)
    mask, outages = outage_mask(t, 3.0, 10.0, float(t[-1]), np.random.default_rng(5))
    count = len(outages)
    assert abs(count - 6000) < 4 * math.sqrt(6000)
    lengths = np.array([o[1] for o in outages])
    assert abs(lengths.mean() / 10.0 - 1.0) < 4 / math.sqrt(count)
    assert np.max(lengths) > 40.0  # multi-second, some long
    assert abs(mask.mean() / (1 - math.exp(-3.0 * 10.0 / 3600.0)) - 1.0) < 0.1
    s, length = outages[10]
    inside = (t >= s) & (t < s + length)
    assert np.all(mask[inside])

    # Through measure_usbl: no fix inside any outage.
    p = quiet_usbl(outage_rate_per_h=30.0, outage_mean_s=20.0)
    t, _, fixes, _, info = static_run(p, 36000)
    for s, length in info["usbl_outages"]:
        assert not np.any((fixes.t >= s) & (fixes.t < s + length))
    assert info["usbl_dropped_outage"] == 36000 - len(fixes) > 0


def test_usbl_latency_within_range_and_in_order():
    p = quiet_usbl(dropout_prob=0.1)
    _, _, fixes, _, info = static_run(p, 20000)
    latency = fixes.arrival - fixes.t
    assert np.all(latency >= 0.3 - 1e-12) and np.all(latency <= 2.0 + 1e-12)
    assert latency.min() < 0.32 and latency.max() > 1.98
    assert np.all(np.diff(fixes.arrival) >= 0.0)          # delivered in order
    assert np.all(np.diff(fixes.t) > 0.0)                 # stamped at measurement time
    assert 1.0 < np.median(latency) < 1.3                 # uniform, nudged up by the ordering
    assert info["usbl_latency_s"][0] >= 0.3 and info["usbl_latency_s"][1] <= 2.0


def test_usbl_streams_are_independent_of_each_other():
    """Changing one error source leaves the draws of the others alone."""
    base = quiet_usbl(range_std_m=0.5, bearing_std_deg=2.0)
    _, _, a, _, _ = static_run(base, 2000)
    _, _, b, _, _ = static_run(quiet_usbl(range_std_m=0.5, bearing_std_deg=2.0, latency_max_s=5.0),
                               2000)
    np.testing.assert_array_equal(a.xyz, b.xyz)
    assert not np.array_equal(a.arrival, b.arrival)
    _, _, c, _, _ = static_run(quiet_usbl(range_std_m=0.5, bearing_std_deg=2.0, jump_prob=0.0,
                                          dropout_prob=0.0), 2000, seed=8)
    assert not np.array_equal(a.xyz, c.xyz)


# ----------------------------------------------------------------------------- GPS, depth, dive

def test_gps_only_at_the_surface(survey_log):
    log, r = survey_log, survey_log.report
    f = log.fixes
    gps = np.array(f.source) == "gps"
    assert gps.sum() == r["gps_fixes"] > 100
    depth_at_fix = -np.interp(f.t[gps], log.truth.t, log.truth.z)
    assert np.all(depth_at_fix < 0.3)
    prof = r["depth_profile"]
    # The surface windows: [0, dive start + 0.2 m of descent) and after the ascent.
    assert np.all((f.t[gps] < prof["dive_start_s"] + 1.0)
                  | (f.t[gps] > prof["surface_reached_s"] - 1.0))
    assert np.any(f.t[gps] < 60.0) and np.any(f.t[gps] > prof["surface_reached_s"])
    assert np.all(np.isnan(f.xyz[gps, 2])) and np.all(np.isnan(f.cov[gps, 2, :]))
    np.testing.assert_allclose(f.cov[gps, :2, :2], np.broadcast_to(np.eye(2) * 1.5 ** 2, (gps.sum(), 2, 2)))
    np.testing.assert_allclose(f.arrival[gps] - f.t[gps], 0.1)


def test_gps_noise_and_depth_noise_match_parameters(surface_log):
    log = surface_log
    f = log.fixes
    assert set(f.source) == {"gps"} and len(f) == 3001
    truth = np.column_stack([np.interp(f.t, log.truth.t, log.truth.xy[:, i]) for i in range(2)])
    err = f.xyz[:, :2] - truth
    tol = 4.0 / math.sqrt(2 * err.size)
    assert abs(np.std(err) / 1.5 - 1.0) < tol
    assert np.all(np.abs(err.mean(axis=0)) < 4 * 1.5 / math.sqrt(len(f)))

    d = log.depth
    assert len(d) == 30001 and np.allclose(np.diff(d.t), 0.1)
    err = d.depth - 0.0
    assert abs(np.std(err) / 0.01 - 1.0) < 4.0 / math.sqrt(2 * len(d))
    assert abs(np.mean(err)) < 4 * 0.01 / math.sqrt(len(d))
    np.testing.assert_allclose(d.var, 1e-4)
    np.testing.assert_array_equal(log.truth.z, 0.0)


def test_depth_sensor_follows_the_dive_and_dvl_sees_the_vertical_velocity(survey_log):
    log, prof = survey_log, survey_log.report["depth_profile"]
    assert prof["dive_start_s"] == 60.0 and prof["bottom_reached_s"] == pytest.approx(93.0)
    true_depth = -np.interp(log.depth.t, log.truth.t, log.truth.z)
    err = log.depth.depth - true_depth
    assert abs(np.std(err) - 0.01) < 0.0005
    assert log.truth.z.min() == pytest.approx(-10.0) and log.truth.z.max() == pytest.approx(-0.1)
    # DVL body z = vertical velocity x (1 + scale error) + noise: integrated, it follows z.
    dvl = log.dvl
    w = np.where(dvl.valid, dvl.v_body[:, 2], np.nan)
    descent = (dvl.t > 61.0) & (dvl.t < 92.0)
    assert np.nanmean(w[descent]) == pytest.approx(-0.3 * 1.005, abs=0.001)
    ascent = (dvl.t > prof["ascent_start_s"] + 1) & (dvl.t < prof["surface_reached_s"] - 1)
    assert np.nanmean(w[ascent]) == pytest.approx(0.3 * 1.005, abs=0.001)
    level = (dvl.t > 100.0) & (dvl.t < prof["ascent_start_s"] - 1)
    assert abs(np.nanmean(w[level])) < 0.0005
    valid_alt = dvl.altitude[dvl.valid]
    assert valid_alt.min() == pytest.approx(10.0) and valid_alt.max() == pytest.approx(19.9)


def test_depth_profile_formula_and_overlap():
    p = DiveParams(enabled=True, surface_depth_m=0.1, descent_rate_mps=0.5, ascent_rate_mps=0.25,
                   surface_start_s=10.0, surface_end_s=5.0)
    prof = DepthProfile(p, 10.1, ascent_start=100.0)
    t = np.array([0.0, 10.0, 20.0, 30.0, 50.0, 100.0, 120.0, 140.0, 150.0])
    np.testing.assert_allclose(prof.depth(t), [0.1, 0.1, 5.1, 10.1, 10.1, 10.1, 5.1, 0.1, 0.1])
    np.testing.assert_allclose(prof.vertical_velocity(t), [0, -0.5, -0.5, 0, 0, 0.25, 0.25, 0, 0])
    # A run too short for the full dive: the vehicle turns back before the hold depth.
    short = DepthProfile.for_run(p, 10.1, t_end=50.0, t_done=None)
    assert short.ascent_start == pytest.approx(50.0 - 40.0 - 5.0)
    assert short.depth(np.linspace(0, 50, 501)).max() < 10.1
    assert short.depth(np.array([50.0]))[0] == pytest.approx(0.1)
    off = DepthProfile(DiveParams(), 0.5)
    np.testing.assert_array_equal(off.z(t), -0.5)
    np.testing.assert_array_equal(off.vertical_velocity(t), 0.0)


# ----------------------------------------------------------------------------- scenarios

@pytest.mark.parametrize("name", ["survey_usbl", "survey_sparse"])
def test_survey_scenarios_complete_without_saturation(name, survey_log):
    log = survey_log if name == "survey_usbl" else simulate(load_scenario(name))
    r = log.report
    assert r["mission_complete"] and r["controller_saturated_fraction"] == 0.0
    assert 3400.0 < r["duration_s"] < 3800.0                     # about an hour
    assert r["waypoints_reached"] == 33
    xy = log.truth.xy
    assert -3 < xy[:, 0].min() and xy[:, 0].max() < 103 and -3 < xy[:, 1].min() and xy[:, 1].max() < 53
    # Holds the start point at the surface and during the dive, and the end point after it.
    start = log.truth.t < r["depth_profile"]["bottom_reached_s"]
    assert np.max(np.hypot(*xy[start].T)) < 0.1
    end = log.truth.t > r["depth_profile"]["ascent_start_s"] + 10
    assert np.max(np.hypot(xy[end, 0] - 100.0, xy[end, 1] - 50.0)) < 0.3
    n_usbl = r["usbl_fixes"]
    if name == "survey_usbl":
        assert 0.85 * r["duration_s"] < n_usbl < r["duration_s"] + 1
    else:
        assert 50 <= n_usbl <= 62 and np.all(np.diff(log.fixes.t[np.array(log.fixes.source) == "usbl"]) >= 59.9)
    assert r["usbl_slant_range_m"][1] < 80.0


def test_fixes_merged_sorted_with_outlier_truth(survey_log):
    log, r = survey_log, survey_log.report
    f = log.fixes
    assert np.all(np.diff(f.t) >= 0.0)
    src = np.array(f.source)
    assert set(src) == {"usbl", "gps"}
    assert (src == "usbl").sum() == r["usbl_fixes"] and r["fix_count"] == len(f)
    jumps = np.array(r["fix_outliers"], dtype=int)
    assert len(jumps) == r["usbl_jumps"] > 5 and np.all(src[jumps] == "usbl")
    truth = np.column_stack([np.interp(f.t, log.truth.t, log.truth.xy[:, i]) for i in range(2)])
    err = np.hypot(*(f.xyz[:, :2] - truth).T)
    usbl = src == "usbl"
    flagged = np.zeros(len(f), bool)
    flagged[jumps] = True
    assert np.all(err[jumps] > 10.0)                     # 20-50 m jump, a few m of other error
    assert np.percentile(err[usbl & ~flagged], 99) < 10.0
    assert np.median(err[usbl & ~flagged]) < 5.0


def test_new_sensors_leave_the_old_streams_alone():
    plain = simulate(load_scenario("circle", {"duration_s": 30.0}))
    assert plain.fixes is None and plain.depth is None
    np.testing.assert_array_equal(plain.truth.z, -0.5)
    more = simulate(load_scenario("circle", {"duration_s": 30.0, "usbl.enabled": True,
                                             "gps.enabled": True, "depth_sensor.enabled": True}))
    np.testing.assert_array_equal(plain.dvl.v_body, more.dvl.v_body)
    np.testing.assert_array_equal(plain.dvl.valid, more.dvl.valid)
    np.testing.assert_array_equal(plain.imu.yaw, more.imu.yaw)
    np.testing.assert_array_equal(plain.truth.xy, more.truth.xy)
    assert more.report["usbl_pings"] == 31 and 25 <= len(more.fixes) <= 31
    assert set(more.fixes.source) == {"usbl"}  # 0.5 m deep: no GPS
    assert more.report["gps_fixes"] == 0 and "gps_note" in more.report
    assert len(more.depth) == 301


def test_same_seed_same_fixes_different_seed_different(tmp_path):
    path = short_survey(tmp_path)
    a = simulate(load_scenario(str(path)))
    b = simulate(load_scenario(str(path)))
    c = simulate(load_scenario(str(path)), seed=99)
    for x, y in ((a.fixes.xyz, b.fixes.xyz), (a.fixes.arrival, b.fixes.arrival),
                 (a.depth.depth, b.depth.depth)):
        np.testing.assert_array_equal(x, y)
    assert a.fixes.source == b.fixes.source and a.report["fix_outliers"] == b.report["fix_outliers"]
    assert not np.array_equal(a.depth.depth, c.depth.depth)
    assert len(a.fixes) != len(c.fixes) or not np.allclose(a.fixes.xyz, c.fixes.xyz, equal_nan=True)


def test_bad_absolute_sensor_parameters_name_the_key():
    with pytest.raises(ValueError, match="dive.enabled needs calm water"):
        load_scenario("rectangle_waves", {"dive.enabled": True})
    with pytest.raises(ValueError, match="usbl.jump_max_m"):
        load_scenario("survey_usbl", {"usbl.jump_max_m": 10.0})
    with pytest.raises(ValueError, match="usbl.latency_max_s"):
        load_scenario("survey_usbl", {"usbl.latency_min_s": 3.0})
    with pytest.raises(ValueError, match="usbl.rate_hz"):
        load_scenario("survey_usbl", {"usbl.rate_hz": 0.0})
    with pytest.raises(ValueError, match="dive.surface_depth_m"):
        load_scenario("survey_usbl", {"dive.surface_depth_m": 5.0, "disturbance.vehicle_depth_m": 2.0})


def test_parameter_docs_list_every_parameter():
    doc = (ROOT / "docs" / "simulator_parameters.md").read_text()
    assert describe_parameters() in doc, "regenerate docs/simulator_parameters.md"


# ----------------------------------------------------------------------------- bag

def test_simulate_bag_round_trip(tmp_path):
    from rosbags.rosbag1 import Reader
    from gridnav import cli
    from gridnav.experiment import BAG_START_S
    from gridnav.io import read_bag
    from gridnav.io.bag_types import make_typestore

    scenario = short_survey(tmp_path)
    bag = tmp_path / "run.bag"
    assert cli.main(["simulate", str(scenario), "-o", str(tmp_path / "out"), "--bag", str(bag),
                     "-q"]) == 0
    # The same run (deterministic), as the bag has it: from BAG_START_S (ROS time 0 means unset).
    log = simulate(load_scenario(str(scenario))).shifted(BAG_START_S)
    assert BAG_START_S == 1000.0
    f, src = log.fixes, np.array(log.fixes.source)
    usbl, gps = np.flatnonzero(src == "usbl"), np.flatnonzero(src == "gps")
    assert len(usbl) > 100 and len(gps) > 20

    store = make_typestore()
    got = {}
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, rec_ns, raw in reader.messages():
            got.setdefault(conn.topic, []).append((rec_ns, store.deserialize_ros1(raw, conn.msgtype)))
    assert types["/usbl/pose"] == "geometry_msgs/msg/PoseWithCovarianceStamped"
    assert types["/gps/fix"] == "sensor_msgs/msg/NavSatFix"
    assert types["/pressure"] == "sensor_msgs/msg/FluidPressure"
    assert types["/ground_truth/odom"] == "nav_msgs/msg/Odometry"

    def stamp(msg):
        return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

    # USBL: header = measurement time, record = arrival time, pose = fix, covariance block = cov.
    msgs = got["/usbl/pose"]
    assert len(msgs) == len(usbl)
    assert [stamp(m) for _, m in msgs] == [seconds_to_ns(x) for x in f.t[usbl]]
    assert [r for r, _ in msgs] == [seconds_to_ns(x) for x in f.arrival[usbl]]
    pos = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z]
                    for _, m in msgs])
    np.testing.assert_allclose(pos, f.xyz[usbl], atol=1e-12)
    cov = np.array([m.pose.covariance.reshape(6, 6)[:3, :3] for _, m in msgs])
    np.testing.assert_allclose(cov, f.cov[usbl], rtol=1e-12)
    assert msgs[0][1].header.frame_id == "odom"

    # GPS: NavSatFix lat/lon back to ENU about the datum within 1 cm.
    msgs = got["/gps/fix"]
    assert len(msgs) == len(gps)
    assert [stamp(m) for _, m in msgs] == [seconds_to_ns(x) for x in f.t[gps]]
    assert [r for r, _ in msgs] == [seconds_to_ns(x) for x in f.arrival[gps]]
    d = log.report["datum"]
    lla = np.array([[m.latitude, m.longitude, m.altitude] for _, m in msgs])
    enu = geodetic_to_local_enu(lla[:, 0], lla[:, 1], lla[:, 2], (d["lat_deg"], d["lon_deg"], d["alt_m"]))
    assert np.max(np.abs(enu[:, :2] - f.xyz[gps, :2])) < 0.01
    assert np.max(np.abs(enu[:, 2])) < 0.01
    assert abs(lla[0, 0] - 47.6062) < 1e-3 and abs(lla[0, 1] + 122.349) < 1e-3
    m0 = msgs[0][1]
    assert m0.status.status == 0 and m0.position_covariance_type == 2
    np.testing.assert_allclose(m0.position_covariance.reshape(3, 3)[:2, :2], np.eye(2) * 2.25)

    # Pressure: Pa -> depth within 1 mm, stamps = sample times.
    msgs = got["/pressure"]
    assert len(msgs) == len(log.depth)
    pa = np.array([m.fluid_pressure for _, m in msgs])
    assert np.max(np.abs(pressure_to_depth(pa) - log.depth.depth)) < 1e-3
    assert [stamp(m) for _, m in msgs] == [r for r, _ in msgs] == [seconds_to_ns(x) for x in log.depth.t]
    assert msgs[0][1].variance == pytest.approx((1025 * 9.80665 * 0.01) ** 2)
    assert depth_to_pressure(0.0) == ATMOSPHERIC_PA

    # Truth z in the odometry.
    z = np.array([m.pose.pose.position.z for _, m in got["/ground_truth/odom"]])
    np.testing.assert_allclose(z, log.truth.z, atol=1e-12)

    # The reader still reads the bag (the new topics are not taken for DVL, IMU or truth).
    back = read_bag(bag)
    assert len(back.dvl) == len(log.dvl) and len(back.imu) == len(log.imu)
    assert back.report["truth_topic"] == "/ground_truth/odom"


def test_write_bag_rejects_unknown_fix_sources_and_gps_without_datum(tmp_path):
    from gridnav.io import write_bag
    log = simulate(load_scenario(str(short_survey(tmp_path))))
    log.report.pop("datum")
    with pytest.raises(ValueError, match="datum"):
        write_bag(log, tmp_path / "a.bag")
    assert not (tmp_path / "a.bag").exists()
    write_bag(log, tmp_path / "b.bag", datum=(47.6062, -122.349))
    log.fixes.source[0] = "marker"
    with pytest.raises(ValueError, match="marker"):
        write_bag(log, tmp_path / "c.bag", datum=(47.6062, -122.349))
