"""Absolute-position and depth sensor models: USBL, GPS at the surface, pressure depth.

All positions are world ENU [m] about the scenario datum; every fix is stamped at its
measurement time t and carries its arrival time (t + latency) in PositionFixes.arrival.

USBL (UsblParams), pings at t_k = time_offset_s + k / rate_hz. The transceiver at T (known,
ENU) measures the vector to the vehicle p - T in slant range rho, azimuth alpha (CCW from east)
and elevation eps (above the horizontal)::

    rho_m = rho + n_rho,  alpha_m = alpha + n_alpha,  eps_m = eps + n_eps
    n_rho ~ N(0, range_std^2),  n_alpha, n_eps ~ N(0, bearing_std^2)
    fix   = T + b(t) + rho_m (cos eps_m cos alpha_m, cos eps_m sin alpha_m, sin eps_m) + j

b(t) = (b_x, b_y, 0) is the topside GPS error of the transceiver position, a first-order
Gauss-Markov process per horizontal axis, stationary std wander_std_m, correlation time tau::

    b_k = a b_{k-1} + sqrt(1 - a^2) sigma w_k,   a = exp(-(t_k - t_{k-1}) / tau),  b_0 ~ N(0, sigma^2)

(exact discretisation; E|b(t+T) - b(t)|^2 = 4 sigma^2 (1 - exp(-T / tau)) horizontally). j is
a jump: with probability jump_prob per ping a horizontal displacement of uniform length in
[jump_min_m, jump_max_m] in a uniformly random direction, else 0. Pings are lost independently
with probability dropout_prob, and during outages (Poisson starts at outage_rate_per_h, lengths
exponential with mean outage_mean_s). Latency L_k ~ U[latency_min_s, latency_max_s]; the system
delivers in order, arrival_k = max(t_k + L_k, arrival_{k-1}), which keeps every latency inside
the same interval.

Reported covariance (as the systems report one position std, derived from the range and
bearing errors [CS-ACC]): s^2 = range_std^2 + (rho_m sin bearing_std)^2 + reported_gnss_std^2,
cov = s^2 I (3 x 3). Since the true acoustic error has std range_std along the line of sight and
about rho bearing_std across it, s^2 I bounds it in every direction; the topside GPS wander (by
default) and the jumps are not in it: the system does not know them.

Independent random streams (children of the USBL SeedSequence, in this order): range and
bearing noise, wander, jumps, dropouts, outages, latency. Changing one parameter therefore
leaves the draws of the other error sources alone.

GPS (GpsParams): epochs at j / rate_hz; a fix while the depth is below max_depth_m (antenna out
of the water) and the epoch is not dropped, fix = (x, y) + g(t) + N(0, noise_std^2 I), z NaN
(horizontal only), cov diag(s^2, s^2) with s^2 = noise_std^2 + error_std^2 (a receiver reports
its total error, not its correlation) and the z row and column NaN; arrival = t + latency_s.
g(t) is a first-order Gauss-Markov error per horizontal axis (error_std_m, error_tau_s; the same
discretisation as the USBL wander, run over every epoch, submerged ones too, so the error seen
after a dive has decorrelated as the time under water says). Dropped: independently with
probability dropout_prob, and during outages (Poisson starts at outage_rate_per_h, lengths
exponential with mean outage_mean_s). The correlated error and the drops come from their own
stream (err_seq; children in this order: error, dropouts, outages), so the white noise draws
are those of a log without them.

Depth (DepthSensorParams): depth_k = d(t_k) + offset_m + N(0, noise_std^2) at k / rate_hz,
var = noise_std^2 (the offset is not reported).
"""
from __future__ import annotations

import math
from typing import List, Optional, Tuple

import numpy as np

from ..data import DepthSamples, PositionFixes
from .params import DepthSensorParams, GpsParams, UsblParams

USBL_SOURCE = "usbl"
GPS_SOURCE = "gps"


def gauss_markov(t: np.ndarray, sigma: float, tau: float, rng: np.random.Generator,
                 dims: int = 2) -> np.ndarray:
    """(n, dims) first-order Gauss-Markov process at times t (s, increasing), stationary std
    sigma, correlation time tau [s], started from its stationary distribution."""
    n = len(t)
    w = rng.standard_normal((n, dims))
    out = np.zeros((n, dims))
    if n == 0 or sigma <= 0.0:
        return out
    a = np.exp(-np.diff(t) / tau).tolist()
    q = (sigma * np.sqrt(1.0 - np.exp(-2.0 * np.diff(t) / tau))).tolist()
    for d in range(dims):
        wd = w[:, d].tolist()
        b = sigma * wd[0]
        col = [b]
        for k in range(1, n):  # plain floats: ~10x faster than NumPy rows
            b = a[k - 1] * b + q[k - 1] * wd[k]
            col.append(b)
        out[:, d] = col
    return out


