"""DVL and AHRS/gyro measurement models, applied (vectorized) to the true motion.

DVL (Water Linked A50 class), pings at t_k = time_offset_s + k / rate_hz. With the true
velocity over ground in the body frame nu = (u, v, w) (w: heave carried by the wave), the
yaw rate r and the uncompensated lever arm l = (l_x, l_y)::

    v_dvl   = nu + (-r l_y, r l_x, 0)
    v_meas  = (1 + e_s) Rz(-delta) v_dvl + n,   n ~ N(0, diag(s_h^2, s_h^2, s_z^2))

e_s the scale-factor error, delta the mounting yaw error (the DVL is turned by +delta,
the velocity it reports is turned by -delta), s_h = noise_std, s_z = noise_std_z, both
multiplied by wave_noise_factor while waves are on. Bottom lock is lost in bursts: a
two-state Markov chain with stationary invalid fraction p (invalid_prob, plus
wave_invalid_prob with waves) and mean burst length L pings (P(invalid -> valid) = 1/L,
P(valid -> invalid) = p / (L (1 - p))). Invalid pings carry finite garbage, uniform in
+-max_velocity_mps. Reported covariance: diag((c s_h)^2, (c s_h)^2, (c s_z)^2) with
c = cov_report_factor for valid pings, diag(V^2/3) (the garbage variance) for invalid
ones; figure of merit fom = c s_h (valid) or V / sqrt(3) (invalid); altitude =
water depth - vehicle depth on a flat floor (NaN when invalid).

Repeated telemetry (repeat_prob = p_r): each ping after the first, independently with
probability p_r, carries the previous message's sample (velocity, covariance, fom, validity,
altitude) under its own time stamp, as a driver that re-sends its last report when the new
one is late; a repeat can follow a repeat. Drawn from a separate stream (repeat_rng).

AHRS heading at t_j = j / rate_hz, world ENU, wrapped to (-pi, pi]::

    yaw_meas = wrap(psi + b0 + drift * t + B(t) + W(t) + n_psi)

B a random walk (yaw_bias_rw), n_psi white, W a first-order Gauss-Markov wander (magnetic
disturbance; yaw_wander_std_deg = sigma_w, yaw_wander_tau_s = tau_w, started stationary,
exact discretisation W_j = a W_{j-1} + sqrt(1 - a^2) sigma_w w_j, a = exp(-dt / tau_w), drawn
from a separate stream, wander_rng). The gyro does not see W (a magnetic error). Gyro yaw
rate: r + b_g + B_g(t) + n_r.
Reported variances (report_variance): the white-noise variances only, as an AHRS does.
"""
from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

from ..angles import wrap_angle
from ..data import DvlSamples, ImuSamples
from .fix_sensors import gauss_markov
from .params import DvlParams, ImuParams


def sample_times(rate_hz: float, duration_s: float, offset_s: float = 0.0) -> np.ndarray:
    """offset + k / rate for k = 0, 1, ... while <= duration (1e-9 s tolerance) [s]."""
    if offset_s > duration_s:
        return np.zeros(0)
    n = int(math.floor((duration_s - offset_s) * rate_hz + 1e-9)) + 1
    return offset_s + np.arange(n) / rate_hz


def invalid_mask(n: int, fraction: float, burst_mean: float,
                 rng: np.random.Generator) -> np.ndarray:
    """(n,) bool, True for invalid pings: two-state Markov chain (see module docstring)."""
    draws = rng.random(n + 1)
    if fraction <= 0.0 or n == 0:
        return np.zeros(n, dtype=bool)
    leave_invalid = 1.0 / burst_mean
    enter_invalid = fraction / (burst_mean * (1.0 - fraction))
    if enter_invalid > 1.0:
        raise ValueError(f"dvl invalid fraction {fraction:g} with burst mean {burst_mean:g} "
                         "pings is not reachable (needs fraction <= L / (L + 1))")
    state = bool(draws[0] < fraction)  # start from the stationary distribution
    out = np.empty(n, dtype=bool)
    for i in range(n):
        out[i] = state
        state = (draws[i + 1] >= leave_invalid) if state else (draws[i + 1] < enter_invalid)
    return out


def repeat_source(n: int, prob: float, rng: Optional[np.random.Generator]) -> np.ndarray:
    """(n,) int: index of the ping whose sample message i carries (i itself, or the source of
    message i - 1 when message i repeats it, with probability prob for i >= 1)."""
    src = np.arange(n)
    if prob <= 0.0 or n < 2 or rng is None:
        return src
    repeat = rng.random(n) < prob
    repeat[0] = False
    for i in np.flatnonzero(repeat):  # in order: a repeat of a repeat carries the older sample
        src[i] = src[i - 1]
    return src


