"""Measure the heading offset of a log's AHRS against its position fixes, and how it wanders.

For a log with a body velocity (DVL, or a wheeled robot's odometry twist), an AHRS heading and
position fixes (GPS), it dead-reckons the track with the AHRS heading as given, then aligns that
track to the fixes in sliding windows: in each window of W seconds (default 60 s, step 10 s) the
2-D rotation angle theta and translation that best map the dead-reckoned positions at the fix
times onto the fixes (least squares, Procrustes/Umeyama without scale: theta = atan2(sum of
cross products, sum of dot products) of the centred point sets). theta is the heading offset
over that window (the AHRS heading plus theta is the heading in the fixes' ENU frame). Windows
whose track spans less than --min-span metres are skipped (the rotation is unobservable).

Prints the windows' offsets, their mean and std, the range and a first-order Gauss-Markov fit
of the offset series (std about the mean; the lag at which the autocorrelation of the windows'
offsets falls below 1/e), what one global rotation leaves, and with --gm what a Gauss-Markov
wander of a given std and correlation time shows through the same windows. Used for the shared
robot_localization bag (docs/simulator_parameters.md):

    python scripts/measure_heading_offset.py ../shared/data/robot_localization_test1/test1.bag \\
        --dvl-topic /husky_velocity_controller/odom --imu-topic /imu/data \\
        --imu-mounting 1.570796327,0,-1.570796327 --fix-topic /fix --gm 15 120 --gm 25 120
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from gridnav.io import FrameConfig, Mounting, read_bag


def dead_reckon(log):
    """Positions (n, 2) at the DVL times, integrating the body velocity rotated by the AHRS
    heading (interpolated on the unwrapped angle); invalid samples hold no velocity."""
    t = log.dvl.t
    yaw = np.interp(t, log.imu.t, np.unwrap(log.imu.yaw))
    v = np.where(log.dvl.valid[:, None], log.dvl.v_body[:, :2], 0.0)
    c, s = np.cos(yaw), np.sin(yaw)
    ve = np.column_stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]])
    dt = np.diff(t, prepend=t[0])
    return t, np.cumsum(ve * dt[:, None], axis=0)


def align(a, b):
    """Rotation angle theta [rad] and rms residual [m] of the rigid 2-D motion taking point set
    a (k, 2) onto b (k, 2) in least squares."""
    ac, bc = a - a.mean(axis=0), b - b.mean(axis=0)
    cross = np.sum(ac[:, 0] * bc[:, 1] - ac[:, 1] * bc[:, 0])
    dot = np.sum(ac * bc)
    theta = math.atan2(cross, dot)
    c, s = math.cos(theta), math.sin(theta)
    rot = ac @ np.array([[c, s], [-s, c]])
    return theta, float(np.sqrt(np.mean(np.sum((rot - bc) ** 2, axis=1))))


def gm_window_stats(sigma_deg, tau_s, duration_s, window_s, step_s, records=1000, seed=1):
    """Median and 10-90 % of the windows' std and range [deg] that a Gauss-Markov wander
    (sigma_deg, tau_s) shows through the same windows over duration_s, each window's offset taken
    as the wander's mean over it, in `records` simulated records."""
    from gridnav.sim.fix_sensors import gauss_markov
    t = np.arange(0.0, duration_s, 1.0)
    starts = np.arange(0.0, duration_s - window_s + 1e-9, step_s)
    mean_over = np.array([((t >= a) & (t < a + window_s)) / window_s for a in starts])
    offsets = mean_over @ gauss_markov(t, sigma_deg, tau_s, np.random.default_rng(seed),
                                       dims=records)
    std, span = offsets.std(axis=0), np.ptp(offsets, axis=0)
    lags = [efold_lag(offsets[:, k]) for k in range(records)]
    lag = float(np.nanmedian([np.nan if x is None else x * step_s for x in lags]))
    return ([np.median(std), *np.percentile(std, [10, 90])],
            [np.median(span), *np.percentile(span, [10, 90])], lag)


