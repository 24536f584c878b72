"""Run a scenario: integrate the vehicle with RK4, then sample the sensors.

The loop (plain Python floats, one controller update per step, zero-order hold over the
step) integrates the state (x, y, psi, u_r, v_r, r) of gridnav.sim.vehicle with the
classic fourth-order Runge-Kutta method at the fixed step dt_s. Every stage calls the
model: RigidBodyModel.accelerations for the kinetics, WaterField.velocity_at and
WaterField.yaw_moment_at for the water velocity and the wave yaw moment at that stage's
time and position (the kinematics, a rotation by psi plus the water velocity, are written
out in the loop). The states at the step boundaries are then linearly interpolated to the
truth, DVL and IMU times, the water velocity is added exactly at those times (so the 1 Hz
wave is not smoothed by the interpolation), and the sensor models of gridnav.sim.sensors
add their errors in vectorized NumPy.

Depth: the planar model has no vertical channel; gridnav.sim.depth_profile prescribes the
depth (constant disturbance.vehicle_depth_m, or the dive profile of DiveParams). With the dive
profile the controller holds the initial position until the dive is over, the path starts at
depth, and a run without duration_s goes on after the mission for the ascent and the surface
wait. Truth z = -depth; the DVL's body z velocity gains the vertical velocity (roll = pitch = 0).

Absolute sensors (gridnav.sim.fix_sensors, all off by default): USBL and GPS fixes merged into
one PositionFixes sorted by measurement time (SensorLog.fixes; source "usbl" / "gps"), pressure
depth (SensorLog.depth). report["fix_outliers"] lists the indices into SensorLog.fixes of the
USBL jumps (the ground truth for counting rejected outliers); report["datum"] is the scenario's
WGS-84 datum of the ENU frame (the bag writer turns GPS fixes into NavSatFix with it).

Random streams: numpy SeedSequence(seed) spawns independent children for the wave
phases, the DVL and the IMU, so changing e.g. the IMU rate leaves the DVL noise alone. The
USBL, GPS and depth sensor streams are spawned after them (spawn keys 3, 4, 5), so the first
three, and every log of a scenario without the new sensors, are unchanged. The heading wander,
the GPS correlated error and drops, and the DVL's repeated telemetry (issue 17) come from keys
6, 7, 8: off by default, and turning one on changes no other stream's draws.
"""
from __future__ import annotations

import math
import time
from typing import Callable, Optional

import numpy as np

from ..angles import wrap_angle
from ..data import SensorLog, Trajectory
from .control import Controller, nominal_path_length
from .depth_profile import DepthProfile
from .fix_sensors import measure_depth, measure_gps, measure_usbl, merge_fixes
from .scenario import Scenario
from .sensors import measure_dvl, measure_imu, sample_times
from .vehicle import RigidBodyModel
from .water import WaterField


