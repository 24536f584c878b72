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
Then issue 17's scenarios and targets, each PASS / FAIL with the measured figure (and "not built"
where the code it needs is not there yet):
  - compass_offset (AHRS 110 deg off plus a 25 deg / 120 s wander, 1 Hz GNSS) at one fix per 20 s,
    default configuration (no --heading-offset, the default heading prior): fusion RMSE <= 3 m
    (also printed with every fix fed);
  - harbour_gnss at one fix per 20 s: fusion >= 10 % below the better of grid and EKF; smoother
    <= 0.7 x the forward fusion;
  - survey_usbl, survey_sparse: no estimator's RMSE above today's (BEFORE, measured on the code
    of the issue's start) by more than 5 %; smoother <= 0.7 x the forward fusion on survey_sparse;
  - consistency, where metrics.json carries it (NEES and 95 % coverage keys of an estimator's
    entry): average NEES in [1, 4] and coverage in [85, 99] % for the fusion and the smoother;
  - the real log: robot_localization's test1.bag (shared, a wheeled robot with GPS, IMU heading
    about 110 deg off and wandering) at one fix per 20 s against the withheld fixes: fusion RMSE
    <= 4 m; with every fix fed: at most 3 re-alignments (the fusion's ``fusion_realignments``
    counter where it exists; until then its gate recoveries, ``fusion_recoveries``, are shown).