def efold_lag(x):
    """First lag (in steps) at which the sample autocorrelation of x falls below 1/e (None: never)."""
    x = np.asarray(x, float) - np.mean(x)
    for k in range(1, len(x)):
        if np.dot(x[k:], x[:-k]) / np.dot(x, x) < math.exp(-1.0):
            return k
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bag")
    ap.add_argument("--dvl-topic")
    ap.add_argument("--imu-topic")
    ap.add_argument("--imu-mounting", default=None)
    ap.add_argument("--fix-topic", required=True)
    ap.add_argument("--window", type=float, default=60.0, help="window length [s]")
    ap.add_argument("--step", type=float, default=10.0, help="window step [s]")
    ap.add_argument("--min-span", type=float, default=10.0, help="least track extent [m]")
    ap.add_argument("--gm", type=float, nargs=2, action="append", metavar=("STD_DEG", "TAU_S"),
                    help="also print what a Gauss-Markov wander of this std and correlation "
                         "time shows through the same windows (repeatable)")
    args = ap.parse_args()
    frames = FrameConfig(imu_mounting=Mounting.parse(args.imu_mounting) if args.imu_mounting
                         else Mounting())
    log = read_bag(args.bag, dvl_topic=args.dvl_topic, imu_topic=args.imu_topic, truth_topic="",
                   frames=frames, fix_topics=[args.fix_topic])
    t_dr, dr = dead_reckon(log)
    f = log.fixes
    inside = (f.t >= t_dr[0]) & (f.t <= t_dr[-1])
    ft, fxy = f.t[inside], f.xyz[inside, :2]
    dxy = np.column_stack([np.interp(ft, t_dr, dr[:, i]) for i in range(2)])
    theta_all, res_all = align(dxy, fxy)
    print(f"{len(ft)} fixes over {ft[-1] - ft[0]:.0f} s, dead-reckoned track "
          f"{np.sum(np.hypot(*np.diff(dr, axis=0).T)):.0f} m")
    print(f"one rotation for the whole run: {math.degrees(theta_all):.1f} deg, rms residual "
          f"{res_all:.1f} m")
    rows = []
    start = ft[0]
    while start + args.window <= ft[-1] + 1e-9:
        w = (ft >= start) & (ft < start + args.window)
        span = float(np.max(np.ptp(fxy[w], axis=0))) if w.sum() >= 3 else 0.0
        if span >= args.min_span:
            theta, res = align(dxy[w], fxy[w])
            rows.append((start - ft[0], theta, res, span))
        start += args.step
    if not rows:
        print("no window spans --min-span metres")
        return 1
    print("\n| window start [s] | offset [deg] | rms residual [m] | span [m] |\n|---:|---:|---:|---:|")
    for t0, th, res, span in rows:
        print(f"| {t0:.0f} | {math.degrees(th):.1f} | {res:.2f} | {span:.0f} |")
    th = np.degrees(np.unwrap([r[1] for r in rows]))
    print(f"\nwindows: {len(rows)} ({args.window:g} s, step {args.step:g} s); offset mean "
          f"{th.mean():.1f} deg, std {th.std():.1f} deg, range {th.min():.1f} .. {th.max():.1f} deg "
          f"({th.max() - th.min():.1f} deg)")
    for sigma, tau in args.gm or []:
        std, span, lag = gm_window_stats(sigma, tau, ft[-1] - ft[0], args.window, args.step)
        print(f"Gauss-Markov {sigma:g} deg, {tau:g} s through the same windows (1000 records): "
              f"std {std[0]:.1f} deg (10-90 %: {std[1]:.1f}-{std[2]:.1f}), range {span[0]:.0f} "
              f"deg ({span[1]:.0f}-{span[2]:.0f}), autocorrelation below 1/e after {lag:.0f} s "
              "(median)")
    # Correlation time: autocorrelation of the offset series (steps of args.step s) falls to 1/e.
    below = efold_lag(th)
    if below is not None:
        print(f"autocorrelation of the windows' offsets below 1/e after {below * args.step:.0f} s "
              "(overlapping windows over one short record: this does not pin the wander's "
              "correlation time down; compare --gm)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
