"""The streaming estimator's Python API over the C++ core: samples, parameters, both entry points."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import gridnav
from gridnav import DvlSample, EstimateOutput, ImuSample, _core
from gridnav.pipeline import EstimatorConfig, StreamingEstimator, run_log
from gridnav.sim import load_scenario, simulate

from test_core import _counter_advance_during, _gil_holding_advance

SMALL = EstimatorConfig(nx=16, ny=16, settle_steps=200)


@pytest.fixture(scope="module")
def short_log():
    return simulate(load_scenario("circle", {"duration_s": 40}), seed=3)


def test_every_config_field_reaches_the_core_params():
    """EstimatorConfig and the C++ EstimatorParams share their names; each value arrives."""
    config = EstimatorConfig(nx=20, ny=18, I=0.31, T=0.04, sigma=0.22, tau=0.9, metric="exact", method="dense",
                             seed=5, alpha=0.5, beta=0.1, gamma=1.5, settle_steps=123, max_shift=0.05, ekf=False,
                             process_noise_covariance=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
                             initial_estimate_covariance=[1e-3] * 6, default_dvl_std=0.03, default_yaw_std=0.02,
                             default_yaw_rate_std=0.01, use_yaw_rate=False, heading_bias_std=0.04,
                             dvl_scale_std=0.02, max_speed_mps=3.0, max_gap_s=4.0, max_imu_gap_s=0.4,
                             max_latency_s=0.6, initial_position=(1.5, -2.0), modules=3, module_ratio=1.5,
                             module_orientation_step=0.2, phase_tolerance=0.04, decode_range_m=300.0,
                             module_feedback=False, noise_std=0.1)
    params = config.to_params()
    # modules, module_ratio and module_orientation_step arrive as the modules' specs.
    assert params.modules == [(0.5 / 1.5 ** m, 0.1 + 0.2 * m, 20, 18) for m in range(3)]
    for f in dataclasses.fields(EstimatorConfig):
        if f.name in ("modules", "module_ratio", "module_orientation_step"):
            continue
        got, want = getattr(params, f.name), getattr(config, f.name)
        if f.name in ("process_noise_covariance", "initial_estimate_covariance"):
            np.testing.assert_array_equal(got, np.diag(want))
        elif f.name in ("initial_position", "record_cells"):
            np.testing.assert_array_equal(got, want)
        else:
            assert got == want, f.name
    assert {f.name for f in dataclasses.fields(EstimatorConfig)} - {"module_ratio", "module_orientation_step"} \
        <= set(dir(params))


def test_core_params_are_validated_by_name():
    params = EstimatorConfig().to_params()
    params.max_imu_gap_s = 2.0  # > max_latency_s
    with pytest.raises(ValueError, match="max_latency_s"):
        _core.StreamingEstimator(params)
    params = EstimatorConfig().to_params()
    params.alpha = 200.0
    with pytest.raises(ValueError, match="sub-steps"):
        params.validate()
    with pytest.raises(ValueError, match="seed"):
        params.seed = -1
    with pytest.raises(ValueError, match="process_noise_covariance"):
        params.process_noise_covariance = [1, 2, 3]
    with pytest.raises(ValueError, match="unknown metric|metric"):
        params.metric = "euclid"


def test_samples_are_one_type_for_reader_node_and_estimator(short_log):
    s = short_log.dvl.sample(3)
    assert isinstance(s, DvlSample)
    assert s.t == short_log.dvl.t[3] and s.valid == bool(short_log.dvl.valid[3])
    np.testing.assert_array_equal(s.v_body, short_log.dvl.v_body[3])
    np.testing.assert_array_equal(s.cov, short_log.dvl.cov[3])
    h = short_log.imu.sample(7)
    assert isinstance(h, ImuSample) and (h.t, h.yaw) == (short_log.imu.t[7], short_log.imu.yaw[7])
    assert len(list(short_log.imu)) == len(short_log.imu)
    assert DvlSample(1.0, [0.1, 0.0, 0.0]).cov is None  # unknown covariance
    with pytest.raises(ValueError, match=r"v_body must have shape \(3,\)"):
        DvlSample(1.0, [0.1, 0.0])
    with pytest.raises(ValueError, match=r"cov must have shape \(3, 3\)"):
        DvlSample(1.0, [0.1, 0.0, 0.0], True, np.eye(2))


def test_typed_samples_and_arguments_give_the_same_outputs(short_log):
    a, b = StreamingEstimator(SMALL), StreamingEstimator(SMALL)
    events = sorted([(t, 0, i) for i, t in enumerate(short_log.imu.t)] +
                    [(t, 1, i) for i, t in enumerate(short_log.dvl.t)])
    for _, kind, i in events:
        if kind == 0:
            a.add_imu(short_log.imu.sample(i))
            im = short_log.imu
            b.add_imu(im.t[i], im.yaw[i], im.yaw_rate[i], im.yaw_var[i], im.yaw_rate_var[i])
        else:
            a.add_dvl(short_log.dvl.sample(i))
            d = short_log.dvl
            b.add_dvl(d.t[i], d.v_body[i], bool(d.valid[i]), d.cov[i])
    out_a, out_b = a.poll() + a.flush(), b.poll() + b.flush()
    assert len(out_a) == len(out_b) == len(short_log.dvl)
    for x, y in zip(out_a, out_b):
        np.testing.assert_array_equal(x.grid_xy, y.grid_xy)
        np.testing.assert_array_equal(x.ekf_cov, y.ekf_cov)
    assert a.stats == b.stats


def test_wrong_shapes_are_refused_before_anything_is_counted():
    est = StreamingEstimator(SMALL)
    with pytest.raises(ValueError, match=r"v_body must have shape \(3,\) \(m/s, body FLU\), got shape \(2,\)"):
        est.add_dvl(1.0, [0.1, 0.2])
    with pytest.raises(ValueError, match=r"cov must have shape \(3, 3\) \(\(m/s\)\^2, body FLU\), got shape \(2, 2\)"):
        est.add_dvl(1.0, [0.1, 0.2, 0.0], True, np.eye(2))
    assert est.stats["dvl_received"] == 0 and est.pending_count == 0


def test_outputs_carry_what_the_node_publishes(short_log):
    res = run_log(short_log, SMALL, n_snapshots=0)
    n = len(res.t)
    assert res.ekf_state.shape == (n, 6) and res.ekf_cov.shape == (n, 6, 6)
    np.testing.assert_array_equal(res.ekf_state[:, :2], res.ekf_xy)
    np.testing.assert_array_equal(res.dvl_cov, short_log.dvl.cov[:n])  # every sample processed here
    np.testing.assert_array_equal(res.v_body, short_log.dvl.v_body[:n])
    assert np.all(res.heading_var > 0)
    # The simulated AHRS reports its variance: the covariance model used it, not the default.
    assert np.all(res.heading_var == short_log.imu.yaw_var[0])
    assert short_log.imu.yaw_var[0] != SMALL.default_yaw_std ** 2
    # EKF covariances stay symmetric positive semidefinite.
    assert np.max(np.abs(res.ekf_cov - res.ekf_cov.transpose(0, 2, 1))) == 0.0
    assert np.min(np.linalg.eigvalsh(res.ekf_cov)) > -1e-12


def test_batch_in_pieces_equals_batch_in_one(short_log):
    whole = run_log(short_log, SMALL, n_snapshots=5)
    fractions = []
    pieces = run_log(short_log, SMALL, n_snapshots=5, progress=fractions.append)
    assert len(fractions) > 5 and fractions[-1] == 1.0  # really fed in pieces
    np.testing.assert_array_equal(pieces.grid_xy, whole.grid_xy)
    np.testing.assert_array_equal(pieces.ekf_cov, whole.ekf_cov)
    assert [t for t, _ in pieces.snapshots] == [t for t, _ in whole.snapshots]
    assert len(whole.snapshots) == 5
    for (_, a), (_, b) in zip(pieces.snapshots, whole.snapshots):
        np.testing.assert_array_equal(a, b)
    assert pieces.stats == whole.stats


def test_unsorted_series_are_merged_by_stamp(short_log):
    """A log whose arrays are not in stamp order replays as if they were (a sort, not a merge)."""
    rng = np.random.default_rng(0)
    perm_i, perm_d = rng.permutation(len(short_log.imu)), rng.permutation(len(short_log.dvl))
    shuffled = dataclasses.replace(
        short_log,
        imu=gridnav.data.ImuSamples(t=short_log.imu.t[perm_i], yaw=short_log.imu.yaw[perm_i],
                                    yaw_rate=short_log.imu.yaw_rate[perm_i], yaw_var=short_log.imu.yaw_var[perm_i],
                                    yaw_rate_var=short_log.imu.yaw_rate_var[perm_i]),
        dvl=gridnav.data.DvlSamples(t=short_log.dvl.t[perm_d], v_body=short_log.dvl.v_body[perm_d],
                                    valid=short_log.dvl.valid[perm_d], cov=short_log.dvl.cov[perm_d]))
    a = run_log(short_log, SMALL, n_snapshots=0)
    b = run_log(shuffled, SMALL, n_snapshots=0)
    np.testing.assert_array_equal(a.grid_xy, b.grid_xy)
    np.testing.assert_array_equal(a.ekf_state, b.ekf_state)


def test_callback_sees_every_output_once(short_log):
    seen = []
    est = StreamingEstimator(SMALL, on_output=seen.append)
    for s in short_log.imu:
        est.add_imu(s)
        if len(seen) > 3:
            break
    for s in short_log.dvl:
        est.add_dvl(s)
    polled = est.poll() + est.flush()
    assert len(seen) == len(polled) > 0
    assert [o.t for o in seen] == [o.t for o in polled]


def test_estimate_output_round_trips_its_fields():
    out = EstimateOutput(t=2.0, valid=True, heading=0.5, v_body=[0.1, 0.2, 0.0], grid_xy=[1, 2], dr_xy=[3, 4],
                         grid_cov=np.eye(2), heading_var=1e-4, dvl_cov=np.eye(3) * 4e-4)
    assert out.ekf_state is None and out.ekf_cov is None
    np.testing.assert_array_equal(out.dvl_cov, np.eye(3) * 4e-4)
    with pytest.raises(ValueError, match="both"):
        EstimateOutput(t=2.0, valid=True, heading=0.5, v_body=[0.1, 0.2, 0.0], grid_xy=[1, 2], dr_xy=[3, 4],
                       grid_cov=np.eye(2), ekf_state=np.zeros(6))


def test_batch_run_releases_the_gil():
    log = simulate(load_scenario("lawnmower"), seed=1)
    est = StreamingEstimator(SMALL)
    advance = _counter_advance_during(
        lambda: est.run(log.imu.t, log.imu.yaw, log.imu.yaw_rate, log.imu.yaw_var, log.imu.yaw_rate_var,
                        log.dvl.t, log.dvl.v_body, log.dvl.valid, log.dvl.cov))
    assert est.stats["dvl_processed"] > 4000
    held = _gil_holding_advance()
    assert advance > 20000
    assert advance > 5 * held


def test_heading_variance_reported_by_the_imu_is_used():
    est = StreamingEstimator(SMALL)
    est.add_imu(0.0, 0.0, math.nan, 4e-4)
    est.add_dvl(0.05, [0.2, 0.0, 0.0])
    est.add_imu(0.1, 0.0, math.nan, 4e-4)
    est.add_dvl(0.15, [0.2, 0.0, 0.0])
    est.add_imu(0.2, 0.0, math.nan, 9e-4)
    outs = est.poll()
    assert [o.heading_var for o in outs] == [4e-4, 4e-4]