The smoother is run where ``gridnav.experiment.evaluate`` takes ``smooth`` (issue 17, item 6).
Figures are means over the seeds.
Usage: python bench/bench_fixes.py [--seeds 1 2 3 4 5] [--quick] [--only-issue17] [--bag PATH]
"""
from __future__ import annotations

import argparse
import inspect
import time
from pathlib import Path

import numpy as np

from gridnav import experiment
from gridnav.pipeline import EstimatorConfig, StreamingEstimator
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
    """The survey figures of one run; through experiment.evaluate (what `gridnav simulate` runs:
    the same positions as run_log from the same start) so that metrics.json's entry, the
    smoother (where built) and its consistency figures come along."""
    entry, run = run_entry(log, None, config)
    r = run.result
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
    sk = smoothed_key(entry)
    if sk:
        out["smoothed"] = {"rmse": float(entry[sk]["rmse_m"])}
    out["consistency"] = {e: consistency_of(entry, e) for e in ("fusion", sk) if e and consistency_of(entry, e)}
    return out


# ----------------------------------------------------------------------------- issue 17

#: Today's figures (the "before" of issue 17), seeds 1-5 means, RMSE [m] against the truth, as
#: this script printed them on the issue's starting code (commit cbd8f63): the bound of "no
#: estimator worse by more than 5 %".
BEFORE = {
    "survey_usbl": {"grid": 2.778, "ekf": 2.778, "fusion": 2.647, "dr": 4.260},
    "survey_sparse": {"grid": 4.395, "ekf": 4.452, "fusion": 2.789, "dr": 4.260},
}
SHARED_BAG = Path(__file__).resolve().parents[2] / "shared" / "data" / "robot_localization_test1" / "test1.bag"
ISSUE17 = {"compass_offset": 20.0, "harbour_gnss": 20.0}  # scenario: fix period [s]
CONSISTENCY = {"nees": (1.0, 4.0), "coverage": (0.85, 0.99)}


def smoother_built() -> bool:
    return "smooth" in inspect.signature(experiment.evaluate).parameters


def run_entry(log, fix_period=None, config=None):
    """experiment.evaluate (what `gridnav simulate` / `replay` run, metrics.json's entry) with the
    smoother where it exists; returns (entry, RunOutput)."""
    kw = {"smooth": True} if smoother_built() else {}
    out = experiment.evaluate(log, config, fix_period=fix_period, n_snapshots=0, **kw)
    return out.entry, out


def consistency_of(entry: dict, estimator: str) -> dict:
    """The NEES and coverage figures of an estimator's metrics entry, where it carries them
    (keys containing 'nees' / 'coverage'; nested dicts searched too)."""
    found = {}

    def walk(d, prefix=""):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}.")
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                for kind in CONSISTENCY:
                    if kind in k.lower():
                        found[f"{prefix}{k}"] = float(v)
    walk(entry.get(estimator, {}) or {})
    # metrics.json's own form (gridnav.metrics.consistency): entry["consistency"][estimator] =
    # {"nees": mean NEES, "in_95_pct": % inside the 95 % ellipse}.
    own = (entry.get("consistency") or {}).get(estimator) or {}
    if own.get("nees") is not None:
        found["nees"] = float(own["nees"])
    if own.get("in_95_pct") is not None:
        found["coverage"] = float(own["in_95_pct"]) / 100.0
    return found


def smoothed_key(entry: dict):
    return next((k for k in ("smoothed", "smoother") if k in entry), None)


def issue17(seeds, bag_path, survey_means, survey_consistency=()):
    """Issue 17's scenarios and targets: prints the tables, returns the target rows."""
    rows, table, cons = [], [], list(survey_consistency)
    means = {}
    for scenario, period in ISSUE17.items():
        runs, every = [], []
        for seed in seeds:
            log = simulate(load_scenario(scenario), seed=seed)
            entry, out = run_entry(log, period)
            runs.append(entry)
            every.append(run_entry(log, None)[0])
            for est in ("fusion", smoothed_key(entry)):
                if est and consistency_of(entry, est):
                    cons.append((scenario, seed, est, consistency_of(entry, est)))
        est_names = [e for e in ("grid", "ekf", "fusion", smoothed_key(runs[0]), "dead_reckoning") if e]
        means[scenario] = {e: float(np.mean([r[e]["rmse_m"] for r in runs])) for e in est_names}
        means[scenario + " (every fix)"] = {e: float(np.mean([r[e]["rmse_m"] for r in every]))
                                            for e in est_names if e in every[0]}
        for label in (scenario, scenario + " (every fix)"):
            per = runs if label == scenario else every
            for e in means[label]:
                table.append((label, e, means[label][e], [r[e]["rmse_m"] for r in per]))
    print(f"\n# Issue 17 scenarios: seeds {seeds}, RMSE [m] against the truth (one fix per 20 s fed, "
          "or every fix)\n")
    print("| scenario | estimator | mean RMSE [m] | per seed |\n|---|---|---:|---|")
    for label, e, m, per in table:
        print(f"| {label} | {e} | {m:.3f} | {', '.join(f'{x:.2f}' for x in per)} |")

    c = means["compass_offset"]
    rows.append(("compass_offset, 1 fix / 20 s: fusion RMSE <= 3 m", c["fusion"], 3.0, c["fusion"] <= 3.0))
    h = means["harbour_gnss"]
    better = min(h["grid"], h["ekf"])
    rows.append(("harbour_gnss, 1 fix / 20 s: fusion >= 10 % below min(grid, EKF)", h["fusion"], 0.9 * better,
                 h["fusion"] <= 0.9 * better))
    sk = smoothed_key(h)
    rows.append(("harbour_gnss, 1 fix / 20 s: smoother <= 0.7 x fusion", h[sk] if sk else None, 0.7 * h["fusion"],
                 (h[sk] <= 0.7 * h["fusion"]) if sk else None))
    for scenario, m in survey_means.items():
        for e, before in BEFORE[scenario].items():
            now = m[e]["rmse"]
            rows.append((f"{scenario}: {e} RMSE <= 1.05 x before ({before if before is None else f'{before:.3f}'})",
                         now, None if before is None else 1.05 * before,
                         None if before is None else now <= 1.05 * before))
    sp = survey_means.get("survey_sparse", {})
    if sp:
        sk = "smoothed" if "smoothed" in sp else None
        rows.append(("survey_sparse: smoother <= 0.7 x fusion", sp[sk]["rmse"] if sk else None,
                     0.7 * sp["fusion"]["rmse"], (sp[sk]["rmse"] <= 0.7 * sp["fusion"]["rmse"]) if sk else None))
    if cons:
        for scenario, seed, est, figures in cons:
            for key, value in figures.items():
                kind = next(k for k in CONSISTENCY if k in key.lower())
                lo, hi = CONSISTENCY[kind]
                v = value / 100.0 if kind == "coverage" and value > 1.0 else value
                rows.append((f"{scenario} seed {seed}: {est} {key} in [{lo:g}, {hi:g}]", v, hi, lo <= v <= hi))
    else:
        rows.append(("consistency (NEES, 95 % coverage) of fusion and smoother", None, None, None))

    # The real log.
    if bag_path is not None and Path(bag_path).is_file():
        from gridnav.io import FrameConfig, Mounting, read_bag
        log = read_bag(bag_path, dvl_topic="/husky_velocity_controller/odom", imu_topic="/imu/data",
                       truth_topic="", fix_topics=["/fix"],
                       frames=FrameConfig(imu_mounting=Mounting.parse("1.570796327,0,-1.570796327")))
        entry, out = run_entry(log, 20.0)
        print(f"\n# Real log {Path(bag_path).name}: one fix per 20 s, RMSE [m] against the "
              f"{int(np.count_nonzero(~out.fix_used))} withheld fixes\n")
        print("| estimator | RMSE [m] | fixes accepted / rejected | gate recoveries |\n|---|---:|---|---:|")
        st = out.result.stats
        for e in [k for k in ("grid", "ekf", "fusion", smoothed_key(entry), "dead_reckoning") if k]:
            acc = (f"{st.get(e + '_fixes_accepted', '-')} / {st.get(e + '_fixes_rejected', '-')}"
                   if e in TAKE_FIXES else "-")
            print(f"| {e} | {entry[e]['rmse_m']:.3f} | {acc} | {st.get(e + '_recoveries', '-')} |")
        rows.append(("real log test1.bag, 1 fix / 20 s: fusion RMSE <= 4 m", entry["fusion"]["rmse_m"], 4.0,
                     entry["fusion"]["rmse_m"] <= 4.0))
        for est in ("fusion", smoothed_key(entry)):
            if est and consistency_of(entry, est):
                print(f"{est} consistency against the withheld fixes: {consistency_of(entry, est)}")
        _, every = run_entry(log, None)
        st = every.result.stats
        key = "fusion_realignments" if "fusion_realignments" in st else "fusion_recoveries"
        print(f"with every fix fed ({st.get('fixes_received')}): " + ", ".join(
            f"{e}: {st.get(e + '_fixes_rejected')} rejected, {st.get(e + '_recoveries')} recoveries"
            + (f", {st[e + '_realignments']} re-alignments" if e + "_realignments" in st else "")
            for e in TAKE_FIXES))
        rows.append((f"real log test1.bag, every fix: fusion re-alignments <= 3 ({key})", st.get(key), 3,
                     st.get(key) is not None and st[key] <= 3))
    else:
        rows.append((f"real log test1.bag (not found: {bag_path})", None, None, None))
    return rows


def fmt(x) -> str:
    return "-" if x is None else f"{x:.4f}"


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
    parser.add_argument("--only-issue17", action="store_true",
                        help="only issue 17's new scenarios and the real log (no survey runs)")
    parser.add_argument("--bag", default=str(SHARED_BAG), help="robot_localization's test1.bag")
    parser.add_argument("--wander", type=float, nargs=2, metavar=("STD_DEG", "TAU_S"), default=None,
                        help="also print the survey figures with this AHRS heading wander (imu.yaw_wander_std_deg, "
                             "imu.yaw_wander_tau_s; e.g. 15 120): no target, for information")
    args = parser.parse_args()
    seeds = [1, 2] if args.quick else args.seeds
    started = time.perf_counter()
    if args.only_issue17:
        return print_targets(issue17(seeds, args.bag, {}), started)
    results = {}
    for scenario in ("survey_usbl", "survey_sparse"):
        results[scenario] = []
        for seed in seeds:
            log = simulate(load_scenario(scenario), seed=seed)
            results[scenario].append(evaluate(log, start_config(log)))
    mean = {s: {e: {k: (float(np.nanmean([run[e][k] for run in runs])) if not np.all(np.isnan(
                    [run[e][k] for run in runs])) else float("nan")) for k in runs[0][e]}
                for e in list(ESTIMATORS) + ["fixes"] + (["smoothed"] if "smoothed" in runs[0] else [])}
            for s, runs in results.items()}
    survey_consistency = [(s, seed, est, figures) for s, runs in results.items()
                          for seed, run in zip(seeds, runs) for est, figures in run["consistency"].items()]
    if args.wander:
        wander = {"imu.yaw_wander_std_deg": args.wander[0], "imu.yaw_wander_tau_s": args.wander[1]}
        print(f"# Surveys with a heading wander ({args.wander[0]:g} deg, {args.wander[1]:g} s): RMSE [m], seeds {seeds}"
              "\n\n| scenario | " + " | ".join(ESTIMATORS) + " |\n|---|" + "---:|" * len(ESTIMATORS))
        for scenario in ("survey_usbl", "survey_sparse"):
            runs = []
            for seed in seeds:
                log = simulate(load_scenario(scenario, wander), seed=seed)
                runs.append(evaluate(log, start_config(log)))
            print(f"| {scenario} | " + " | ".join(f"{np.mean([r[e]['rmse'] for r in runs]):.3f}" for e in ESTIMATORS)
                  + " |")
        print()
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
    print("\nsurvey means for issue 17's BEFORE (RMSE [m]):",
          {s: {e: round(m[e]["rmse"], 3) for e in ESTIMATORS} for s, m in mean.items()})
    return print_targets(issue17(seeds, args.bag, mean, survey_consistency), started)


def print_targets(rows, started) -> int:
    print("\n# Issue 17 targets\n\n| target | measured | bound | result |\n|---|---:|---:|---|")
    for name, value, bound, ok in rows:
        result = "not in metrics.json" if ok is None and "consistency" in name else (
            "not built" if ok is None and "smoother" in name else (
                "no baseline" if ok is None and "before" in name else (
                    "not run" if ok is None else ("PASS" if ok else "FAIL"))))
        print(f"| {name} | {fmt(value)} | {fmt(bound)} | {result} |")
    print(f"\n({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