def _integrate(s: Scenario, water: WaterField, progress: Optional[Callable[[float], None]]):
    """RK4 loop. Returns (arrays t, x, y, psi, u_r, v_r, r at step boundaries, controller,
    time the mission was complete or None)."""
    model = RigidBodyModel.from_params(s.vehicle)
    # Bound once: the loop calls them at every RK4 stage, attribute look-ups would add up.
    accelerations = model.accelerations
    water_velocity, wave_yaw_moment = water.velocity_at, water.yaw_moment_at
    cos, sin = math.cos, math.sin

    init = s.initial
    x, y, psi = init.x_m, init.y_m, math.radians(init.yaw_deg)
    ur, vr, r = init.u_mps, init.v_mps, math.radians(init.r_deg_s)
    ctrl = Controller(s.controller, s.vehicle, s.path, x, y, psi)
    dt = s.dt_s
    depth = s.disturbance.vehicle_depth_m
    # Dive profile: hold the start point at the surface and during the descent; after the
    # mission, go on for the ascent and the surface wait (both 0.0 without the profile).
    hold_until = DepthProfile.start_hold_s(s.dive, depth)
    extension = DepthProfile.end_extension_s(s.dive, depth)
    start_point = (x, y)
    if s.duration_s is not None:
        n_steps = int(round(s.duration_s / dt))
        stop_when_done = False
    else:
        nominal = nominal_path_length(x, y, s.path) / s.path.speed_mps
        n_steps = int(round((3.0 * nominal + 60.0 + hold_until + extension) / dt))
        stop_when_done = True
    t_done = None

    def f(t, x, y, psi, ur, vr, r, tu, tv, tr):
        """State derivative: kinematics of gridnav.sim.vehicle, kinetics of the model."""
        vx, vy = water_velocity(t, x, y)
        du, dv, dr = accelerations(ur, vr, r, tu, tv, tr + wave_yaw_moment(t, x, y))
        c, sn = cos(psi), sin(psi)
        return c * ur - sn * vr + vx, sn * ur + c * vr + vy, r, du, dv, dr

    ts, xs, ys, psis, urs, vrs, rs = [0.0], [x], [y], [psi], [ur], [vr], [r]
    report_every = max(1, n_steps // 100)
    h2, h6 = 0.5 * dt, dt / 6.0
    for i in range(n_steps):
        t = i * dt
        # Velocity over ground in the body frame, which the controller regulates.
        c, sn = cos(psi), sin(psi)
        vx, vy = water_velocity(t, x, y)
        if t < hold_until:
            tu, tv, tr = ctrl.hold(x, y, psi, ur + c * vx + sn * vy, vr - sn * vx + c * vy, r,
                                   dt, start_point)
        else:
            tu, tv, tr = ctrl.step(x, y, psi, ur + c * vx + sn * vy, vr - sn * vx + c * vy, r,
                                   dt)

        k1 = f(t, x, y, psi, ur, vr, r, tu, tv, tr)
        k2 = f(t + h2, x + h2 * k1[0], y + h2 * k1[1], psi + h2 * k1[2], ur + h2 * k1[3],
               vr + h2 * k1[4], r + h2 * k1[5], tu, tv, tr)
        k3 = f(t + h2, x + h2 * k2[0], y + h2 * k2[1], psi + h2 * k2[2], ur + h2 * k2[3],
               vr + h2 * k2[4], r + h2 * k2[5], tu, tv, tr)
        k4 = f(t + dt, x + dt * k3[0], y + dt * k3[1], psi + dt * k3[2], ur + dt * k3[3],
               vr + dt * k3[4], r + dt * k3[5], tu, tv, tr)
        x += h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
        y += h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
        psi += h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
        ur += h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
        vr += h6 * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4])
        r += h6 * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5])
        if not (math.isfinite(x) and math.isfinite(ur) and math.isfinite(r)):
            raise FloatingPointError(f"simulation diverged at t = {t:.3f} s (state x={x}, "
                                     f"u={ur}, r={r}); lower dt_s or the controller gains")
        ts.append((i + 1) * dt)
        xs.append(x)
        ys.append(y)
        psis.append(psi)
        urs.append(ur)
        vrs.append(vr)
        rs.append(r)
        if progress is not None and (i + 1) % report_every == 0:
            progress(min(1.0, (i + 1) / n_steps))
        if ctrl.done and t_done is None:
            t_done = (i + 1) * dt
        if stop_when_done and ctrl.done and (i + 1) * dt >= t_done + extension - 1e-9:
            break
    arrays = [np.asarray(a, dtype=float) for a in (ts, xs, ys, psis, urs, vrs, rs)]
    return arrays, ctrl, t_done


def _truth_at(times, arrays, water: WaterField):
    """Interpolated state at times: x, y, psi (unwrapped), yaw rate and the velocity over
    ground in the body frame (u, v, w) with the water velocity added exactly."""
    t = arrays[0]
    x, y, psi, ur, vr, r = (np.interp(times, t, a) for a in arrays[1:])
    vx, vy, vz = water.velocity(times, x, y)
    c, s = np.cos(psi), np.sin(psi)
    nu = np.column_stack([ur + c * vx + s * vy, vr - s * vx + c * vy, vz])
    return x, y, psi, r, nu