def outage_mask(t: np.ndarray, rate_per_h: float, mean_s: float, t_end: float,
                rng: np.random.Generator) -> Tuple[np.ndarray, List[List[float]]]:
    """(n,) bool, True for times t (increasing) inside an outage [start, start + length), and
    the outages [[start, length], ...] [s]: Poisson count at rate_per_h over [0, t_end], starts
    uniform, lengths exponential with mean mean_s."""
    count = int(rng.poisson(rate_per_h * t_end / 3600.0)) if rate_per_h > 0.0 else 0
    starts = np.sort(rng.uniform(0.0, t_end, size=count))
    lengths = rng.exponential(mean_s, size=count)
    mask = np.zeros(len(t), dtype=bool)
    lo = np.searchsorted(t, starts, side="left")            # first t >= start
    hi = np.searchsorted(t, starts + lengths, side="left")  # first t >= end
    for a, b in zip(lo, hi):
        mask[a:b] = True
    return mask, [[float(s), float(length)] for s, length in zip(starts, lengths)]


def measure_usbl(t: np.ndarray, xyz: np.ndarray, p: UsblParams, t_end: float,
                 seq: np.random.SeedSequence) -> Tuple[PositionFixes, np.ndarray, dict]:
    """USBL fixes from the true positions xyz (n, 3) [m, ENU] at the ping times t (n,) [s].

    Returns the delivered fixes, a bool mask over them (True for jumps) and counters for the
    report (see the module docstring for the model)."""
    n = len(t)
    noise_rng, wander_rng, jump_rng, drop_rng, outage_rng, latency_rng = (
        np.random.default_rng(s) for s in seq.spawn(6))
    deg = math.pi / 180.0
    tx, ty = p.transceiver_xy
    rel = xyz - np.array([tx, ty, p.transceiver_z_m])
    horizontal = np.hypot(rel[:, 0], rel[:, 1])
    rho = np.sqrt(horizontal ** 2 + rel[:, 2] ** 2)
    alpha = np.arctan2(rel[:, 1], rel[:, 0])
    eps = np.arctan2(rel[:, 2], horizontal)
    noise = noise_rng.standard_normal((n, 3))
    rho_m = rho + p.range_std_m * noise[:, 0]
    alpha_m = alpha + p.bearing_std_deg * deg * noise[:, 1]
    eps_m = eps + p.bearing_std_deg * deg * noise[:, 2]
    acoustic = np.column_stack([rho_m * np.cos(eps_m) * np.cos(alpha_m),
                                rho_m * np.cos(eps_m) * np.sin(alpha_m),
                                rho_m * np.sin(eps_m)])
    wander = gauss_markov(t, p.wander_std_m, p.wander_tau_s, wander_rng)

    jump_draw = jump_rng.random(n)
    jump_len = jump_rng.uniform(p.jump_min_m, p.jump_max_m, size=n)
    jump_dir = jump_rng.uniform(-math.pi, math.pi, size=n)
    jump = jump_draw < p.jump_prob
    jump_xy = np.where(jump[:, None], jump_len[:, None]
                       * np.column_stack([np.cos(jump_dir), np.sin(jump_dir)]), 0.0)

    fix = acoustic + np.array([tx, ty, p.transceiver_z_m])
    fix[:, :2] += wander + jump_xy

    dropped = drop_rng.random(n) < p.dropout_prob
    in_outage, outages = outage_mask(t, p.outage_rate_per_h, p.outage_mean_s, t_end, outage_rng)
    keep = ~(dropped | in_outage)

    latency = latency_rng.uniform(p.latency_min_s, p.latency_max_s, size=n)
    kept = np.flatnonzero(keep)
    arrival = t[kept] + latency[kept]
    if len(arrival):
        arrival = np.maximum.accumulate(arrival)

    std2 = (p.range_std_m ** 2 + (np.abs(rho_m) * math.sin(p.bearing_std_deg * deg)) ** 2
            + p.reported_gnss_std_m ** 2)
    cov = std2[kept, None, None] * np.eye(3)
    fixes = PositionFixes(t=t[kept], xyz=fix[kept], cov=cov, source=[USBL_SOURCE] * len(kept),
                          arrival=arrival)
    err = fix[kept] - xyz[kept]
    counts = {
        "usbl_pings": int(n),
        "usbl_fixes": int(len(kept)),
        "usbl_dropped_random": int(np.count_nonzero(dropped)),
        "usbl_dropped_outage": int(np.count_nonzero(in_outage & ~dropped)),
        "usbl_outages": outages,
        "usbl_jumps": int(np.count_nonzero(jump[kept])),
        "usbl_slant_range_m": ([float(rho.min()), float(rho.max())] if n else None),
        "usbl_reported_std_m": ([float(np.sqrt(std2[kept]).min()), float(np.sqrt(std2[kept]).max())]
                                if len(kept) else None),
        "usbl_latency_s": ([float((arrival - t[kept]).min()), float((arrival - t[kept]).max())]
                           if len(kept) else None),
        "usbl_wander_start_m": [float(v) for v in wander[0]] if n else None,
        "usbl_wander_end_m": [float(v) for v in wander[-1]] if n else None,
        "usbl_wander_max_m": float(np.hypot(*wander.T).max()) if n else None,
        "usbl_horizontal_error_median_m": (float(np.median(np.hypot(*err[~jump[kept], :2].T)))
                                           if np.any(~jump[kept]) else None),
    }
    return fixes, jump[kept], counts


