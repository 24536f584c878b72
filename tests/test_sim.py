"""Tests of the simulator package gridnav.sim: dynamics, guidance, sensors, scenario files.

Short durations (overrides) keep the whole file to a few seconds.
"""
import math

import numpy as np
import pytest

from gridnav.sim import (DvlParams, ImuParams, PathConfig, Scenario, builtin_scenarios,
                         load_scenario, simulate)
from gridnav.sim.vehicle import RigidBodyModel
from gridnav.sim.params import VehicleParams


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def truth_at(log, t):
    """Truth (x, y, unwrapped yaw, surge, sway) linearly interpolated to times t."""
    tr = log.truth
    return (np.interp(t, tr.t, tr.xy[:, 0]), np.interp(t, tr.t, tr.xy[:, 1]),
            np.interp(t, tr.t, np.unwrap(tr.yaw)), np.interp(t, tr.t, tr.v_body[:, 0]),
            np.interp(t, tr.t, tr.v_body[:, 1]))


def band_power(t, x, f_lo, f_hi):
    """Sum of squared (Hann-windowed, amplitude-normalised) FFT magnitudes in [f_lo, f_hi] Hz."""
    x = np.asarray(x) - np.mean(x)
    w = np.hanning(len(x))
    amp = np.abs(np.fft.rfft(x * w)) * 2.0 / w.sum()
    f = np.fft.rfftfreq(len(x), t[1] - t[0])
    m = (f >= f_lo) & (f <= f_hi)
    return float(np.sum(amp[m] ** 2)), f, amp


# ----------------------------------------------------------------------------- fixtures

@pytest.fixture(scope="module")
def circle_log():
    return simulate(load_scenario("circle", {"duration_s": 60.0}))


@pytest.fixture(scope="module")
def waves_log():
    return simulate(load_scenario("rectangle_waves", {"path.laps": 1}))


@pytest.fixture(scope="module")
def line_log():
    """Open-water triangle (legs east, north, south-west) flown at a fixed heading, so the
    body velocity points in every direction; large, easily measured sensor errors."""
    scenario = Scenario(
        name="triangle", seed=11, dt_s=0.02,
        path=PathConfig(kind="waypoints", waypoints=[(40.0, 0.0), (40.0, 30.0), (0.0, 0.0)],
                        laps=1, speed_mps=0.3),
        dvl=DvlParams(noise_std=0.01, noise_std_z=0.004, scale_factor_error=0.01,
                      mount_yaw_error_deg=2.0, invalid_prob=0.1, invalid_burst_mean=3.0),
        imu=ImuParams(rate_hz=50.0, yaw_noise_std_deg=0.5, yaw_bias_deg=2.0,
                      yaw_drift_deg_per_min=0.3, yaw_bias_rw_deg_per_sqrt_min=0.0,
                      gyro_noise_std_deg_s=0.2, gyro_bias_deg_s=0.1,
                      gyro_bias_rw_deg_s_per_sqrt_s=0.0))
    scenario.controller.heading_mode = "fixed"
    scenario.controller.fixed_heading_deg = 0.0
    return simulate(scenario)


# ----------------------------------------------------------------------------- scenarios

def test_builtin_scenarios_load_with_paper_geometry():
    assert builtin_scenarios() == ["circle", "compass_offset", "harbour_gnss", "lawnmower",
                                   "rectangle_waves", "survey_sparse", "survey_usbl"]
    circle = load_scenario("circle")
    assert circle.name == "circle"
    assert circle.tank == (-3.0, 3.0, -2.0, 2.0)
    assert circle.path.kind == "circle" and circle.path.radius_m == 1.5
    assert circle.disturbance.wave_height_m == 0.0
    waves = load_scenario("rectangle_waves")
    assert waves.path.kind == "waypoints" and len(waves.path.waypoints) == 4
    assert waves.disturbance.wave_height_m > 0.0
    assert waves.disturbance.wave_frequency_hz == 1.0
    assert load_scenario("lawnmower").tank is None