def measure_dvl(t: np.ndarray, nu_body: np.ndarray, yaw_rate: np.ndarray, p: DvlParams,
                waves_on: bool, altitude_m: float,
                rng: np.random.Generator,
                repeat_rng: Optional[np.random.Generator] = None) -> Tuple[DvlSamples, dict]:
    """DVL samples from the truth at the ping times.

    t: (n,) s. nu_body: (n, 3) true velocity over ground, body FLU [m/s]. yaw_rate: (n,)
    rad/s. repeat_rng: the stream of the repeated-telemetry draws (needed when
    p.repeat_prob > 0). Returns the samples and counters for the report.
    """
    n = len(t)
    factor = p.wave_noise_factor if waves_on else 1.0
    std = np.array([p.noise_std, p.noise_std, p.noise_std_z]) * factor
    invalid_fraction = p.invalid_prob + (p.wave_invalid_prob if waves_on else 0.0)
    # Draw in a fixed order so that each stream is reproducible from the seed.
    noise = rng.standard_normal((n, 3)) * std
    invalid = invalid_mask(n, invalid_fraction, p.invalid_burst_mean, rng)
    garbage = rng.uniform(-p.max_velocity_mps, p.max_velocity_mps, size=(n, 3))

    lx, ly = p.lever_arm_xy
    v = np.array(nu_body, dtype=float, copy=True)
    v[:, 0] -= yaw_rate * ly
    v[:, 1] += yaw_rate * lx
    delta = math.radians(p.mount_yaw_error_deg)
    c, s = math.cos(delta), math.sin(delta)
    gain = 1.0 + p.scale_factor_error
    meas = np.empty_like(v)
    meas[:, 0] = gain * (c * v[:, 0] + s * v[:, 1])
    meas[:, 1] = gain * (-s * v[:, 0] + c * v[:, 1])
    meas[:, 2] = gain * v[:, 2]
    meas += noise
    meas[invalid] = garbage[invalid]

    reported = (p.cov_report_factor * std) ** 2
    garbage_var = p.max_velocity_mps ** 2 / 3.0
    cov = np.zeros((n, 3, 3))
    cov[:, [0, 1, 2], [0, 1, 2]] = reported
    cov[invalid] = np.eye(3) * garbage_var
    fom = np.where(invalid, math.sqrt(garbage_var), p.cov_report_factor * std[0])
    altitude = np.where(invalid, np.nan, altitude_m)
    valid = ~invalid
    if p.repeat_prob > 0.0:
        if repeat_rng is None:
            raise ValueError("dvl.repeat_prob > 0 needs repeat_rng (the repeats' stream)")
        src = repeat_source(n, p.repeat_prob, repeat_rng)
        meas, valid, cov, fom = meas[src], valid[src], cov[src], fom[src]
        altitude = np.broadcast_to(altitude, (n,))[src]
    else:
        src = np.arange(n)
    samples = DvlSamples(t=t, v_body=meas, valid=valid, cov=cov, fom=fom,
                         altitude=altitude)
    counts = {"dvl_samples": int(n), "dvl_repeated": int(np.count_nonzero(src != np.arange(n))),
              "dvl_invalid": int(invalid.sum()),
              "dvl_invalid_fraction": float(invalid.mean()) if n else 0.0,
              "dvl_invalid_fraction_expected": float(invalid_fraction),
              "dvl_noise_std_mps": [float(x) for x in std]}
    return samples, counts


def measure_imu(t: np.ndarray, yaw: np.ndarray, yaw_rate: np.ndarray, p: ImuParams,
                rng: np.random.Generator,
                wander_rng: Optional[np.random.Generator] = None) -> Tuple[ImuSamples, dict]:
    """AHRS heading and gyro yaw rate at times t (m,) s from true yaw (rad, unwrapped or
    not) and yaw rate (rad/s). wander_rng: the stream of the heading wander (needed when
    p.yaw_wander_std_deg > 0). Returns the samples and the true biases for the report
    (imu_yaw_bias_start_deg, imu_yaw_bias_end_deg, imu_yaw_bias_range_deg: the whole heading
    error b0 + drift t + B + W at the ends and its range)."""
    m = len(t)
    dt = 1.0 / p.rate_hz
    deg = math.pi / 180.0
    white_yaw = rng.standard_normal(m) * p.yaw_noise_std_deg * deg
    rw_yaw = rng.standard_normal(m) * (p.yaw_bias_rw_deg_per_sqrt_min * deg
                                       * math.sqrt(dt / 60.0))
    white_rate = rng.standard_normal(m) * p.gyro_noise_std_deg_s * deg
    rw_rate = rng.standard_normal(m) * p.gyro_bias_rw_deg_s_per_sqrt_s * deg * math.sqrt(dt)
    rw_yaw[0] = rw_rate[0] = 0.0  # the biases start at their configured values
    yaw_bias = (p.yaw_bias_deg * deg + p.yaw_drift_deg_per_min * deg / 60.0 * t
                + np.cumsum(rw_yaw))
    rate_bias = p.gyro_bias_deg_s * deg + np.cumsum(rw_rate)
    if p.yaw_wander_std_deg > 0.0:
        if wander_rng is None:
            raise ValueError("imu.yaw_wander_std_deg > 0 needs wander_rng (the wander's stream)")
        wander = gauss_markov(t, p.yaw_wander_std_deg * deg, p.yaw_wander_tau_s, wander_rng,
                              dims=1)[:, 0]
        yaw_bias = yaw_bias + wander
    yaw_meas = wrap_angle(yaw + yaw_bias + white_yaw)
    rate_meas = yaw_rate + rate_bias + white_rate
    if p.report_variance:
        yaw_var = np.full(m, (p.yaw_noise_std_deg * deg) ** 2)
        rate_var = np.full(m, (p.gyro_noise_std_deg_s * deg) ** 2)
    else:
        yaw_var = rate_var = None
    samples = ImuSamples(t=t, yaw=yaw_meas, yaw_rate=rate_meas, yaw_var=yaw_var,
                         yaw_rate_var=rate_var)
    info = {"imu_samples": int(m),
            "imu_yaw_bias_start_deg": float(np.degrees(yaw_bias[0])) if m else 0.0,
            "imu_yaw_bias_end_deg": float(np.degrees(yaw_bias[-1])) if m else 0.0,
            "imu_yaw_bias_range_deg": ([float(np.degrees(yaw_bias.min())),
                                        float(np.degrees(yaw_bias.max()))] if m else None),
            "imu_gyro_bias_end_deg_s": float(np.degrees(rate_bias[-1])) if m else 0.0}
    return samples, info
