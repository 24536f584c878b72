"""Grid-cell core through the Python binding: GridCellNetwork and PathIntegrator (gridnav._core).

Every network result is checked against a direct NumPy transcription of Guanella et al. (2007):
    w_ij(u) = I exp(-||c_i - c_j + u||^2 / sigma^2) - T,
    B = A W(u),   A' = max(0, (1 - tau) B + tau B / sum(A)).
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

import gridnav
from gridnav._core import GridCellNetwork, PathIntegrator, nearest_image

HALF_SQRT3 = math.sqrt(3.0) / 2.0
# The paper's seven shifts s_k: the identity and the six nearest lattice points of the sheet.
GUANELLA_SHIFTS = np.array(
    [[0.0, 0.0], [0.5, HALF_SQRT3], [0.5, -HALF_SQRT3], [-0.5, HALF_SQRT3], [-0.5, -HALF_SQRT3],
     [1.0, 0.0], [-1.0, 0.0]]
)


def guanella7_weights(cells, u, I, T, sigma):
    """(N, N) w_ij = I exp(-min_k ||c_i - c_j + u + s_k||^2 / sigma^2) - T, row i presynaptic."""
    d = cells[:, None, :] - cells[None, :, :] + np.asarray(u, dtype=float)  # (N, N, 2)
    d2 = ((d[:, :, None, :] + GUANELLA_SHIFTS[None, None, :, :]) ** 2).sum(axis=-1).min(axis=-1)
    return I * np.exp(-d2 / sigma**2) - T


def literal_step(A, W, tau):
    """The paper's recursion, taken literally: B = A W, A' = max(0, (1 - tau) B + tau B / sum(A))."""
    B = A @ W
    return np.maximum(0.0, (1.0 - tau) * B + tau * B / A.sum())


def relative_max_error(x, reference):
    return np.abs(x - reference).max() / np.abs(reference).max()


def settled_network(**kwargs):
    net = GridCellNetwork(**kwargs)
    net.step_many(np.zeros((300, 2)))
    return net


def circle_velocities(radius=1.5, speed=0.2, dt=0.1, laps=2):
    """Piecewise-constant ENU velocities (n, 2) m/s on a CCW circle, taken at each interval's midpoint."""
    n = int(round(laps * 2.0 * math.pi * radius / speed / dt))
    theta = speed / radius * (np.arange(n) + 0.5) * dt
    return np.column_stack([-speed * np.sin(theta), speed * np.cos(theta)])


# ---------------------------------------------------------------------------------------------
# Network against the paper's equations
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("u", [(0.0, 0.0), (0.03, -0.02), (-0.2, 0.15)])
def test_guanella7_weights_match_numpy_transcription(u):
    net = GridCellNetwork(nx=10, ny=10, metric="guanella7", method="dense", seed=3)
    W_ref = guanella7_weights(net.cell_positions, u, net.I, net.T, net.sigma)
    W = net.weights(u)
    assert W.shape == (100, 100)
    np.testing.assert_allclose(W, W_ref, rtol=0.0, atol=1e-12)


def test_guanella7_weights_differ_from_exact_metric_for_large_shift():
    # The 7-shift formula is not the torus distance once |c_i - c_j + u| leaves the first shell:
    # the test above would be vacuous if both metrics gave the same matrix.
    g7 = GridCellNetwork(nx=10, ny=10, metric="guanella7", method="dense")
    exact = GridCellNetwork(nx=10, ny=10, metric="exact", method="dense")
    u = (-0.2, 0.15)
    assert np.abs(g7.weights(u) - exact.weights(u)).max() > 1e-3


def test_guanella7_dense_activity_matches_literal_recursion():
    net = GridCellNetwork(nx=10, ny=10, metric="guanella7", method="dense", seed=11)
    A = net.literal_activity()
    shifts = [(0.0, 0.0), (0.02, 0.0), (-0.2, 0.15), (0.01, -0.03)]
    W = {u: guanella7_weights(net.cell_positions, u, net.I, net.T, net.sigma) for u in shifts}
    for k in range(20):
        u = shifts[k % len(shifts)]
        net.step(u)
        A = literal_step(A, W[u], net.tau)
        assert relative_max_error(net.literal_activity(), A) < 1e-12, k
    assert net.steps == 20