def test_to_toml_round_trip_and_base_inheritance(tmp_path):
    scenario = load_scenario("rectangle_waves", {"dvl.noise_std": 0.02, "seed": 9, "tank": None})
    path = tmp_path / "copy.toml"
    path.write_text(scenario.to_toml())
    again = load_scenario(str(path))
    assert again == scenario
    assert str(scenario) == scenario.to_toml()

    child = tmp_path / "slow_circle.toml"
    child.write_text('base = "circle"\n[path]\nspeed_mps = 0.1\n[dvl]\nrate_hz = 4\n')
    derived = load_scenario(str(child))
    assert derived.name == "slow_circle"
    assert derived.path.speed_mps == 0.1 and derived.path.radius_m == 1.5
    assert derived.dvl.rate_hz == 4.0 and derived.tank == (-3.0, 3.0, -2.0, 2.0)


# ----------------------------------------------------------------------------- dynamics

def test_zero_thrust_surge_decay_matches_closed_form():
    log = simulate(load_scenario("circle", {"path.kind": "idle", "duration_s": 20.0,
                                            "initial.u_mps": 0.4, "initial.yaw_deg": 30.0}))
    t, u = log.truth.t, log.truth.v_body[:, 0]
    assert np.all(np.isfinite(u))
    assert np.all(np.diff(u) <= 0.0) and u[0] == pytest.approx(0.4)
    np.testing.assert_allclose(log.truth.v_body[:, 1], 0.0, atol=1e-12)
    # m u' = X_u u + X_|u|u u^2 (u > 0) has the closed form below.
    a, b, m = 13.7, 141.0, 13.5 + 6.36
    e = np.exp(-a * t / m)
    u_exact = a * 0.4 * e / (a + b * 0.4 * (1.0 - e))
    np.testing.assert_allclose(u, u_exact, atol=1e-7)
    distance = (m / b) * np.log(1.0 + b * 0.4 * (1.0 - e) / a)
    # Starts at (1.5, 0) with yaw 30 deg and coasts along that heading.
    np.testing.assert_allclose(log.truth.xy[:, 0], 1.5 + distance * math.cos(math.pi / 6),
                               atol=1e-6)
    np.testing.assert_allclose(log.truth.xy[:, 1], distance * math.sin(math.pi / 6), atol=1e-6)
    np.testing.assert_allclose(log.truth.yaw, math.pi / 6, atol=1e-12)
    assert u[-1] < 1e-5


