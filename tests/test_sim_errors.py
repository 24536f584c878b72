"""Tests of the simulator's error models taken from real logs (issue 17): the AHRS heading wander,
GNSS with a time-correlated error and dropouts, DVL repeated telemetry, short dives from near the
surface, and the scenarios compass_offset and harbour_gnss.

Statistics are measured from long simulated series on fixed seeds, with tolerances of about four
standard errors of the estimate (a pass is reproducible, not lucky).
"""
import math

import numpy as np
import pytest

from gridnav.angles import wrap_angle
from gridnav.sim import load_scenario, simulate
from gridnav.sim.depth_profile import DepthProfile
from gridnav.sim.fix_sensors import measure_gps
from gridnav.sim.params import DiveParams, DvlParams, GpsParams, ImuParams
from gridnav.sim.sensors import measure_dvl, measure_imu

DEG = math.pi / 180.0


def gm_fit(x, dt):
    """Stationary std and correlation time of a sampled first-order Gauss-Markov series x (n,),
    the time from the lag-one regression coefficient a = exp(-dt / tau)."""
    x = np.asarray(x, float)
    a = float(np.dot(x[1:], x[:-1]) / np.dot(x[:-1], x[:-1]))
    return float(np.std(x)), -dt / math.log(a)


def autocorrelation(x, lag):
    x = np.asarray(x, float) - np.mean(x)
    return float(np.dot(x[lag:], x[:-lag]) / np.dot(x, x))


# ----------------------------------------------------------------------------- heading wander

def test_heading_wander_has_the_configured_std_and_correlation_time():
    dt, n = 0.5, 400_000  # 200 000 s: about 1700 correlation times
    t = np.arange(n) * dt
    yaw = np.linspace(0.0, 40.0 * math.pi, n)  # the vehicle turns: wrapping must not matter
    p = ImuParams(rate_hz=10.0, yaw_noise_std_deg=0.0, yaw_bias_deg=110.0,
                  yaw_drift_deg_per_min=0.0, yaw_bias_rw_deg_per_sqrt_min=0.0,
                  gyro_noise_std_deg_s=0.0, gyro_bias_deg_s=0.0, gyro_bias_rw_deg_s_per_sqrt_s=0.0,
                  yaw_wander_std_deg=15.0, yaw_wander_tau_s=120.0)
    imu, info = measure_imu(t, yaw, np.zeros(n), p, np.random.default_rng(1),
                            wander_rng=np.random.default_rng(2))
    err = np.degrees(wrap_angle(imu.yaw - yaw - 110.0 * DEG))
    std, tau = gm_fit(err, dt)
    assert abs(np.mean(err)) < 1.5            # se of the mean: 15 sqrt(2 tau / T) = 0.52 deg
    assert abs(std - 15.0) < 0.8              # se about 0.26 deg
    assert abs(tau - 120.0) < 0.15 * 120.0    # se about 3.5 %
    assert abs(autocorrelation(err, int(120.0 / dt)) - math.exp(-1.0)) < 0.06
    # A magnetic error: the gyro does not see it, and the reported variance leaves it out.
    np.testing.assert_array_equal(imu.yaw_rate, np.zeros(n))
    np.testing.assert_array_equal(imu.yaw_var, np.zeros(n))
    assert info["imu_yaw_bias_range_deg"][0] < 110.0 - 30.0 < 110.0 + 30.0 < info["imu_yaw_bias_range_deg"][1]


def test_heading_wander_needs_its_stream():
    p = ImuParams(yaw_wander_std_deg=5.0)
    with pytest.raises(ValueError, match="yaw_wander_std_deg"):
        measure_imu(np.arange(10.0), np.zeros(10), np.zeros(10), p, np.random.default_rng(1))


# ----------------------------------------------------------------------------- GNSS

def gps_run(p, n=60_000, rate_hz=1.0, seed=3, depth=None):
    t = np.arange(n) / rate_hz
    xy = np.column_stack([np.linspace(0.0, 500.0, n), np.zeros(n)])
    depth = np.zeros(n) if depth is None else depth
    fixes, info = measure_gps(t, xy, depth, p, np.random.default_rng(seed), t_end=float(t[-1]),
                              err_seq=np.random.SeedSequence(seed + 100))
    keep = np.isin(t, fixes.t)
    return t, xy, fixes, info, keep