def test_scaled_state_reproduces_literal_recursion_for_200_steps():
    net = GridCellNetwork(seed=5)  # 30 x 30, exact metric, fft
    assert (net.nx, net.ny, net.metric, net.method) == (30, 30, "exact", "fft")
    A = net.literal_activity()
    shifts = [(0.0, 0.0), (0.02, 0.01), (-0.04, 0.03), (0.0, -0.05)]
    W = {u: net.weights(u) for u in shifts}
    worst = 0.0
    for k in range(200):
        u = shifts[(k // 10) % len(shifts)]
        net.step(u)
        A = literal_step(A, W[u], net.tau)
        worst = max(worst, relative_max_error(net.literal_activity(), A))
    assert worst < 1e-9
    np.testing.assert_allclose(net.activity.sum(), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(net.log_scale, math.log(A.sum()), rtol=1e-12)


def test_fft_matches_dense_over_random_inputs():
    rng = np.random.default_rng(42)
    fast = GridCellNetwork(nx=12, ny=12, method="fft", seed=9)
    dense = GridCellNetwork(nx=12, ny=12, method="dense", seed=9)
    np.testing.assert_array_equal(fast.activity, dense.activity)
    angle = rng.uniform(0.0, 2.0 * math.pi, 100)
    radius = 0.05 * np.sqrt(rng.uniform(0.0, 1.0, 100))
    U = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
    for k in range(100):
        fast.step(U[k])
        dense.step(U[k])
        assert np.abs(fast.activity - dense.activity).max() < 1e-10, k
    np.testing.assert_allclose(fast.log_scale, dense.log_scale, rtol=1e-10)


def test_step_many_equals_step_loop():
    U = np.random.default_rng(1).uniform(-0.03, 0.03, (40, 2))
    a, b = GridCellNetwork(nx=12, ny=12, seed=2), GridCellNetwork(nx=12, ny=12, seed=2)
    a.step_many(U)
    for u in U:
        b.step(u)
    np.testing.assert_array_equal(a.activity, b.activity)
    assert a.log_scale == b.log_scale and a.steps == b.steps == 40


def test_tau_changes_only_the_scale():
    U = np.random.default_rng(7).uniform(-0.04, 0.04, (150, 2))
    high = GridCellNetwork(nx=16, ny=16, tau=0.95, seed=4)
    low = GridCellNetwork(nx=16, ny=16, tau=0.2, seed=4)
    high.step_many(U)
    low.step_many(U)
    np.testing.assert_allclose(high.activity, low.activity, rtol=0, atol=1e-12)
    assert abs(high.log_scale - low.log_scale) > 1.0


def test_literal_activity_overflows_but_state_stays_finite():
    # With tau = 0, A' = B = A W: the scale grows by log(sum B) ~ 0.38 per step at 8 x 8 and passes
    # the double range (log 1.8e308 = 709.8) after ~1850 steps.
    net = GridCellNetwork(nx=8, ny=8, tau=0.0, seed=1)
    net.step_many(np.zeros((200, 2)))
    assert np.isfinite(net.literal_activity()).all()
    net.step_many(np.zeros((2800, 2)))
    assert net.log_scale > 710.0
    with pytest.raises(OverflowError, match="log_scale"):
        net.literal_activity()
    assert np.isfinite(net.activity).all()
    np.testing.assert_allclose(net.activity.sum(), 1.0, rtol=0, atol=1e-12)
    assert net.bump_count() == 1


def test_set_activity_stores_scale_and_normalized_activity():
    net = GridCellNetwork(nx=8, ny=8)
    A = np.linspace(1.0, 2.0, 64)
    net.set_activity(A)
    np.testing.assert_allclose(net.activity, A / A.sum(), rtol=1e-15)
    np.testing.assert_allclose(net.log_scale, math.log(A.sum()), rtol=1e-15)
    np.testing.assert_allclose(net.literal_activity(), A, rtol=1e-14)


def test_copy_is_independent():
    net = GridCellNetwork(nx=12, ny=12, seed=3)
    twin = net.copy()
    net.step((0.01, 0.0))
    assert twin.steps == 0 and net.steps == 1
    assert np.abs(net.activity - twin.activity).max() > 0


def test_copy_outlives_the_original():
    net, reference = GridCellNetwork(seed=3), GridCellNetwork(seed=3)
    twin = net.copy()
    del net
    others = [GridCellNetwork(sigma=0.3, seed=k) for k in range(3)]  # reuse the freed memory
    shifts = 0.02 * np.column_stack([np.cos(np.arange(50) * 0.1), np.sin(np.arange(50) * 0.1)])
    twin.step_many(shifts)
    reference.step_many(shifts)
    np.testing.assert_array_equal(twin.activity, reference.activity)
    assert len(others) == 3


# ---------------------------------------------------------------------------------------------
# SIMD kernel sets
# ---------------------------------------------------------------------------------------------


@pytest.fixture
def restore_simd_backend():
    yield
    gridnav.set_simd_backend("auto")


def test_simd_backends_compute_the_same_network_and_path(restore_simd_backend):
    names = gridnav.simd_backends()
    assert names[-1] == "generic" and gridnav.simd_backend() in names
    rng = np.random.default_rng(5)
    angle = rng.uniform(-np.pi, np.pi, 300)
    shifts = 0.05 * np.sqrt(rng.uniform(0, 1, 300))[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    t = np.arange(400) * 0.1
    velocities = np.column_stack([-0.2 * np.sin(t / 7.5), 0.2 * np.cos(t / 7.5)])
    results = {}
    for name in names:
        gridnav.set_simd_backend(name)
        assert gridnav.simd_backend() == name
        net = GridCellNetwork(seed=2)
        net.step_many(shifts)
        pi = PathIntegrator(settle_steps=100)
        results[name] = (net.activity, pi.run(velocities, 0.1))
    activity, path = results["generic"]
    for name, (other_activity, other_path) in results.items():
        np.testing.assert_allclose(other_activity, activity, rtol=0, atol=1e-13, err_msg=name)
        np.testing.assert_allclose(other_path, path, rtol=0, atol=1e-9, err_msg=name)


def test_set_simd_backend_rejects_unknown_names(restore_simd_backend):
    before = gridnav.simd_backend()
    with pytest.raises(ValueError, match="'auto', 'avx2' or 'generic'"):
        gridnav.set_simd_backend("sse9")
    assert gridnav.simd_backend() == before
    if "avx2" not in gridnav.simd_backends():
        with pytest.raises(ValueError, match="not available"):
            gridnav.set_simd_backend("avx2")


@pytest.mark.parametrize("value, expected", [("generic", "generic"), ("auto", None), ("", None)])
def test_gridnav_simd_environment_variable(value, expected):
    env = dict(os.environ, GRIDNAV_SIMD=value)
    out = subprocess.run([sys.executable, "-c", "import gridnav; print(gridnav.simd_backend())"], env=env,
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == (expected or gridnav.simd_backends()[0])


def test_gridnav_simd_environment_variable_rejects_unknown_names():
    env = dict(os.environ, GRIDNAV_SIMD="sse9")
    proc = subprocess.run([sys.executable, "-c", "import gridnav; gridnav.GridCellNetwork().step((0, 0))"], env=env,
                          capture_output=True, text=True)
    assert proc.returncode != 0
    assert "GRIDNAV_SIMD" in proc.stderr and "'auto', 'avx2' or 'generic'" in proc.stderr


# ---------------------------------------------------------------------------------------------
# Bump: settling and motion
# ---------------------------------------------------------------------------------------------


def test_default_integrator_settles_to_single_coherent_bump():
    pi = PathIntegrator()
    assert pi.settle_steps == 300 and pi.network.steps == pi.settled_steps >= 300  # then until converged
    assert pi.network.bump_count() == 1
    assert min(pi.network.coherence()) > 0.5


@pytest.mark.parametrize("method", ["fft", "dense"])
def test_activity_that_dies_out_raises_and_leaves_the_state_unchanged(method):
    # A flat pattern under a narrow kernel and strong inhibition: every B_j = I/N (1 + tiny) - T < 0.
    net = GridCellNetwork(nx=10, ny=10, sigma=0.01, T=0.29, method=method)
    net.set_activity(np.ones(100))
    before, scale = net.activity.copy(), net.log_scale
    with pytest.raises(RuntimeError, match="died out"):
        net.step((0.01, 0.0))
    np.testing.assert_array_equal(net.activity, before)
    assert net.log_scale == scale and net.steps == 0
    net.set_activity(np.eye(1, 100, 37).ravel())  # a single active cell sustains itself: B = I - T > 0
    net.step((0.0, 0.0))
    assert net.steps == 1 and np.argmax(net.activity) == 37


def test_unsettled_network_raises_runtime_error():
    with pytest.raises(RuntimeError, match="single bump"):
        PathIntegrator(GridCellNetwork(seed=0), settle_steps=0, settle_tolerance=0.0)


def test_bump_moves_by_plus_u_per_step():
    net = settled_network(seed=8)
    u = np.array([0.01, 0.0])
    previous = net.bump_phase()
    moved = np.zeros(2)
    for _ in range(50):
        net.step(u)
        current = net.bump_phase()
        moved += nearest_image(current - previous)
        previous = current
    expected = 50 * u
    assert np.linalg.norm(moved - expected) < 0.01 * np.linalg.norm(expected)


@pytest.mark.parametrize("u", [(0.0, 0.012), (-0.008, -0.006)])
def test_bump_moves_along_any_direction(u):
    net = settled_network(seed=2)
    u = np.asarray(u)
    start = net.bump_phase()
    net.step_many(np.tile(u, (20, 1)))
    moved = nearest_image(net.bump_phase() - start)
    assert np.linalg.norm(moved - 20 * u) < 0.01 * np.linalg.norm(20 * u)


# ---------------------------------------------------------------------------------------------
# Path integration
# ---------------------------------------------------------------------------------------------


def test_circle_two_laps_matches_exact_integration():
    dt = 0.1
    velocities = circle_velocities(radius=1.5, speed=0.2, dt=dt, laps=2)
    exact = np.cumsum(velocities * dt, axis=0)
    distance = np.linalg.norm(velocities, axis=1).sum() * dt
    np.testing.assert_allclose(distance, 2 * 2 * math.pi * 1.5, rtol=1e-3)
    pi = PathIntegrator(alpha=1.0)
    positions = pi.run(velocities, dt)
    assert positions.shape == velocities.shape
    assert np.linalg.norm(positions[-1] - exact[-1]) < 2e-4 * distance
    assert np.linalg.norm(positions - exact, axis=1).max() < 2e-4 * distance
    np.testing.assert_array_equal(pi.position, positions[-1])


def test_alpha_and_beta_scale_and_rotate_the_input_not_the_output():
    # With gamma = 1/alpha (default) and any beta, the estimate is in metres, world frame.
    dt = 0.1
    velocities = circle_velocities(radius=1.0, speed=0.15, dt=dt, laps=1)
    exact = np.cumsum(velocities * dt, axis=0)
    pi = PathIntegrator(alpha=2.0, beta=0.7)
    assert pi.gamma == 0.5
    positions = pi.run(velocities, dt)
    assert np.linalg.norm(positions[-1] - exact[-1]) < 1e-3 * 2 * math.pi


def test_gamma_zero_selects_one_over_alpha_as_none_does():
    # gamma = 0 is the C++ default's spelling of "1/alpha"; the binding accepts it like None.
    dt = 0.1
    velocities = circle_velocities(radius=1.0, speed=0.15, dt=dt, laps=1)[:100]
    default, zero, explicit = (PathIntegrator(GridCellNetwork(seed=2), alpha=2.0, beta=0.3, **kw)
                               for kw in ({}, {"gamma": 0.0}, {"gamma": 0.25}))
    assert default.gamma == zero.gamma == 0.5
    assert explicit.gamma == 0.25
    expected = default.run(velocities, dt)
    assert np.linalg.norm(expected[-1]) > 0.1
    np.testing.assert_array_equal(zero.run(velocities, dt), expected)
    # An explicit gamma scales the same decoded displacements: gamma / (1/alpha) = 0.5 here.
    np.testing.assert_allclose(explicit.run(velocities, dt), 0.5 * expected, rtol=1e-12, atol=1e-15)


def test_update_body_equals_update_with_rotated_velocity():
    a, b = PathIntegrator(GridCellNetwork(seed=6)), PathIntegrator(GridCellNetwork(seed=6))
    rng = np.random.default_rng(3)
    for _ in range(30):
        u, v = rng.uniform(-0.3, 0.3, 2)
        heading = rng.uniform(-math.pi, math.pi)
        vx = math.cos(heading) * u - math.sin(heading) * v
        vy = math.sin(heading) * u + math.cos(heading) * v
        pa = a.update_body(u, v, heading, 0.1)
        pb = b.update(vx, vy, 0.1)
        np.testing.assert_allclose(pa, pb, rtol=0, atol=1e-12)
    assert np.linalg.norm(a.position) > 0.01


def test_run_equals_loop_of_update():
    rng = np.random.default_rng(4)
    velocities = rng.uniform(-0.5, 0.5, (60, 2))
    dts = rng.uniform(0.0, 0.3, 60)
    dts[5] = 0.0
    a, b = PathIntegrator(GridCellNetwork(seed=12)), PathIntegrator(GridCellNetwork(seed=12))
    batch = a.run(velocities, dts)
    loop = np.array([b.update(vx, vy, dt) for (vx, vy), dt in zip(velocities, dts)])
    np.testing.assert_allclose(batch, loop, rtol=0, atol=1e-12)
    assert a.network.steps == b.network.steps > 300 + 59  # some rows were split into sub-steps


def test_large_input_is_split_into_substeps():
    pi = PathIntegrator(max_shift=0.05)
    steps = pi.network.steps
    pi.update(1.0, 0.0, 0.26)  # |u| = 0.26 sheet units -> ceil(0.26 / 0.05) = 6 sub-steps
    assert pi.network.steps - steps == 6
    np.testing.assert_allclose(pi.position, [0.26, 0.0], atol=0.26 * 0.01)


def test_zero_dt_is_a_no_op_and_reset_sets_position():
    pi = PathIntegrator()
    steps = pi.network.steps
    np.testing.assert_array_equal(pi.update(1.0, 1.0, 0.0), [0.0, 0.0])
    assert pi.network.steps == steps
    pi.reset((2.0, -1.0))
    np.testing.assert_array_equal(pi.position, [2.0, -1.0])
    np.testing.assert_allclose(pi.update(0.1, 0.0, 0.5), [2.05, -1.0], atol=0.05 * 0.01)


def test_bad_row_in_run_leaves_state_unchanged():
    pi = PathIntegrator()
    pi.run(np.full((10, 2), 0.1), 0.1)
    position, steps = pi.position.copy(), pi.network.steps
    activity = pi.network.activity.copy()
    velocities = np.full((8, 2), 0.1)
    velocities[5, 1] = np.nan
    with pytest.raises(ValueError, match="row 5"):
        pi.run(velocities, 0.1)
    dts = np.full(8, 0.1)
    dts[3] = -0.1
    with pytest.raises(ValueError, match="entry 3"):
        pi.run(np.full((8, 2), 0.1), dts)
    np.testing.assert_array_equal(pi.position, position)
    np.testing.assert_array_equal(pi.network.activity, activity)
    assert pi.network.steps == steps


# ---------------------------------------------------------------------------------------------
# Invalid input
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(nx=9), "nx must be an even integer >= 4"),
        (dict(nx=2), "nx must be an even integer >= 4"),
        (dict(ny=3), "ny must be an integer >= 4"),
        (dict(sigma=0.0), r"sigma must be in \(0, 2\]"),
        (dict(sigma=-0.1), r"sigma must be in \(0, 2\]"),
        (dict(tau=-0.01), r"tau must be in \[0, 1\]"),
        (dict(tau=1.5), r"tau must be in \[0, 1\]"),
        (dict(T=0.3), r"T must be in \[0, I\)"),
        (dict(T=0.5), r"T must be in \[0, I\)"),
        (dict(I=0.0, T=0.0), "I must be finite and > 0"),
        (dict(I=-1.0), "I must be finite and > 0"),
        (dict(metric="euclid"), "metric must be 'exact' or 'guanella7'"),
        (dict(method="gpu"), "method must be 'fft' or 'dense'"),
        (dict(metric="guanella7", method="fft"), "method must be 'dense' when metric is 'guanella7'"),
        (dict(seed=-1), "seed must be a non-negative integer"),
    ],
)
def test_network_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GridCellNetwork(**kwargs)


def test_network_rejects_bad_inputs():
    net = GridCellNetwork(nx=8, ny=8)
    before = net.activity.copy()
    with pytest.raises(ValueError, match="u must be finite"):
        net.step((np.nan, 0.0))
    with pytest.raises(ValueError, match="u must be finite"):
        net.step((0.0, np.inf))
    with pytest.raises(ValueError, match=r"^u must have shape \(2,\), got shape \(3,\)$"):
        net.step([1.0, 2.0, 3.0])
    U = np.zeros((4, 2))
    U[2, 0] = np.inf
    with pytest.raises(ValueError, match="U row 2 must be finite"):
        net.step_many(U)
    with pytest.raises(ValueError, match=r"^U must have shape \(n, 2\), got shape \(4, 3\)$"):
        net.step_many(np.zeros((4, 3)))
    with pytest.raises(ValueError, match=r"^A must have shape \(64,\), got shape \(63,\)$"):
        net.set_activity(np.ones(63))
    with pytest.raises(ValueError, match="A must be non-negative"):
        net.set_activity(np.r_[-1.0, np.ones(63)])
    with pytest.raises(ValueError, match="A must be finite"):
        net.set_activity(np.r_[np.nan, np.ones(63)])
    with pytest.raises(ValueError, match="A must have a positive sum"):
        net.set_activity(np.zeros(64))
    with pytest.raises(ValueError, match=r"threshold must be in \(0, 1\)"):
        net.bump_count(1.0)
    assert net.steps == 0
    np.testing.assert_array_equal(net.activity, before)


def test_integrator_rejects_bad_inputs():
    pi = PathIntegrator()
    for vx, vy in [(np.nan, 0.0), (0.0, np.inf), (-np.inf, 0.0)]:
        with pytest.raises(ValueError, match="velocity must be finite"):
            pi.update(vx, vy, 0.1)
    with pytest.raises(ValueError, match="body velocity must be finite"):
        pi.update_body(np.nan, 0.0, 0.0, 0.1)
    with pytest.raises(ValueError, match="heading must be finite"):
        pi.update_body(0.1, 0.0, np.inf, 0.1)
    with pytest.raises(ValueError, match="dt must be finite and >= 0"):
        pi.update(0.1, 0.0, -0.1)
    with pytest.raises(ValueError, match="dt must be finite and >= 0"):
        pi.update(0.1, 0.0, np.nan)
    with pytest.raises(ValueError, match="dt must be finite and >= 0"):
        pi.update_body(0.1, 0.0, 0.0, -1.0)
    with pytest.raises(ValueError, match=r"^velocities must have shape \(n, 2\), got shape \(5, 3\)$"):
        pi.run(np.zeros((5, 3)), 0.1)
    with pytest.raises(ValueError, match=r"^dt must have shape \(\) or \(5,\) \(a scalar or one entry per velocity "
                                         r"row\), got shape \(4,\)$"):
        pi.run(np.zeros((5, 2)), np.zeros(4))
    with pytest.raises(ValueError, match="velocities must be finite; row 0"):
        pi.run(np.array([[np.nan, 0.0]]), 0.1)
    with pytest.raises(ValueError, match="dt must be finite and >= 0; entry 0"):
        pi.run(np.zeros((2, 2)), np.nan)
    with pytest.raises(ValueError, match="position must be finite"):
        pi.reset((np.nan, 0.0))
    np.testing.assert_array_equal(pi.position, [0.0, 0.0])
    assert pi.network.steps == pi.settled_steps  # nothing was stepped


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(alpha=0.0), r"alpha must be in \[1e-06, 1000\]"),
        (dict(alpha=-1.0), r"alpha must be in \[1e-06, 1000\]"),
        (dict(alpha=1e-300), r"alpha must be in \[1e-06, 1000\] \(sheet units per metre"),
        (dict(max_shift=0.0), r"max_shift must be in \(0, 0.25\]"),
        (dict(max_shift=0.3), r"max_shift must be in \(0, 0.25\]"),
        (dict(gamma=-2.0), r"gamma must be in \[0, 1e\+06\] \(metres per sheet unit; 0 selects 1/alpha\)"),
        (dict(gamma=-1e-300), r"gamma must be in \[0, 1e\+06\]"),
        (dict(gamma=np.inf), r"gamma must be in \[0, 1e\+06\]"),
        (dict(gamma=np.nan), r"gamma must be in \[0, 1e\+06\]"),
        (dict(settle_steps=-1), r"settle_steps must be in \[0, 1000000\]"),
        (dict(settle_tolerance=1e-300), r"settle_tolerance must be 0 \(settle for exactly settle_steps\) or in"),
        (dict(beta=np.inf), "beta must be finite"),
    ],
)
def test_integrator_rejects_bad_parameters(kwargs, match):
    net = GridCellNetwork(nx=8, ny=8)
    with pytest.raises(ValueError, match=match):
        PathIntegrator(net, **kwargs)
    assert net.steps == 0  # rejected before settling