def simulate(scenario: Scenario, seed: Optional[int] = None,
             progress: Optional[Callable[[float], None]] = None) -> SensorLog:
    """Simulate a scenario and return its sensor log.

    seed: overrides scenario.seed. progress: optional callable(fraction in [0, 1]), called
    about 100 times and once with 1.0 at the end.

    Returns SensorLog(dvl, imu, truth, name=scenario.name, report, fixes, depth): dvl.v_body
    in body FLU with all DVL errors applied; imu.yaw in (-pi, pi], ENU; truth at truth_rate_hz
    with xy (world ENU), yaw (wrapped), v_body (surge, sway over ground) and z (up, = -depth);
    fixes (USBL and GPS, sorted by measurement time) and depth (pressure sensor) where enabled,
    else None; report: parameters, seeds, sample counts, derived wave figures, mission status,
    depth profile, fix counters, fix_outliers, datum and wall time.
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"simulate needs a gridnav.sim.Scenario, got {type(scenario).__name__}")
    scenario.validate()
    seed = scenario.seed if seed is None else int(seed)
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    started = time.perf_counter()
    root = np.random.SeedSequence(seed)
    wave_seq, dvl_seq, imu_seq = root.spawn(3)
    usbl_seq, gps_seq, depth_seq = root.spawn(3)  # after the first three: those stay as they were
    # Issue 17's error models, spawned after those (keys 6-8): off by default, and when on they
    # leave every other stream's draws alone.
    wander_seq, gps_err_seq, repeat_seq = root.spawn(3)
    water = WaterField(scenario.disturbance, np.random.default_rng(wave_seq))

    arrays, ctrl, t_done = _integrate(scenario, water, progress)
    t_end = float(arrays[0][-1])
    d = scenario.disturbance
    profile = DepthProfile.for_run(scenario.dive, d.vehicle_depth_m, t_end, t_done)

    t_truth = sample_times(scenario.truth_rate_hz, t_end)
    x, y, psi, _, nu = _truth_at(t_truth, arrays, water)
    truth = Trajectory(t=t_truth, xy=np.column_stack([x, y]), yaw=wrap_angle(psi),
                       v_body=nu[:, :2], z=profile.z(t_truth))

    t_dvl = sample_times(scenario.dvl.rate_hz, t_end, scenario.dvl.time_offset_s)
    _, _, _, r_dvl, nu_dvl = _truth_at(t_dvl, arrays, water)
    if profile.varies:
        nu_dvl[:, 2] += profile.vertical_velocity(t_dvl)
        altitude = d.water_depth_m - profile.depth(t_dvl)
    else:
        altitude = d.water_depth_m - d.vehicle_depth_m
    dvl, dvl_counts = measure_dvl(t_dvl, nu_dvl, r_dvl, scenario.dvl, water.waves_on,
                                  altitude, np.random.default_rng(dvl_seq),
                                  repeat_rng=np.random.default_rng(repeat_seq))

    t_imu = sample_times(scenario.imu.rate_hz, t_end)
    _, _, psi_imu, r_imu, _ = _truth_at(t_imu, arrays, water)
    imu, imu_info = measure_imu(t_imu, psi_imu, r_imu, scenario.imu,
                                np.random.default_rng(imu_seq),
                                wander_rng=np.random.default_rng(wander_seq))

    fix_parts, fix_info = [], {}
    if scenario.usbl.enabled:
        u = scenario.usbl
        t_usbl = sample_times(u.rate_hz, t_end, u.time_offset_s)
        xu, yu, _, _, _ = _truth_at(t_usbl, arrays, water)
        usbl, jumps, usbl_info = measure_usbl(
            t_usbl, np.column_stack([xu, yu, profile.z(t_usbl)]), u, t_end, usbl_seq)
        fix_parts.append((usbl, jumps))
        fix_info.update(usbl_info)
    if scenario.gps.enabled:
        t_gps = sample_times(scenario.gps.rate_hz, t_end)
        xg, yg, _, _, _ = _truth_at(t_gps, arrays, water)
        gps, gps_info = measure_gps(t_gps, np.column_stack([xg, yg]), profile.depth(t_gps),
                                    scenario.gps, np.random.default_rng(gps_seq),
                                    t_end=t_end, err_seq=gps_err_seq)
        fix_parts.append((gps, np.zeros(len(gps), dtype=bool)))
        fix_info.update(gps_info)
        if len(gps) == 0:
            fix_info["gps_note"] = (f"no GPS fix: the depth never came above gps.max_depth_m = "
                                    f"{scenario.gps.max_depth_m:g} m (enable the dive profile "
                                    f"or raise the vehicle)")
    fixes, outliers = merge_fixes(fix_parts) if fix_parts else (None, np.zeros(0, dtype=bool))
    depth = None
    if scenario.depth_sensor.enabled:
        t_depth = sample_times(scenario.depth_sensor.rate_hz, t_end)
        depth, depth_info = measure_depth(t_depth, profile.depth(t_depth), scenario.depth_sensor,
                                          np.random.default_rng(depth_seq))
        fix_info.update(depth_info)

    if progress is not None:
        progress(1.0)
    g = ctrl.guidance
    report = {
        "source": "gridnav.sim",
        "scenario": scenario.name,
        "description": scenario.description,
        "seed": seed,
        "seeds": {"root": seed, "waves": list(wave_seq.spawn_key), "dvl": list(dvl_seq.spawn_key),
                  "imu": list(imu_seq.spawn_key), "usbl": list(usbl_seq.spawn_key),
                  "gps": list(gps_seq.spawn_key), "depth": list(depth_seq.spawn_key),
                  "imu_wander": list(wander_seq.spawn_key),
                  "gps_error": list(gps_err_seq.spawn_key),
                  "dvl_repeat": list(repeat_seq.spawn_key)},
        "duration_s": t_end,
        "steps": int(len(arrays[0]) - 1),
        "path_kind": scenario.path.kind,
        "mission_complete": bool(ctrl.done) if g is not None else None,
        "mission_complete_s": t_done,
        "waypoints_reached": (len(g.reached) if g is not None and hasattr(g, "reached")
                              else None),
        "distance_m": truth.distance(),
        "controller_saturated_fraction": ctrl.saturated_steps / max(1, len(arrays[0]) - 1),
        "truth_samples": len(truth),
        **dvl_counts,
        **imu_info,
        "depth_profile": profile.summary(),
        **fix_info,
        "fix_count": len(fixes) if fixes is not None else 0,
        "fix_outliers": [int(i) for i in np.flatnonzero(outliers)],
        "datum": {"lat_deg": scenario.datum_lat_deg, "lon_deg": scenario.datum_lon_deg,
                  "alt_m": scenario.datum_alt_m},
        "water": water.summary(),
        "tank": list(scenario.tank) if scenario.tank is not None else None,
        "parameters": scenario.to_dict(),
        "wall_time_s": time.perf_counter() - started,
    }
    if scenario.duration_s is None and not ctrl.done:
        report["note"] = ("mission not complete at the time cap (3x nominal + 60 s); check "
                          "the path and controller")
    return SensorLog(dvl=dvl, imu=imu, truth=truth, name=scenario.name, report=report,
                     fixes=fixes, depth=depth)


def true_heading_offset(log: SensorLog, t) -> Optional[np.ndarray]:
    """The heading offset [rad] at times t (s) that, added to the log's AHRS yaw, turns the DVL
    velocity into the true direction over ground: wrap(psi_true + delta - yaw_AHRS), delta the
    DVL mounting yaw error (the reported velocity is turned by -delta), the AHRS yaw and the truth
    interpolated on their unwrapped angles. The quantity the grid-Kalman fusion's heading offset
    estimates (EstimatorConfig.heading_offset's sense). None for a log that is not a simulation
    (no truth yaw or no simulator parameters in its report)."""
    params = (log.report or {}).get("parameters") if log.report else None
    if (log.truth is None or log.truth.yaw is None or len(log.truth) < 2 or not params
            or "dvl" not in params or len(log.imu) < 2):
        return None
    t = np.asarray(t, dtype=float)
    psi = np.interp(t, log.truth.t, np.unwrap(log.truth.yaw))
    yaw = np.interp(t, log.imu.t, np.unwrap(log.imu.yaw))
    delta = math.radians(float(params["dvl"].get("mount_yaw_error_deg", 0.0)))
    return wrap_angle(psi + delta - yaw)