def reference_coupled_motion(u, v, r, duration, dt=0.001):
    """Independent RK4 of the documented planar equations (zero thrust, calm water)."""
    m11, m22, m33 = 13.5 + 6.36, 13.5 + 7.12, 0.37 + 0.222

    def f(s):
        x, y, psi, u, v, r = s
        return np.array([
            math.cos(psi) * u - math.sin(psi) * v, math.sin(psi) * u + math.cos(psi) * v, r,
            (m22 * v * r - 13.7 * u - 141.0 * abs(u) * u) / m11,
            (-m11 * u * r - 21.1 * v - 217.0 * abs(v) * v) / m22,
            (-(m22 - m11) * u * v - 0.146 * r - 1.5 * abs(r) * r) / m33])

    s = np.array([1.5, 0.0, math.pi / 2, u, v, r])
    out = [s]
    for _ in range(int(round(duration / dt))):
        k1 = f(s)
        k2 = f(s + 0.5 * dt * k1)
        k3 = f(s + 0.5 * dt * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(s)
    return np.arange(len(out)) * dt, np.array(out)


def test_zero_thrust_coupled_motion_matches_reference_and_loses_energy():
    r0 = math.radians(40.0)
    log = simulate(load_scenario("circle", {"path.kind": "idle", "duration_s": 10.0,
                                            "initial.u_mps": 0.3, "initial.r_deg_s": 40.0}))
    tr = log.truth
    t_ref, ref = reference_coupled_motion(0.3, 0.0, r0, 10.0)
    for col, got in ((0, tr.xy[:, 0]), (1, tr.xy[:, 1]), (3, tr.v_body[:, 0]),
                     (4, tr.v_body[:, 1])):
        np.testing.assert_allclose(got, np.interp(tr.t, t_ref, ref[:, col]), atol=1e-6)
    np.testing.assert_allclose(np.unwrap(tr.yaw), np.interp(tr.t, t_ref, ref[:, 2]), atol=1e-6)
    # In a counter-clockwise turn the vehicle slides to its right (centrifugal, -y in FLU).
    assert tr.v_body[0, 1] == 0.0 and tr.v_body[25, 1] < -0.02

    r = np.gradient(np.unwrap(tr.yaw), tr.t)
    model = RigidBodyModel.from_params(VehicleParams())
    energy = model.kinetic_energy(tr.v_body[:, 0], tr.v_body[:, 1], r)
    # (r from a one-sided difference at the first sample: percent-level agreement)
    assert energy[0] == pytest.approx(model.kinetic_energy(0.3, 0.0, r0), rel=1e-2)
    # Coriolis terms exchange energy between the axes but do no work: damping only removes it.
    assert np.all(np.diff(energy[1:-1]) <= 1e-9)
    assert energy[-1] < 1e-3 * energy[0]


def test_rk4_loop_takes_the_kinetics_from_the_model(monkeypatch):
    """The loop's derivative is RigidBodyModel.accelerations: with the model edited to give no
    acceleration, the vehicle keeps its initial body velocity and goes straight (RK4 integrates
    the constant derivative exactly), whatever the controller commands."""
    def no_acceleration(self, u, v, r, tau_u, tau_v, tau_r):
        return 0.0, 0.0, 0.0

    overrides = {"duration_s": 8.0, "initial.u_mps": 0.3, "initial.v_mps": 0.1,
                 "initial.yaw_deg": 30.0}
    free = simulate(load_scenario("circle", overrides))
    monkeypatch.setattr(RigidBodyModel, "accelerations", no_acceleration)
    coasting = simulate(load_scenario("circle", overrides))
    tr = coasting.truth
    psi = math.radians(30.0)
    np.testing.assert_allclose(tr.xy[:, 0], 1.5 + (0.3 * math.cos(psi) - 0.1 * math.sin(psi)) * tr.t,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.xy[:, 1], (0.3 * math.sin(psi) + 0.1 * math.cos(psi)) * tr.t,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.yaw, psi, rtol=0, atol=1e-15)
    # and the unedited model (the controller steering onto the circle) flies elsewhere
    assert np.max(np.abs(free.truth.xy - tr.xy)) > 0.1


def test_rk4_loop_takes_the_water_from_the_water_field(monkeypatch):
    """Each RK4 stage samples WaterField.velocity_at (plus once a step for the controller) and
    adds WaterField.yaw_moment_at to the yaw torque given to the model."""
    from gridnav.sim.vehicle import steady_speed
    from gridnav.sim.water import WaterField
    calls = {"velocity_at": 0, "yaw_moment_at": 0, "accelerations": 0}
    seen_tau_r = []
    original = RigidBodyModel.accelerations

    def counted_accelerations(self, u, v, r, tau_u, tau_v, tau_r):
        calls["accelerations"] += 1
        seen_tau_r.append(tau_r)
        return original(self, u, v, r, tau_u, tau_v, tau_r)

    def drift(self, t, x, y):
        calls["velocity_at"] += 1
        return 0.05, -0.02

    def steady_moment(self, t, x, y):
        calls["yaw_moment_at"] += 1
        return 0.03

    monkeypatch.setattr(RigidBodyModel, "accelerations", counted_accelerations)
    monkeypatch.setattr(WaterField, "velocity_at", drift)
    monkeypatch.setattr(WaterField, "yaw_moment_at", steady_moment)
    # No thrust (idle): the water alone moves the vehicle.
    scenario = load_scenario("circle", {"path.kind": "idle", "duration_s": 30.0})
    log = simulate(scenario)
    steps = log.report["steps"]
    assert steps == round(30.0 / scenario.dt_s)
    assert calls == {"velocity_at": 5 * steps, "yaw_moment_at": 4 * steps,
                     "accelerations": 4 * steps}
    assert np.all(np.array(seen_tau_r) == 0.03)
    tr = log.truth
    np.testing.assert_allclose(tr.xy[:, 0], 1.5 + 0.05 * tr.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.xy[:, 1], -0.02 * tr.t, rtol=0, atol=1e-12)
    # The constant moment spins the vehicle up to the rate where yaw damping balances it.
    p = VehicleParams()
    r_end = np.gradient(np.unwrap(tr.yaw), tr.t)[-5]
    assert r_end == pytest.approx(steady_speed(p.n_r, p.n_rr, 0.03), rel=1e-4)


def test_water_field_scalar_samplers_match_the_vectorized_one():
    from gridnav.sim.params import DisturbanceParams
    from gridnav.sim.water import WaterField
    p = DisturbanceParams(water_depth_m=3.0, vehicle_depth_m=0.7, current_speed_mps=0.1,
                          current_direction_deg=30.0, wave_height_m=0.2, wave_frequency_hz=0.8,
                          wave_direction_deg=-60.0, wave_yaw_moment_nm=0.5)
    water = WaterField(p, np.random.default_rng(5))
    rng = np.random.default_rng(6)
    t, x, y = rng.uniform(0, 100, 500), rng.uniform(-20, 20, 500), rng.uniform(-20, 20, 500)
    vx, vy, _ = water.velocity(t, x, y)
    scalar = np.array([water.velocity_at(*txy) for txy in zip(t, x, y)])
    np.testing.assert_allclose(scalar[:, 0], vx, rtol=0, atol=1e-15)
    np.testing.assert_allclose(scalar[:, 1], vy, rtol=0, atol=1e-15)
    assert np.std(scalar[:, 0]) > 0.02  # the wave is in it
    # N_w = N_amp sin(k (x cos beta + y sin beta) - omega t + phi + phi_N), written out here
    beta = math.radians(-60.0)
    phase = water.k * (x * math.cos(beta) + y * math.sin(beta)) - water.omega * t + water.phase0
    moment = np.array([water.yaw_moment_at(*txy) for txy in zip(t, x, y)])
    np.testing.assert_allclose(moment, 0.5 * np.sin(phase + water.yaw_phase), rtol=0, atol=1e-12)
    calm = WaterField(DisturbanceParams(current_speed_mps=0.1, current_direction_deg=90.0),
                      np.random.default_rng(5))
    assert calm.velocity_at(3.0, 1.0, 2.0) == (calm.current_x, calm.current_y)
    assert calm.velocity_at(3.0, 1.0, 2.0) == pytest.approx((0.0, 0.1), abs=1e-17)
    assert calm.yaw_moment_at(3.0, 1.0, 2.0) == 0.0


@pytest.mark.parametrize("radius, direction", [(1.5, "ccw"), (1.0, "cw")])
def test_commanded_circle_radius_and_speed(radius, direction):
    # Start 30 % inside the circle, so the line-of-sight law has to bring the vehicle out.
    log = simulate(load_scenario("circle", {"duration_s": 50.0, "path.radius_m": radius,
                                            "path.direction": direction,
                                            "initial.x_m": 0.7 * radius,
                                            "initial.yaw_deg": 90.0 if direction == "ccw"
                                            else -90.0}))
    tr = log.truth
    assert np.hypot(*tr.xy[0]) == pytest.approx(0.7 * radius)
    after = tr.t > 15.0
    rho = np.hypot(tr.xy[after, 0], tr.xy[after, 1])
    assert np.mean(rho) == pytest.approx(radius, rel=0.01)
    assert np.max(np.abs(rho - radius)) < 0.03 * radius
    speed = np.hypot(tr.v_body[after, 0], tr.v_body[after, 1])
    assert np.mean(speed) == pytest.approx(0.2, rel=0.03)
    # Turning sense: angular momentum about the centre has the commanded sign.
    vx = np.gradient(tr.xy[:, 0], tr.t)[after]
    vy = np.gradient(tr.xy[:, 1], tr.t)[after]
    lz = tr.xy[after, 0] * vy - tr.xy[after, 1] * vx
    assert np.all(np.sign(lz) == (1 if direction == "ccw" else -1))


def test_truth_position_integrates_truth_velocity(waves_log):
    """The world velocity from the truth position equals R(yaw) v_body, waves included."""
    tr = waves_log.truth
    vx, vy = np.gradient(tr.xy[:, 0], tr.t), np.gradient(tr.xy[:, 1], tr.t)
    c, s = np.cos(tr.yaw), np.sin(tr.yaw)
    err_x = np.abs(vx - (c * tr.v_body[:, 0] - s * tr.v_body[:, 1]))[1:-1]
    err_y = np.abs(vy - (s * tr.v_body[:, 0] + c * tr.v_body[:, 1]))[1:-1]
    # Central differences are exact to ~1e-4 m/s except across the few thrust steps
    # (waypoint switches), where the acceleration jumps.
    assert np.mean(err_x < 1e-3) > 0.995 and np.mean(err_y < 1e-3) > 0.995
    assert err_x.max() < 0.01 and err_y.max() < 0.01


def test_rectangle_reaches_each_waypoint(waves_log):
    scenario = load_scenario("rectangle_waves")
    tr = waves_log.truth
    for wx, wy in scenario.path.waypoints:
        closest = np.min(np.hypot(tr.xy[:, 0] - wx, tr.xy[:, 1] - wy))
        assert closest < 0.15, (wx, wy, closest)
    report = waves_log.report
    assert report["mission_complete"] is True and report["waypoints_reached"] == 4
    xmin, xmax, ymin, ymax = scenario.tank
    assert np.all((tr.xy[:, 0] > xmin) & (tr.xy[:, 0] < xmax))
    assert np.all((tr.xy[:, 1] > ymin) & (tr.xy[:, 1] < ymax))
    # Ends back at the start corner: the path was flown, not cut short.
    assert np.hypot(*(tr.xy[-1] - (-2.0, -1.0))) < 0.15
    assert 11.0 < tr.distance() < 13.0


def test_line_is_held_against_a_cross_current():
    scenario = Scenario(name="current", dt_s=0.02,
                        path=PathConfig(kind="waypoints", waypoints=[(30.0, 0.0)], laps=1,
                                        speed_mps=0.3))
    scenario.disturbance.current_speed_mps = 0.1
    scenario.disturbance.current_direction_deg = 90.0
    log = simulate(scenario)
    tr = log.truth
    settled = tr.t > 20.0
    assert np.max(np.abs(tr.xy[settled, 1])) < 0.05
    # Course over ground holds the line; the DVL (over ground) sees no sideways drift on
    # average while the vehicle crabs into the current.
    sway_mean = np.mean(log.dvl.v_body[log.dvl.valid & (log.dvl.t > 20.0), 1])
    assert abs(sway_mean) < 0.02


# ----------------------------------------------------------------------------- sensors

def test_dvl_error_statistics_match_parameters(line_log):
    dvl = line_log.dvl
    ok = dvl.valid & (dvl.t > 10.0)
    _, _, _, u, v = truth_at(line_log, dvl.t[ok])
    z_true = u + 1j * v
    z_meas = dvl.v_body[ok, 0] + 1j * dvl.v_body[ok, 1]
    gain = np.sum(z_meas * np.conj(z_true)) / np.sum(np.abs(z_true) ** 2)
    assert abs(gain) - 1.0 == pytest.approx(0.01, abs=0.001)       # scale factor
    assert math.degrees(np.angle(gain)) == pytest.approx(-2.0, abs=0.1)  # mount yaw error
    residual = z_meas - gain * z_true
    assert np.std(residual.real) == pytest.approx(0.01, rel=0.1)
    assert np.std(residual.imag) == pytest.approx(0.01, rel=0.1)
    assert np.std(dvl.v_body[ok, 2]) == pytest.approx(0.004, rel=0.1)
    assert abs(np.mean(dvl.v_body[ok, 2])) < 0.001
    np.testing.assert_allclose(dvl.cov[ok][:, [0, 1, 2], [0, 1, 2]],
                               np.tile([1e-4, 1e-4, 1.6e-5], (ok.sum(), 1)))
    assert np.all(dvl.cov[ok][:, 0, 1] == 0.0)


def test_dvl_invalid_samples_fraction_bursts_and_finiteness(line_log):
    dvl = line_log.dvl
    invalid = ~dvl.valid
    assert len(dvl) > 2500
    assert invalid.mean() == pytest.approx(0.1, abs=0.04)
    edges = np.diff(np.concatenate([[0], invalid.astype(int), [0]]))
    bursts = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    assert np.mean(bursts) == pytest.approx(3.0, abs=0.8)
    assert np.all(np.isfinite(dvl.v_body)) and np.all(np.isfinite(dvl.cov))
    assert np.all(np.abs(dvl.v_body[invalid]) <= 2.0)
    assert np.all(np.isnan(dvl.altitude[invalid]))
    np.testing.assert_allclose(dvl.altitude[dvl.valid], 1.0)
    assert line_log.report["dvl_invalid"] == int(invalid.sum())
    assert line_log.report["dvl_samples"] == len(dvl)


def test_heading_and_gyro_error_statistics_match_parameters(line_log):
    imu = line_log.imu
    tr = line_log.truth
    np.testing.assert_array_equal(imu.t, tr.t)  # both at 50 Hz here
    assert np.all(imu.yaw > -np.pi) and np.all(imu.yaw <= np.pi)
    err = np.degrees(wrap(imu.yaw - tr.yaw))
    minutes = imu.t / 60.0
    slope, intercept = np.polyfit(minutes, err, 1)
    assert slope == pytest.approx(0.3, rel=0.05)        # deg/min drift
    assert intercept == pytest.approx(2.0, abs=0.05)     # initial bias, deg
    assert np.std(err - (slope * minutes + intercept)) == pytest.approx(0.5, rel=0.05)
    np.testing.assert_allclose(imu.yaw_var, math.radians(0.5) ** 2)

    true_rate = np.gradient(np.unwrap(tr.yaw), tr.t)
    steady = imu.t > 20.0
    rate_err = np.degrees(imu.yaw_rate[steady] - true_rate[steady])
    assert np.mean(rate_err) == pytest.approx(0.1, abs=0.02)
    assert np.std(rate_err) == pytest.approx(0.2, rel=0.1)
    np.testing.assert_allclose(imu.yaw_rate_var, math.radians(0.2) ** 2)


def test_heading_bias_random_walk_grows_like_sqrt_time():
    scenario = load_scenario("circle", {"path.kind": "idle", "duration_s": 600.0, "dt_s": 0.05,
                                        "truth_rate_hz": 20.0, "imu.rate_hz": 20.0,
                                        "imu.yaw_noise_std_deg": 0.0,
                                        "imu.yaw_drift_deg_per_min": 0.0,
                                        "imu.yaw_bias_rw_deg_per_sqrt_min": 0.5})
    log = simulate(scenario)
    bias = np.degrees(wrap(log.imu.yaw - log.truth.yaw))
    steps = np.diff(bias)
    # Increments of a random walk with 0.5 deg/sqrt(min) at 20 Hz.
    assert np.std(steps) == pytest.approx(0.5 * math.sqrt(1.0 / 20.0 / 60.0), rel=0.05)
    assert abs(np.corrcoef(steps[:-1], steps[1:])[0, 1]) < 0.05


def test_sensor_rates_are_honoured():
    log = simulate(load_scenario("circle", {"duration_s": 12.0, "dvl.rate_hz": 15.0,
                                            "dvl.time_offset_s": 0.03, "imu.rate_hz": 100.0}))
    assert np.allclose(np.diff(log.dvl.t), 1.0 / 15.0)
    assert log.dvl.t[0] == pytest.approx(0.03)
    assert len(log.dvl) == int((12.0 - 0.03) * 15.0) + 1
    assert np.allclose(np.diff(log.imu.t), 0.01) and len(log.imu) == 1201
    assert np.allclose(np.diff(log.truth.t), 0.02) and len(log.truth) == 601
    assert log.report["dvl_samples"] == len(log.dvl)
    assert log.report["imu_samples"] == len(log.imu)


def test_same_seed_same_log_different_seed_different_log():
    scenario = load_scenario("rectangle_waves", {"duration_s": 8.0})
    a, b = simulate(scenario), simulate(scenario)
    for x, y in [(a.dvl.v_body, b.dvl.v_body), (a.dvl.valid, b.dvl.valid),
                 (a.imu.yaw, b.imu.yaw), (a.imu.yaw_rate, b.imu.yaw_rate),
                 (a.truth.xy, b.truth.xy)]:
        np.testing.assert_array_equal(x, y)
    c = simulate(scenario, seed=scenario.seed + 1)
    assert c.report["seed"] == scenario.seed + 1 and a.report["seed"] == scenario.seed
    assert not np.allclose(a.dvl.v_body, c.dvl.v_body)
    assert not np.allclose(a.imu.yaw, c.imu.yaw)
    assert a.name == "rectangle_waves"


def test_progress_reports_fractions_up_to_one():
    seen = []
    simulate(load_scenario("circle", {"duration_s": 5.0}), progress=seen.append)
    assert len(seen) >= 50 and seen[-1] == 1.0
    assert all(0.0 < f <= 1.0 for f in seen) and seen == sorted(seen)


# ----------------------------------------------------------------------------- waves

def test_waves_put_1hz_content_in_velocity_and_heading(waves_log, circle_log):
    tr_w, tr_c = waves_log.truth, circle_log.truth
    p_w = sum(band_power(tr_w.t, tr_w.v_body[:, k], 0.8, 1.2)[0] for k in (0, 1))
    p_c = sum(band_power(tr_c.t, tr_c.v_body[:, k], 0.8, 1.2)[0] for k in (0, 1))
    orbital = waves_log.report["water"]["orbital_velocity_amplitude_mps"]
    assert 0.02 < orbital < 0.06
    # The band holds roughly the orbital amplitude (spread over encounter frequencies).
    assert math.sqrt(p_w) == pytest.approx(orbital, rel=0.5)
    assert p_c < 1e-6 * p_w
    # The spectral peak above the mission's slow motion sits at the wave frequency.
    _, f, amp_v = band_power(tr_w.t, tr_w.v_body[:, 1], 0.0, 0.0)
    sel = (f > 0.5) & (f < 3.0)
    assert f[sel][np.argmax(amp_v[sel])] == pytest.approx(1.0, abs=0.15)
    yaw_w = band_power(tr_w.t, np.unwrap(tr_w.yaw), 0.8, 1.2)[0]
    yaw_c = band_power(tr_c.t, np.unwrap(tr_c.yaw), 0.8, 1.2)[0]
    assert math.degrees(math.sqrt(yaw_w)) > 0.3
    assert math.degrees(math.sqrt(yaw_c)) < 0.01


def test_waves_degrade_the_dvl(waves_log, circle_log):
    w, c = waves_log.dvl, circle_log.dvl
    assert waves_log.report["dvl_invalid_fraction_expected"] == pytest.approx(0.05)
    assert circle_log.report["dvl_invalid_fraction_expected"] == pytest.approx(0.01)
    # Reported horizontal std doubles (wave_noise_factor 2) and heave shows on z.
    assert np.sqrt(w.cov[w.valid, 0, 0]) == pytest.approx(0.01)
    assert np.sqrt(c.cov[c.valid, 0, 0]) == pytest.approx(0.005)
    assert np.std(w.v_body[w.valid, 2]) > 5.0 * np.std(c.v_body[c.valid, 2])


# ----------------------------------------------------------------------------- bad input

@pytest.mark.parametrize("overrides, message", [
    ({"dvl.rate_hz": 40}, r"dvl\.rate_hz must be in \[2, 15\], got 40"),
    ({"imu.rate_hz": 1}, r"imu\.rate_hz must be in"),
    ({"dvl.noise_std": -0.1}, r"dvl\.noise_std must be in"),
    ({"dvl.rat_hz": 10}, r"unknown override key 'dvl\.rat_hz'.*rate_hz"),
    ({"radius": 1}, r"unknown override key 'radius'.*duration_s"),
    ({"dvl.rate_hz": "fast"}, r"dvl\.rate_hz must be a number"),
    ({"path.kind": "spiral"}, r"path\.kind must be one of"),
    ({"path.speed_mps": 0.8}, r"path\.speed_mps must be in"),
    ({"path.radius_m": 3.0}, r"does not fit in tank"),
    ({"path.kind": "idle"}, r"duration_s must be set"),
    ({"seed": 1.5}, r"seed must be an integer"),
    ({"dt_s": 0.5}, r"dt_s must be in"),
    ({"disturbance.vehicle_depth_m": 1.49}, r"disturbance\.vehicle_depth_m"),
    ({"disturbance.wave_height_m": 0.5}, r"disturbance\.wave_height_m .*breaking"),
])
def test_bad_parameters_name_the_key(overrides, message):
    with pytest.raises(ValueError, match=message):
        load_scenario("circle", overrides)


def test_bad_waypoint_outside_tank_is_named():
    with pytest.raises(ValueError, match=r"path\.waypoints\[1\] = \(9, 0\) lies outside tank"):
        load_scenario("rectangle_waves", {"path.waypoints": [[1, 0], [9, 0]]})


def test_bad_scenario_files_are_reported_with_their_path(tmp_path):
    syntax = tmp_path / "syntax.toml"
    syntax.write_text("seed = \n[dvl\n")
    with pytest.raises(ValueError, match=r"syntax\.toml: TOML syntax error"):
        load_scenario(str(syntax))

    unknown = tmp_path / "unknown.toml"
    unknown.write_text("[dvl]\nrate_hz = 5\nnoise = 0.1\n")
    with pytest.raises(ValueError, match=r"unknown\.toml: unknown key 'dvl\.noise'; allowed "
                                         r"keys in \[dvl\]: rate_hz"):
        load_scenario(str(unknown))

    section = tmp_path / "section.toml"
    section.write_text("[sensors]\nrate_hz = 5\n")
    with pytest.raises(ValueError, match=r"unknown key 'sensors'; allowed top-level keys"):
        load_scenario(str(section))

    out_of_range = tmp_path / "range.toml"
    out_of_range.write_text('base = "circle"\n[dvl]\nrate_hz = 40\n')
    with pytest.raises(ValueError, match=r"range\.toml: dvl\.rate_hz must be in \[2, 15\]"):
        load_scenario(str(out_of_range))

    wrong_type = tmp_path / "type.toml"
    wrong_type.write_text('tank = [1, 2]\n')
    with pytest.raises(ValueError, match=r"type\.toml: tank must be \[xmin, xmax, ymin, ymax\]"):
        load_scenario(str(wrong_type))

    with pytest.raises(FileNotFoundError, match=r"missing\.toml.*built-ins: circle"):
        load_scenario(str(tmp_path / "missing.toml"))
    with pytest.raises(FileNotFoundError, match=r"'no_such_scenario'"):
        load_scenario("no_such_scenario")


def test_simulate_rejects_an_invalid_scenario_object():
    scenario = Scenario(duration_s=5.0)
    scenario.dvl.rate_hz = 100.0
    with pytest.raises(ValueError, match=r"dvl\.rate_hz must be in \[2, 15\], got 100"):
        simulate(scenario)
    with pytest.raises(TypeError, match="Scenario"):
        simulate({"name": "circle"})