# ---------------------------------------------------------------------------------------------
# repr and threading
# ---------------------------------------------------------------------------------------------


def test_reprs_name_parameters():
    net = GridCellNetwork(nx=12, ny=10, sigma=0.3, tau=0.5, metric="exact", method="dense", seed=7)
    text = repr(net)
    for part in ["GridCellNetwork(", "nx=12", "ny=10", "I=0.3", "T=0.05", "sigma=0.3", "tau=0.5",
                 "metric='exact'", "method='dense'", "seed=7", "steps=0", "log_scale=", "bump_phase="]:
        assert part in text, part
    pi = PathIntegrator(GridCellNetwork(seed=1), alpha=2.0, beta=0.25, max_shift=0.05)
    text = repr(pi)
    for part in ["PathIntegrator(", "alpha=2", "beta=0.25", "gamma=0.5", "settle_steps=300",
                 "max_shift=0.05", "position=(0, 0) m", f"network_steps={pi.network.steps}"]:
        assert part in text, part


def _counter_advance_during(call):
    """How far a pure-Python counter in this thread advances while call() runs in another thread.

    A short switch interval keeps the slack at the call's edges (where the worker runs Python and
    the GIL changes hands) to a few hundred increments.
    """
    counter = [0]
    seen = {}
    started = threading.Event()

    def worker():
        started.set()
        seen["before"] = counter[0]
        call()
        seen["after"] = counter[0]

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-4)
    try:
        thread = threading.Thread(target=worker)
        thread.start()
        started.wait()
        while thread.is_alive():
            counter[0] += 1
        thread.join()
    finally:
        sys.setswitchinterval(interval)
    return seen["after"] - seen["before"]


def _gil_holding_advance():
    """Control: settling 20000 steps in the constructor is the same C++ loop with the GIL held."""
    net = GridCellNetwork(nx=16, ny=16, seed=1)
    return _counter_advance_during(lambda: PathIntegrator(net, settle_steps=20000))


def test_run_releases_the_gil():
    pi = PathIntegrator(GridCellNetwork(nx=16, ny=16, seed=1))
    velocities = np.tile([0.05, 0.02], (20000, 1))
    advance = _counter_advance_during(lambda: pi.run(velocities, 0.1))
    assert pi.network.steps == pi.settled_steps + 20000
    held = _gil_holding_advance()
    assert advance > 20000
    assert advance > 5 * held


def test_step_many_releases_the_gil():
    net = GridCellNetwork(nx=16, ny=16, seed=1)
    U = np.tile([0.01, 0.0], (20000, 1))
    advance = _counter_advance_during(lambda: net.step_many(U))
    assert net.steps == 20000
    held = _gil_holding_advance()
    assert advance > 20000
    assert advance > 5 * held