def test_gnss_correlated_error_has_the_configured_std_and_correlation_time():
    p = GpsParams(enabled=True, rate_hz=1.0, noise_std_m=0.0, error_std_m=0.5, error_tau_s=60.0)
    t, xy, fixes, info, keep = gps_run(p)  # 60 000 s: 1000 correlation times
    assert keep.all()
    err = fixes.xyz[:, :2] - xy
    for axis in range(2):
        std, tau = gm_fit(err[:, axis], 1.0)
        assert abs(std - 0.5) < 0.04          # se about 0.011 m
        assert abs(tau - 60.0) < 0.15 * 60.0  # se about 4 %
        assert abs(autocorrelation(err[:, axis], 60) - math.exp(-1.0)) < 0.08
    assert abs(np.corrcoef(err[:, 0], err[:, 1])[0, 1]) < 0.1  # axes independent
    # Reported: the total std (white + correlated), as a receiver reports it.
    np.testing.assert_allclose(fixes.cov[:, :2, :2], np.broadcast_to(np.eye(2) * 0.25, (len(fixes), 2, 2)))
    assert np.isnan(fixes.xyz[:, 2]).all()


def test_gnss_white_noise_draws_do_not_change_when_the_correlated_error_is_added():
    base = GpsParams(enabled=True, noise_std_m=1.0)
    _, xy, plain, _, _ = gps_run(base, n=500)
    _, _, both, _, _ = gps_run(GpsParams(enabled=True, noise_std_m=1.0, error_std_m=0.5), n=500)
    from gridnav.sim.fix_sensors import gauss_markov
    t = np.arange(500.0)
    g = gauss_markov(t, 0.5, 60.0, np.random.default_rng(np.random.SeedSequence(103).spawn(3)[0]))
    np.testing.assert_allclose(both.xyz[:, :2] - g, plain.xyz[:, :2], atol=1e-12)


def test_gnss_dropouts_and_outages():
    p = GpsParams(enabled=True, noise_std_m=0.1, dropout_prob=0.1, outage_rate_per_h=6.0,
                  outage_mean_s=20.0)
    t, _, fixes, info, keep = gps_run(p, n=36_000)  # 10 h: about 60 outages
    outages = info["gps_outages"]
    assert 35 <= len(outages) <= 90
    inside = np.zeros(len(t), bool)
    for start, length in outages:
        inside |= (t >= start) & (t < start + length)
    assert not (keep & inside).any()                       # nothing during an outage
    free = ~inside
    dropped = np.mean(~keep[free])
    assert abs(dropped - 0.1) < 0.012                      # se about 0.0017
    assert info["gps_dropped_random"] + info["gps_dropped_outage"] + len(fixes) == len(t)
    # Under water: no fix whatever the draws.
    t2 = t[:1000]
    under = (t2 > 100) & (t2 < 200)
    _, _, _, _, keep2 = gps_run(p, n=1000, depth=np.where(under, 2.0, 0.0))
    assert not keep2[under].any() and keep2[~under].mean() > 0.5


def test_gnss_error_model_needs_its_stream():
    p = GpsParams(enabled=True, dropout_prob=0.1)
    with pytest.raises(ValueError, match="gps.error_std_m, gps.dropout_prob"):
        measure_gps(np.arange(5.0), np.zeros((5, 2)), np.zeros(5), p, np.random.default_rng(1))


# ----------------------------------------------------------------------------- DVL

