"""Several grid modules from Python: gridnav.GridModules, the phase decoder, neural noise, and
`modules` in the estimator configuration (the C++ side is tested in cpp/tests/test_modules.cpp).
"""
import dataclasses
import math

import numpy as np
import pytest

from gridnav import GridModules, analysis as ga
from gridnav.pipeline import EstimatorConfig, StreamingEstimator, run_log
from gridnav.sim import load_scenario, simulate


def walk(steps, speed=0.4, seed=0, dt=0.1):
    """World velocities (steps, 2) m/s of a smooth random walk and its positions (steps + 1, 2)."""
    rng = np.random.default_rng(seed)
    heading = np.cumsum(rng.normal(0.0, 0.08, steps))
    v = speed * np.c_[np.cos(heading), np.sin(heading)]
    return v, np.vstack([np.zeros(2), np.cumsum(v * dt, axis=0)])


# --------------------------------------------------------------------------- GridModules
def test_default_modules_follow_the_stensola_ratio_and_decode_over_500_m():
    spacings = GridModules.default_spacings(5)
    assert spacings == pytest.approx([math.sqrt(2.0) ** m for m in range(5)])
    g = GridModules()
    assert g.size == 5 and g.spacings == pytest.approx(spacings)
    assert np.diff(g.orientations) == pytest.approx([math.radians(7.0)] * 4)
    assert GridModules.unambiguous_range(spacings, search_limit=600.0) > 500.0
    # One module repeats every spacing: its range is below one spacing.
    assert GridModules.unambiguous_range([1.0]) < 1.0


def test_phases_alone_decode_a_long_path_without_a_prior():
    v, truth = walk(3000, seed=1)  # 300 s, ~120 m of path
    g = GridModules(position=(3.0, -2.0))
    g.update_many(v, 0.1)
    end = truth[-1] + (3.0, -2.0)
    assert np.linalg.norm(end - (3.0, -2.0)) > 5.0, "the walk must leave several spacings behind"
    d = g.decode()
    assert d["confident"]
    assert d["max_residual"] < 0.05
    assert d["runner_up"] > d["max_residual"]
    np.testing.assert_allclose(d["position"], end, atol=0.1)
    # From a hint two spacings off, decode_near finds the same position.
    near = g.decode_near(end + (2.9, 0.0))
    np.testing.assert_allclose(near["position"], d["position"], atol=1e-6)


def test_every_module_integrates_the_same_velocity():
    v, truth = walk(500, seed=2)
    g = GridModules(spacings=[1.0, 1.5, 2.2])
    g.update_many(v, 0.1)
    for k in range(g.size):
        np.testing.assert_allclose(g.module(k).position, truth[-1], atol=0.05)
    # update() one step at a time is update_many's loop.
    h = GridModules(spacings=[1.0, 1.5, 2.2])
    for row in v:
        h.update(row[0], row[1], 0.1)
    for k in range(g.size):
        np.testing.assert_array_equal(h.module(k).network.activity, g.module(k).network.activity)


def test_reanchor_makes_every_phase_encode_the_position_and_shift_moves_the_decode():
    g = GridModules(spacings=[1.0, 1.4, 2.0])
    v, _ = walk(200, seed=3)
    g.update_many(v, 0.1)
    g.reanchor((10.0, 5.0))
    np.testing.assert_allclose(g.decode()["position"], (10.0, 5.0), atol=0.05)
    g.shift((0.3, -0.2))
    np.testing.assert_allclose(g.decode()["position"], (10.3, 4.8), atol=0.05)


def test_neural_noise_is_seeded_and_diffuses_the_bump():
    def ends(noise, seed):
        g = GridModules(spacings=[1.0], nx=16, ny=16, noise_std=noise, seed=seed)
        g.update_many(np.zeros((400, 2)), 0.1)
        return g.module(0).position, g.module(0).network.activity.copy()

    quiet_pos, _ = ends(0.0, 0)
    np.testing.assert_allclose(quiet_pos, 0.0, atol=1e-9)  # at rest without noise the bump stays
    a_pos, a_act = ends(0.5, 7)
    b_pos, b_act = ends(0.5, 7)
    np.testing.assert_array_equal(a_act, b_act)  # same seed, same noise
    c_pos, c_act = ends(0.5, 8)
    assert not np.array_equal(a_act, c_act)
    drifts = [np.linalg.norm(ends(0.5, s)[0]) for s in range(6)]
    assert np.mean(drifts) > 1e-3, "noise must move the bump"
    assert np.isfinite(a_act).all() and a_act.min() >= 0.0


