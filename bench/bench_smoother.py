"""The offline smoother and the covariance consistency (issue 17, items 5 and 6), against the truth.

For each scenario (default survey_sparse, plus any given with --scenarios) and seed (1-5 by
default) it simulates the mission, replays it through the streaming estimator with the fusion's
history recorded (``run_log(..., smooth=True)``) and reports, against the simulated truth:

  * RMSE of grid cells, EKF, the forward fusion and the RTS smoother, and the ratio smoother /
    fusion (the issue's target: at most 0.7 on survey_sparse and harbour_gnss);
  * consistency of the fusion and the smoother (gridnav.metrics.consistency): average NEES
    (2 degrees of freedom, ideal 2; target 1-4) and the share inside the 95 % ellipse (target
    85-99 %); the same for grid cells and the EKF;
  * the time the smoothing pass adds (the run with the history recorded and smoothed, against
    the run without).

Usage:  python bench/bench_smoother.py [--scenarios survey_sparse ...] [--seeds 1 2 3 4 5]
        [--set KEY=VALUE ...] [--fix-period S]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from gridnav import metrics as gm
from gridnav.pipeline import EstimatorConfig, run_log
from gridnav.sim import load_scenario, simulate


def start_config(log) -> EstimatorConfig:
    """Start where the truth is at the first DVL sample (as `gridnav simulate` aligns)."""
    x0 = (float(np.interp(log.dvl.t[0], log.truth.t, log.truth.xy[:, 0])),
          float(np.interp(log.dvl.t[0], log.truth.t, log.truth.xy[:, 1])))
    return EstimatorConfig(initial_position=x0)


def one(scenario: str, seed: int, overrides: dict, fix_period) -> dict:
    from gridnav import fixes as gf
    log = simulate(load_scenario(scenario, overrides or None), seed=seed)
    if fix_period:
        import dataclasses
        log = dataclasses.replace(log, fixes=gf.subset_fixes(log.fixes, gf.thin_fixes(log.fixes, fix_period)))
    config = start_config(log)
    t0 = time.perf_counter()
    run_log(log, config, n_snapshots=0)
    forward_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = run_log(log, config, n_snapshots=0, smooth=True)
    smooth_s = time.perf_counter() - t0
    ref_t, ref_xy = log.truth.t, log.truth.xy
    out = {"forward_s": forward_s, "smooth_s": smooth_s}
    for key, xy, cov in (("grid", r.grid_xy, r.grid_cov), ("ekf", r.ekf_xy, r.ekf_cov[:, :2, :2]),
                         ("fusion", r.fusion_xy, r.fusion_cov), ("smoothed", r.smoothed_xy, r.smoothed_cov)):
        m = gm.position_metrics(r.t, xy, ref_t, ref_xy)
        c = gm.consistency(r.t, xy, cov, ref_t, ref_xy)
        out[key] = {"rmse": m["rmse_m"], "nees": c["nees"], "in95": c["in_95_pct"]}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["survey_sparse"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3, 4, 5])
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override")
    ap.add_argument("--fix-period", type=float, default=None, help="feed at most one fix per S seconds")
    args = ap.parse_args()
    overrides = {}
    for item in args.set:
        key, value = item.split("=", 1)
        try:
            overrides[key] = float(value)
        except ValueError:
            overrides[key] = value
    for scenario in args.scenarios:
        print(f"\n{scenario}" + (f" (fix period {args.fix_period:g} s)" if args.fix_period else ""))
        print(f"{'seed':>4} | {'grid':>7} {'ekf':>7} {'fusion':>7} {'smoothed':>8} {'ratio':>6} | "
              f"{'NEES f':>7} {'in95 f':>6} {'NEES s':>7} {'in95 s':>6} | {'NEES g':>7} {'NEES e':>7} | "
              f"{'run s':>6} {'+smooth s':>9}")
        rows = []
        for seed in args.seeds:
            o = one(scenario, seed, overrides, args.fix_period)
            rows.append(o)
            print(f"{seed:>4} | {o['grid']['rmse']:7.3f} {o['ekf']['rmse']:7.3f} {o['fusion']['rmse']:7.3f} "
                  f"{o['smoothed']['rmse']:8.3f} {o['smoothed']['rmse'] / o['fusion']['rmse']:6.3f} | "
                  f"{o['fusion']['nees']:7.2f} {o['fusion']['in95']:6.1f} {o['smoothed']['nees']:7.2f} "
                  f"{o['smoothed']['in95']:6.1f} | {o['grid']['nees']:7.2f} {o['ekf']['nees']:7.2f} | "
                  f"{o['forward_s']:6.1f} {o['smooth_s'] - o['forward_s']:9.2f}", flush=True)
        mean = {k: float(np.mean([o[k]["rmse"] for o in rows])) for k in ("grid", "ekf", "fusion", "smoothed")}
        ratio = mean["smoothed"] / mean["fusion"]
        print(f"mean | {mean['grid']:7.3f} {mean['ekf']:7.3f} {mean['fusion']:7.3f} {mean['smoothed']:8.3f} "
              f"{ratio:6.3f} | " + " ".join(
                  f"{np.mean([o[k][q] for o in rows]):7.2f}" for k in ("fusion", "smoothed") for q in ("nees", "in95")))
        print(f"target smoother <= 0.7 x fusion: {'PASS' if ratio <= 0.7 else 'MISS'} ({ratio:.3f})")
        for k in ("fusion", "smoothed"):
            nees = float(np.mean([o[k]["nees"] for o in rows]))
            in95 = float(np.mean([o[k]["in95"] for o in rows]))
            ok = 1.0 <= nees <= 4.0 and 85.0 <= in95 <= 99.0
            print(f"target {k} NEES in [1, 4], 95 % coverage in [85, 99]: {'PASS' if ok else 'MISS'} "
                  f"(NEES {nees:.2f}, {in95:.1f} %)")


if __name__ == "__main__":
    main()