def test_dvl_repeated_telemetry():
    n = 20_000
    t = np.arange(n) / 5.0
    nu = np.column_stack([np.sin(t), np.cos(0.3 * t), np.zeros(n)])
    p = DvlParams(rate_hz=5.0, repeat_prob=0.1)
    plain, _ = measure_dvl(t, nu, np.zeros(n), DvlParams(rate_hz=5.0), False, 5.0,
                           np.random.default_rng(4))
    rep, counts = measure_dvl(t, nu, np.zeros(n), p, False, 5.0, np.random.default_rng(4),
                              repeat_rng=np.random.default_rng(5))
    np.testing.assert_array_equal(rep.t, t)                      # own time stamps
    same = np.all(rep.v_body[1:] == rep.v_body[:-1], axis=1)     # the same sample sent twice
    assert abs(np.mean(same) - 0.1) < 0.01                       # se about 0.002
    assert counts["dvl_repeated"] == int(same.sum())
    # A repeat carries the last message's whole sample; every other message is the new ping.
    k = np.flatnonzero(same) + 1
    np.testing.assert_array_equal(rep.valid[k], rep.valid[k - 1])
    np.testing.assert_array_equal(rep.cov[k], rep.cov[k - 1])
    fresh = np.ones(n, bool)
    fresh[k] = False
    np.testing.assert_array_equal(rep.v_body[fresh], plain.v_body[fresh])
    with pytest.raises(ValueError, match="repeat_prob"):
        measure_dvl(t, nu, np.zeros(n), p, False, 5.0, np.random.default_rng(4))


# ----------------------------------------------------------------------------- dives

def test_excursions_dive_and_come_back():
    p = DiveParams(excursions=[(10.0, 30.0)], excursion_depth_m=2.0, descent_rate_mps=0.3,
                   ascent_rate_mps=0.5)
    prof = DepthProfile(p, 0.15)
    t = np.arange(0.0, 60.0, 0.01)
    d = prof.depth(t)
    assert prof.varies and not prof.enabled
    assert d[t < 10].max() == pytest.approx(0.15) and d[t > 40].max() == pytest.approx(0.15)
    assert d.max() == pytest.approx(2.15)
    # w integrates to the depth: z(t) = z(0) + int w dt.
    z = -0.15 + np.concatenate([[0.0], np.cumsum(prof.vertical_velocity(t)[:-1]) * 0.01])
    np.testing.assert_allclose(z, prof.z(t), atol=0.01)


def test_excursion_parameters_are_checked():
    with pytest.raises(ValueError, match=r"dive.excursions\[1\].*overlaps"):
        load_scenario("harbour_gnss", {"dive.excursions": [[10.0, 30.0], [30.0, 5.0]]})
    with pytest.raises(ValueError, match="dive.excursion_depth_m"):
        load_scenario("harbour_gnss", {"dive.excursion_depth_m": 10.0})
    with pytest.raises(ValueError, match="dive.excursions need calm water"):
        load_scenario("rectangle_waves", {"dive.excursions": [[1.0, 2.0]]})
    with pytest.raises(ValueError, match=r"gps.error_std_m must be in \[0, 100\]"):
        load_scenario("harbour_gnss", {"gps.error_std_m": -1.0})
    with pytest.raises(ValueError, match=r"imu.yaw_wander_tau_s must be in \[1, "):
        load_scenario("harbour_gnss", {"imu.yaw_wander_tau_s": 0.0})


# ----------------------------------------------------------------------------- streams

def test_new_error_models_leave_the_other_streams_alone():
    base = simulate(load_scenario("circle", {"duration_s": 20.0}), seed=2)
    on = simulate(load_scenario("circle", {"duration_s": 20.0, "imu.yaw_wander_std_deg": 15.0,
                                           "dvl.repeat_prob": 0.2}), seed=2)
    np.testing.assert_array_equal(base.truth.xy, on.truth.xy)
    np.testing.assert_array_equal(base.imu.yaw_rate, on.imu.yaw_rate)
    assert not np.array_equal(base.imu.yaw, on.imu.yaw)
    fresh = np.r_[True, np.any(on.dvl.v_body[1:] != on.dvl.v_body[:-1], axis=1)]
    assert 0 < np.count_nonzero(~fresh) == on.report["dvl_repeated"]
    np.testing.assert_array_equal(base.dvl.v_body[fresh], on.dvl.v_body[fresh])


# ----------------------------------------------------------------------------- scenarios