def measure_gps(t: np.ndarray, xy: np.ndarray, depth: np.ndarray, p: GpsParams,
                rng: np.random.Generator, t_end: Optional[float] = None,
                err_seq: Optional[np.random.SeedSequence] = None) -> Tuple[PositionFixes, dict]:
    """GPS fixes at the times t (n,) where depth (n,) [m] < p.max_depth_m and the epoch is not
    dropped, from the true horizontal positions xy (n, 2) [m, ENU] (model: module docstring).
    err_seq: the stream of the correlated error and the drops (needed when any is on);
    t_end: the run's end [s] for the outages (default t[-1])."""
    n = len(t)
    noise = rng.standard_normal((n, 2)) * p.noise_std_m  # drawn for every time: reproducible
    up = depth < p.max_depth_m
    extra = p.error_std_m > 0.0 or p.dropout_prob > 0.0 or p.outage_rate_per_h > 0.0
    error = np.zeros((n, 2))
    info = {}
    if extra:
        if err_seq is None:
            raise ValueError("gps.error_std_m, gps.dropout_prob or gps.outage_rate_per_h > 0 "
                             "needs err_seq (their stream)")
        err_rng, drop_rng, outage_rng = (np.random.default_rng(c) for c in err_seq.spawn(3))
        error = gauss_markov(t, p.error_std_m, p.error_tau_s, err_rng)
        dropped = drop_rng.random(n) < p.dropout_prob
        end = float(t[-1]) if t_end is None and n else float(t_end or 0.0)
        in_outage, outages = outage_mask(t, p.outage_rate_per_h, p.outage_mean_s, end,
                                         outage_rng)
        info = {"gps_surface_epochs": int(np.count_nonzero(up)),
                "gps_dropped_random": int(np.count_nonzero(up & dropped)),
                "gps_dropped_outage": int(np.count_nonzero(up & in_outage & ~dropped)),
                "gps_outages": outages,
                "gps_error_max_m": float(np.hypot(*error.T).max()) if n else None}
        up = up & ~dropped & ~in_outage
    k = int(np.count_nonzero(up))
    xyz = np.full((k, 3), np.nan)
    xyz[:, :2] = xy[up] + error[up] + noise[up]
    cov = np.full((k, 3, 3), np.nan)
    cov[:, :2, :2] = np.eye(2) * (p.noise_std_m ** 2 + p.error_std_m ** 2)
    fixes = PositionFixes(t=t[up], xyz=xyz, cov=cov, source=[GPS_SOURCE] * k,
                          arrival=t[up] + p.latency_s)
    return fixes, {"gps_epochs": int(n), "gps_fixes": k, **info}


def measure_depth(t: np.ndarray, depth: np.ndarray, p: DepthSensorParams,
                  rng: np.random.Generator) -> Tuple[DepthSamples, dict]:
    """Pressure depth samples at times t (n,) from the true depth (n,) [m, positive down]."""
    n = len(t)
    meas = depth + p.offset_m + rng.standard_normal(n) * p.noise_std_m
    samples = DepthSamples(t=t, depth=meas, var=np.full(n, p.noise_std_m ** 2))
    return samples, {"depth_samples": int(n)}


def merge_fixes(parts: List[Tuple[PositionFixes, np.ndarray]]) -> Tuple[PositionFixes, np.ndarray]:
    """One PositionFixes of several sources, sorted by measurement time (stable: on equal
    times the order of ``parts``), and the merged flag arrays (e.g. the jump masks)."""
    t = np.concatenate([f.t for f, _ in parts])
    order = np.argsort(t, kind="stable")
    xyz = np.concatenate([f.xyz for f, _ in parts])[order]
    cov = np.concatenate([f.cov for f, _ in parts])[order]
    arrival = np.concatenate([f.arrival for f, _ in parts])[order]
    source = [s for f, _ in parts for s in f.source]
    flags = np.concatenate([np.asarray(m, dtype=bool) for _, m in parts])[order]
    merged = PositionFixes(t=t[order], xyz=xyz, cov=cov, source=[source[i] for i in order],
                           arrival=arrival)
    return merged, flags
