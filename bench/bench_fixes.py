"""Absolute fixes: how every estimator does on the survey scenarios, against issue 9's targets.

For each scenario (survey_usbl: USBL at about 1 Hz; survey_sparse: one fix a minute) and seed
(1-5 by default) it simulates the one-hour mission, replays it through the streaming estimator
(grid cells with place cells, the EKF, the grid-Kalman fusion, dead reckoning), and reports,
against the simulated truth:

  * RMSE over the mission, over its first and its last 10 minutes, and the final error, per
    estimator; the RMSE of the accepted fixes themselves (good fixes, truth known);
  * outliers: the share of the simulated USBL jumps each estimator rejected, and the share of
    good fixes it rejected;
  * delayed fixes: on one seed, the same mission fed per message with every fix delivered at
    its simulated arrival (0.3-2 s late) against delivered on time: the largest difference of
    the final trajectories (after the re-runs).

Then the targets (issue 9), each PASS / MISS with the margin:
  - every estimator that takes fixes beats the accepted fixes' RMSE and stays bounded
    (last 10 min RMSE <= 1.3 x first 10 min), on survey_usbl;
  - grid cells with place cells within 15 % of the EKF's RMSE, both scenarios;
  - fusion at least 30 % below the EKF on survey_sparse, not above it on survey_usbl;
  - >= 90 % of jumps rejected, <= 2 % of good fixes rejected;
  - delayed fixes within 1 cm of on-time.
Figures are means over the seeds.  Usage: python bench/bench_fixes.py [--seeds 1 2 3 4 5] [--quick]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from gridnav.pipeline import EstimatorConfig, StreamingEstimator, run_log
from gridnav.sim import load_scenario, simulate

ESTIMATORS = ("grid", "ekf", "fusion", "dr")
TAKE_FIXES = ("grid", "ekf", "fusion")
WINDOW_S = 600.0


def start_config(log, **overrides) -> EstimatorConfig:
    """Start where the truth is at the first DVL sample (as `gridnav simulate` aligns)."""
    x0 = (float(np.interp(log.dvl.t[0], log.truth.t, log.truth.xy[:, 0])),
          float(np.interp(log.dvl.t[0], log.truth.t, log.truth.xy[:, 1])))
    return EstimatorConfig(initial_position=x0, **overrides)


def evaluate(log, config):
    r = run_log(log, config, n_snapshots=0)
    ref = np.c_[np.interp(r.t, log.truth.t, log.truth.xy[:, 0]), np.interp(r.t, log.truth.t, log.truth.xy[:, 1])]
    first, last = r.t < r.t[0] + WINDOW_S, r.t > r.t[-1] - WINDOW_S
    paths = {"grid": r.grid_xy, "ekf": r.ekf_xy, "fusion": r.fusion_xy, "dr": r.dr_xy}
    out = {}
    for name, xy in paths.items():
        e2 = np.sum((xy - ref) ** 2, axis=1)
        out[name] = {"rmse": float(np.sqrt(e2.mean())), "first": float(np.sqrt(e2[first].mean())),
                     "last": float(np.sqrt(e2[last].mean())), "final": float(np.sqrt(e2[-1]))}
    f = r.fixes
    truth_f = np.c_[np.interp(f["t"], log.truth.t, log.truth.xy[:, 0]),
                    np.interp(f["t"], log.truth.t, log.truth.xy[:, 1])]
    err = np.linalg.norm(np.c_[f["x"], f["y"]] - truth_f, axis=1)
    jump = np.zeros(len(f["t"]), bool)
    jump[np.asarray(log.report.get("fix_outliers", []), dtype=int)] = True
    for name in TAKE_FIXES:
        accepted = f[name] == 1
        out[name]["jumps_rejected"] = float(np.mean(f[name][jump] != 1)) if jump.any() else float("nan")
        out[name]["good_rejected"] = float(np.mean(f[name][~jump] == 2))
        out[name]["accepted_fix_rmse"] = float(np.sqrt(np.mean(err[accepted & ~jump] ** 2)))
    out["fixes"] = {"n": int(len(err)), "jumps": int(jump.sum()), "good_rmse": float(np.sqrt(np.mean(err[~jump] ** 2)))}
    out["heading_offset_deg"] = float(np.degrees(r.heading_offset[-1]))
    return out


def delayed_difference(log, config) -> float:
    """Largest difference (m) between the final trajectories with fixes late and on time."""
    def feed(late: bool):
        est = StreamingEstimator(config)
        fixes = log.fixes
        arrival = np.where(np.isfinite(fixes.arrival), fixes.arrival, fixes.t) if late else fixes.t
        events = sorted([(t, 0, i) for i, t in enumerate(log.imu.t)] + [(t, 1, i) for i, t in enumerate(log.depth.t)] +
                        [(t, 2, i) for i, t in enumerate(arrival)] + [(t, 3, i) for i, t in enumerate(log.dvl.t)])
        imu, dvl, depth, fix = list(log.imu), list(log.dvl), list(log.depth), list(fixes)
        final = {}
        for _, kind, i in events:
            if kind == 0:
                est.add_imu(imu[i])
            elif kind == 1:
                est.add_depth(depth[i])
            elif kind == 2:
                est.add_fix(fix[i])
            else:
                est.add_dvl(dvl[i])
            for o in est.poll():
                final[o.t] = np.r_[o.grid_xy, o.ekf_state[:2], o.fusion_xy]
        for o in est.flush():
            final[o.t] = np.r_[o.grid_xy, o.ekf_state[:2], o.fusion_xy]
        return final, est.stats
    on_time, _ = feed(False)
    late, stats = feed(True)
    keys = sorted(on_time)
    assert keys == sorted(late)
    return float(max(np.max(np.abs(on_time[k] - late[k])) for k in keys)), stats


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    parser.add_argument("--quick", action="store_true", help="seeds 1-2, no delay check")
    args = parser.parse_args()
    seeds = [1, 2] if args.quick else args.seeds
    started = time.perf_counter()
    results = {}
    for scenario in ("survey_usbl", "survey_sparse"):
        results[scenario] = []
        for seed in seeds:
            log = simulate(load_scenario(scenario), seed=seed)
            results[scenario].append(evaluate(log, start_config(log)))
    mean = {s: {e: {k: float(np.nanmean([run[e][k] for run in runs])) for k in runs[0][e]}
                for e in list(ESTIMATORS) + ["fixes"]} for s, runs in results.items()}
    print(f"# Absolute fixes: seeds {seeds}, means (bench/bench_fixes.py)\n")
    print("| scenario | estimator | RMSE [m] | first 10 min | last 10 min | final [m] | jumps rejected "
          "| good fixes rejected |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for s, m in mean.items():
        for e in ESTIMATORS:
            x = m[e]
            extra = (f"{100 * x['jumps_rejected']:.0f} % | {100 * x['good_rejected']:.2f} %" if e in TAKE_FIXES
                     else "- | -")
            print(f"| {s} | {e} | {x['rmse']:.3f} | {x['first']:.3f} | {x['last']:.3f} | {x['final']:.3f} | {extra} |")
        print(f"| {s} | good fixes ({m['fixes']['n']:.0f}, {m['fixes']['jumps']:.1f} jumps) | "
              f"{m['fixes']['good_rmse']:.3f} | | | | | |")
    print("\nheading offset estimated by the fusion at the end (deg):",
          {s: [round(r["heading_offset_deg"], 2) for r in runs] for s, runs in results.items()})

    targets = []
    u, sp = mean["survey_usbl"], mean["survey_sparse"]
    for e in TAKE_FIXES:
        targets.append((f"survey_usbl: {e} RMSE below the accepted fixes'", u[e]["rmse"], u[e]["accepted_fix_rmse"],
                        u[e]["rmse"] < u[e]["accepted_fix_rmse"]))
        targets.append((f"survey_usbl: {e} last 10 min <= 1.3 x first 10 min", u[e]["last"], 1.3 * u[e]["first"],
                        u[e]["last"] <= 1.3 * u[e]["first"]))
    for s, m in mean.items():
        targets.append((f"{s}: grid within 15 % of the EKF", m["grid"]["rmse"], m["ekf"]["rmse"],
                        abs(m["grid"]["rmse"] - m["ekf"]["rmse"]) <= 0.15 * m["ekf"]["rmse"]))
    targets.append(("survey_sparse: fusion >= 30 % below the EKF", sp["fusion"]["rmse"], 0.7 * sp["ekf"]["rmse"],
                    sp["fusion"]["rmse"] <= 0.7 * sp["ekf"]["rmse"]))
    targets.append(("survey_usbl: fusion not above the EKF", u["fusion"]["rmse"], u["ekf"]["rmse"],
                    u["fusion"]["rmse"] <= u["ekf"]["rmse"]))
    for e in TAKE_FIXES:
        targets.append((f"survey_usbl: {e} rejects >= 90 % of jumps", u[e]["jumps_rejected"], 0.9,
                        u[e]["jumps_rejected"] >= 0.9))
        worst = max(u[e]["good_rejected"], sp[e]["good_rejected"])
        targets.append((f"{e} rejects <= 2 % of good fixes (worse scenario)", worst, 0.02, worst <= 0.02))
    if not args.quick:
        log = simulate(load_scenario("survey_usbl"), seed=seeds[0])
        diff, stats = delayed_difference(log, start_config(log))
        targets.append((f"delayed fixes ({stats['reruns']} re-runs) equal on-time within 1 cm", diff, 0.01,
                        diff <= 0.01))
    print("\n| target | value | bound | result |\n|---|---:|---:|---|")
    for name, value, bound, ok in targets:
        print(f"| {name} | {value:.4f} | {bound:.4f} | {'PASS' if ok else 'MISS'} |")
    print(f"\n({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