def test_compass_offset_scenario(tmp_path):
    from gridnav import cli
    out = tmp_path / "co"
    assert cli.main(["simulate", "compass_offset", "-o", str(out), "-q", "--duration", "60",
                     "--fix-period", "20"]) == 0
    status = [line.split(",")[6] for line in (out / "fixes.csv").read_text().splitlines()[1:]]
    assert status.count("used") == 4 and status.count("withheld") > 50  # t = 0, 20, 40, 60 s
    log = simulate(load_scenario("compass_offset"), seed=1)
    r = log.report
    assert r["duration_s"] == pytest.approx(420.0)
    assert r["distance_m"] > 150.0
    # Heading 110 deg off, wandering by tens of degrees around it.
    lo, hi = r["imu_yaw_bias_range_deg"]
    assert 30.0 < lo < 110.0 < hi < 190.0 and hi - lo > 30.0
    assert np.all(log.truth.z > -0.3)                       # on the surface
    f = log.fixes
    assert set(f.source) == {"gps"}
    assert 0.9 * 420 < len(f) < 420                         # 1 Hz, a few dropped
    truth = np.column_stack([np.interp(f.t, log.truth.t, log.truth.xy[:, i]) for i in range(2)])
    err = np.hypot(*(f.xyz[:, :2] - truth).T)
    assert 0.2 < np.sqrt(np.mean(err ** 2)) < 1.5           # 0.3 m white + 0.5 m correlated


def test_harbour_gnss_scenario_runs_with_a_bag(tmp_path):
    from rosbags.rosbag1 import Reader
    from gridnav import cli
    out = tmp_path / "out"
    bag = tmp_path / "harbour.bag"
    assert cli.main(["simulate", "harbour_gnss", "-o", str(out), "--bag", str(bag), "-q",
                     "--fix-period", "20", "--duration", "90"]) == 0
    assert (out / "metrics.json").is_file() and (out / "trajectory.csv").is_file()
    with Reader(bag) as reader:
        topics = {c.topic: c.msgcount for c in reader.connections}
    assert topics["/gps/fix"] == len(simulate(load_scenario("harbour_gnss", {"duration_s": 90.0})).fixes)
    log = simulate(load_scenario("harbour_gnss"))
    r = log.report
    assert r["dvl_repeated"] > 50                            # 10 % of 1200 pings
    assert r["depth_profile"]["excursions"] == [[70.0, 30.0], [165.0, 25.0]]
    # GNSS at 2 Hz at the surface, none while ducked under.
    t = log.fixes.t
    assert not np.any((t > 80.0) & (t < 90.0)) and not np.any((t > 175.0) & (t < 180.0))
    assert 2.0 * 240 * 0.7 < len(t) < 2.0 * 240
    assert np.min(log.truth.z) == pytest.approx(-2.15, abs=0.01)


def test_true_heading_offset_is_what_the_estimators_should_add():
    from gridnav.sim import true_heading_offset
    quiet = {"duration_s": 30.0, "imu.yaw_bias_deg": 130.0, "imu.yaw_drift_deg_per_min": 0.0,
             "imu.yaw_bias_rw_deg_per_sqrt_min": 0.0, "imu.yaw_noise_std_deg": 0.0,
             "dvl.mount_yaw_error_deg": 2.0}
    log = simulate(load_scenario("circle", quiet), seed=1)
    t = log.dvl.t
    # AHRS 130 deg ahead, DVL velocity turned 2 deg clockwise: add -130 + 2 deg to the AHRS yaw.
    np.testing.assert_allclose(np.degrees(true_heading_offset(log, t)), -128.0, atol=1e-6)
    log = simulate(load_scenario("circle", {**quiet, "imu.yaw_wander_std_deg": 10.0}), seed=1)
    wander = np.degrees(true_heading_offset(log, t)) + 128.0
    assert 0.5 < np.ptp(wander) < 40.0
    import dataclasses
    assert true_heading_offset(dataclasses.replace(log, truth=None), t) is None


def test_set_takes_arrays_on_the_command_line(tmp_path, capsys):
    from gridnav import cli
    out = tmp_path / "c"
    assert cli.main(["simulate", "circle", "-o", str(out), "-q", "--duration", "20",
                     "--set", "dive.excursions=[[5, 10]]", "--set", "dive.excursion_depth_m=0.5"]) == 0
    import json
    entry = json.loads((out / "metrics.json").read_text())["circle"]
    assert entry["grid"]["rmse_m"] < 0.5
    assert cli._parse_sets(["dive.excursions=[]"], "--set") == {"dive.excursions": []}
    assert cli.main(["simulate", "circle", "-o", str(tmp_path / "d"), "-q",
                     "--set", "dive.excursions=[[5,10"]) == 2
    assert "--set dive.excursions: '[[5,10' is not an array" in capsys.readouterr().err