@pytest.mark.parametrize("kwargs, match", [
    (dict(spacings=[1.0, -2.0]), "spacings must be finite and > 0"),
    (dict(spacings=[1.0, float("nan")]), "spacings must be finite and > 0"),
    (dict(noise_std=-0.1), "noise_std"),
    (dict(seed=-1), "seed must be a non-negative integer"),
    (dict(phase_tolerance=0.7), "phase_tolerance"),
    (dict(decode_range_m=0.0), "decode_range_m"),
])
def test_bad_module_parameters_raise_value_errors_naming_them(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GridModules(**kwargs)


def test_update_many_runs_module_by_module_with_the_result_of_row_by_row_updates():
    rng = np.random.default_rng(4)
    v = rng.normal(0.0, 0.3, (200, 2))
    dt = rng.uniform(0.05, 0.15, 200)
    batch = GridModules(spacings=[1.0, 1.5, 2.2], nx=16, ny=16, noise_std=0.2, seed=3)
    rows = GridModules(spacings=[1.0, 1.5, 2.2], nx=16, ny=16, noise_std=0.2, seed=3)
    batch.update_many(v, dt)
    for k in range(len(v)):
        rows.update_many(v[k:k + 1], dt[k])
    for m in range(3):  # bit for bit: the modules are independent, each with its own noise stream
        np.testing.assert_array_equal(batch.module(m).network.activity, rows.module(m).network.activity)
        np.testing.assert_array_equal(batch.module(m).position, rows.module(m).position)


def test_bad_range_and_spacing_arguments_raise_value_errors():
    with pytest.raises(ValueError, match="search_limit must be finite and > 0"):
        GridModules.unambiguous_range([1.0, 1.5], search_limit=float("nan"))
    with pytest.raises(ValueError, match="search_limit must be finite and > 0"):
        GridModules.unambiguous_range([1.0, 1.5], search_limit=-1.0)
    with pytest.raises(ValueError, match="tolerance must be in"):
        GridModules.theoretical_range([1.0, 1.5], tolerance=0.7)
    with pytest.raises(ValueError, match="at least one module"):
        GridModules.theoretical_range([])
    with pytest.raises(ValueError, match="finest must be a finite spacing > 0"):
        GridModules.default_spacings(3, 0.0)
    with pytest.raises(ValueError, match="M must be >= 1"):
        GridModules.default_spacings(0)


def test_warm_decode_needs_no_search_and_a_wide_square_is_ambiguous():
    """Near the truth one candidate is enough; three modules (range 22.5 m) searched over 500 m
    find aliases, so the global decode says so and is not confident."""
    g = GridModules(spacings=GridModules.default_spacings(3), nx=16, ny=16)
    g.update_many(np.tile([0.3, 0.1], (100, 1)), 0.1)
    near = g.decode_near(g.anchor + [3.2, 1.1])
    assert near["candidates"] == 1 and near["confident"] and not near["ambiguous"]
    wide = g.decode()
    assert wide["ambiguous"] and not wide["confident"] and wide["candidates"] > 1000


def test_without_feedback_a_straight_run_never_jumps_to_an_alias():
    """Three modules, no feedback, noise-free: the finest module's integration error grows the
    residual along a 135 m straight run. The decode must follow the track (warm, while the phases
    agree) or report a failure, never output an alias of the code (before: a 164 m jump)."""
    from gridnav.data import DvlSamples, ImuSamples, SensorLog
    n = 2500
    t = np.arange(n) * 0.1
    heading = np.full(n, math.atan2(0.2, 0.5))
    log = SensorLog(dvl=DvlSamples(t=t, v_body=np.tile([math.hypot(0.5, 0.2), 0.0, 0.0], (n, 1)),
                                   valid=np.ones(n, bool), cov=np.tile(np.eye(3) * 1e-6, (n, 1, 1))),
                    imu=ImuSamples(t=np.arange(0.0, t[-1] + 0.1, 0.02), yaw=np.full(len(np.arange(0.0, t[-1] + 0.1,
                                                                                          0.02)), heading[0])),
                    name="straight")
    res = run_log(log, EstimatorConfig(modules=3, module_feedback=False, ekf=False, fusion=False), n_snapshots=0)
    jumps = np.hypot(*np.diff(res.grid_xy, axis=0).T)
    assert np.max(jumps) < 0.2  # 0.054 m per 0.1 s step: no jump
    assert np.max(np.hypot(*(res.grid_xy - res.dr_xy).T)) < 1.0
    assert np.hypot(*res.dr_xy[-1]) > 130.0


def test_bad_module_index_and_velocities():
    g = GridModules(spacings=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"module must be in \[0, 2\)"):
        g.module(2)
    with pytest.raises(ValueError, match="row 1"):
        g.update_many([[0.1, 0.0], [float("inf"), 0.0]], 0.1)


# --------------------------------------------------------------------------- rate maps per module
def test_each_modules_cells_have_its_own_spacing():
    """A cell of each module, mapped along a dense walk: hexagonal, spacing 1/alpha_m within 5 %."""
    _, pos, vel = ga.random_walk(1000.0, 0.1, box=(0.0, 7.0, 0.0, 7.0), seed=4)
    g = GridModules(spacings=[1.0, 1.5], nx=16, ny=16, position=pos[0])
    rates = {k: [] for k in range(g.size)}
    for row in vel:
        g.update(row[0], row[1], 0.1)
        for k in range(g.size):
            rates[k].append(g.module(k).network.activity[40])
    for k, spacing in enumerate(g.spacings):
        rate_map = ga.rate_map(pos, np.array(rates[k]), extent=(0.0, 7.0, 0.0, 7.0))
        score = ga.grid_score(ga.autocorrelogram(rate_map))
        assert score.gridness > 0.8, (k, score)
        assert score.spacing_m == pytest.approx(spacing, rel=0.05), (k, score)


# --------------------------------------------------------------------------- in the estimator
@pytest.fixture(scope="module")
def lawnmower():
    return simulate(load_scenario("lawnmower"), seed=1)


def test_modules_config_builds_the_specs():
    assert EstimatorConfig().module_specs() == []
    specs = EstimatorConfig(modules=3, alpha=2.0, beta=0.1).module_specs()
    assert [s[0] for s in specs] == pytest.approx([2.0, 2.0 / math.sqrt(2.0), 1.0])
    assert [s[1] for s in specs] == pytest.approx([0.1 + m * math.radians(7.0) for m in range(3)])
    listed = EstimatorConfig(modules=[0.8, 1.3], nx=20, ny=24).module_specs()
    assert listed == [(1.25, 0.0, 20, 24), (1.0 / 1.3, math.radians(7.0), 20, 24)]


@pytest.mark.parametrize("kwargs, match", [
    (dict(modules=0), "modules"),
    (dict(modules="5"), "modules"),
    (dict(modules=[1.0, -1.0]), "modules"),
    (dict(modules=[]), "modules"),
    (dict(module_ratio="x"), "module_ratio"),
    (dict(module_feedback=1), "module_feedback"),
    (dict(modules=3, module_ratio=1.0), "module_ratio must be a finite number > 1"),
    (dict(modules=3, module_ratio=float("nan")), "module_ratio must be a finite number > 1"),
    (dict(modules=3, module_orientation_step=float("inf")), "module_orientation_step must be a finite number"),
    (dict(modules=[1.0, float("inf")]), "modules"),
    (dict(phase_tolerance=0.7), r"phase_tolerance must be in \(0, 0.5\)"),  # checked with one module too
    (dict(decode_range_m=-1.0), "decode_range_m must be finite and > 0"),
    (dict(modules=3, decode_range_m=3.0), "decode_range_m must be at least twice the coarsest grid spacing"),
])
def test_bad_modules_config_raises_value_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        EstimatorConfig(**kwargs)


def test_phase_decoded_grid_estimate_tracks_the_single_module_one(lawnmower):
    one = run_log(lawnmower, EstimatorConfig(), n_snapshots=0)
    five = run_log(lawnmower, EstimatorConfig(modules=5), n_snapshots=0)
    np.testing.assert_array_equal(one.t, five.t)
    # The phase-decoded position is the same dead reckoning within millimetres (no neural noise).
    assert np.max(np.linalg.norm(five.grid_xy - one.grid_xy, axis=1)) < 0.01
    assert np.max(five.phase_residual) < 0.05
    np.testing.assert_array_equal(one.phase_residual, 0.0)
    np.testing.assert_array_equal(five.dr_xy, one.dr_xy)  # dead reckoning does not see the modules


def test_estimator_exposes_every_modules_activity(lawnmower):
    est = StreamingEstimator(EstimatorConfig(modules=[1.0, 1.7], nx=20, ny=20))
    assert est.module_count == 2
    for k in range(2):
        a = est.activity_grid(k)
        assert a.shape == (20, 20) and a.max() > 4 * a.mean()  # one bump
    assert not np.array_equal(est.activity_grid(0), est.activity_grid(1))
    with pytest.raises((ValueError, IndexError), match="module 2"):
        est.activity_grid(2)
    assert StreamingEstimator(EstimatorConfig()).module_count == 1


def test_noise_with_feedback_keeps_the_modules_consistent():
    """Under neural noise, modules without feedback lose their common phase (the decode fails,
    errors of many spacings); with the place-cell feedback they stay consistent."""
    from gridnav.data import DvlSamples, ImuSamples, SensorLog
    steps = 3000
    t = np.arange(steps) * 0.1
    heading = np.cumsum(np.random.default_rng(5).normal(0, 0.05, steps))
    t_imu = np.arange(0.0, t[-1] + 0.1, 0.02)
    log = SensorLog(dvl=DvlSamples(t=t, v_body=np.c_[np.full(steps, 0.3), np.zeros((steps, 2))],
                                   valid=np.ones(steps, bool), cov=np.tile(np.eye(3) * 1e-6, (steps, 1, 1))),
                    imu=ImuSamples(t=t_imu, yaw=np.angle(np.exp(1j * np.interp(t_imu, t, heading)))),
                    name="noisy walk")
    base = dict(modules=4, nx=16, ny=16, noise_std=0.5, seed=3, decode_range_m=40.0)  # a small search: fast
    on = run_log(log, EstimatorConfig(**base), n_snapshots=0)
    off = run_log(log, EstimatorConfig(**base, module_feedback=False), n_snapshots=0)
    assert np.quantile(on.phase_residual, 0.99) < 0.05
    assert np.quantile(off.phase_residual, 0.5) > np.quantile(on.phase_residual, 0.99)
    assert on.stats["module_reanchors"] > 0 and off.stats["module_reanchors"] == 0
    assert off.stats["phase_decode_failures"] > 100 > on.stats["phase_decode_failures"]
    assert np.all(np.isfinite(on.grid_xy))
    # With feedback the decoded position stays within half the finest spacing of dead reckoning.
    assert np.max(np.linalg.norm(on.grid_xy - on.dr_xy, axis=1)) < 0.5


def test_recorded_cells_are_numbered_one_module_after_the_other():
    cfg = EstimatorConfig(modules=[1.0, 1.6], nx=16, ny=16, record_cells=[5, 256 + 40], ekf=False, fusion=False)
    est = StreamingEstimator(cfg)
    for k in range(40):
        est.add_imu(0.1 * k, yaw=0.3)
        est.add_dvl(0.1 * k + 0.05, [0.4, 0.1, 0.0], True)
    outputs = est.poll()
    assert outputs, "the estimator produced no output"
    np.testing.assert_array_equal(outputs[-1].cell_activity,
                                  [est.activity_grid(0).ravel()[5], est.activity_grid(1).ravel()[40]])
    with pytest.raises(ValueError, match=r"cell 512 is outside \[0, 512\)"):
        StreamingEstimator(EstimatorConfig(modules=[1.0, 1.6], nx=16, ny=16, record_cells=[512]))


def test_fusion_corrections_move_every_module():
    """The grid-Kalman fusion's fix corrections move all modules of its own network (and so the
    decoded position), not only the finest: with three modules the fusion follows the fixes as
    with one (before this was fixed it ended hundreds of metres off: 204 m RMSE on this run)."""
    log = simulate(load_scenario("survey_usbl", {"duration_s": 200}), seed=2)
    config = EstimatorConfig()
    one = run_log(log, config)
    three = run_log(log, dataclasses.replace(config, modules=3))
    assert one.stats["fusion_fixes_accepted"] > 100
    assert three.stats["fusion_fixes_accepted"] == one.stats["fusion_fixes_accepted"]
    assert np.max(np.hypot(*(three.fusion_xy - one.fusion_xy).T)) < 0.02
    assert np.max(np.hypot(*(three.grid_xy - one.grid_xy).T)) < 0.02
    assert three.stats["phase_decode_failures"] == 0
