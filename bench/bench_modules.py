"""Several grid modules: cost, unambiguous range, neural noise and error correction, the survey.

Every figure is measured in this run (30 x 30 sheets unless said):

1. Cost: M modules stepped together from one velocity (GridModules.update_many, C++, no GIL)
   against one module the same way in the same run; the issue's bound is M times.
2. Unambiguous range of the default modules (spacings 1 m x sqrt(2)^m, orientations 7 deg apart,
   decode tolerance 0.05 sheet units) for M = 1 ... 6, measured by searching every displacement
   at which all phases repeat, beside the expected figure for incommensurate lattices.
3. Neural noise: the bump's diffusion of one module (position variance growth per step, at
   rest, over seeds) for a few noise levels.
4. Error correction: noisy modules (noise_std 0.5 of the mean activity) along a random walk:
   one module's integrated error, the phase-decoded position of 5 modules without feedback, and
   with the place-cell feedback (decode, re-anchor every module when they disagree); then both
   with an absolute fix every 60 s (place cells from acoustics).
5. The one-hour survey (survey_usbl, dead reckoning only): the phase-decoded position of 5
   modules against the integrated position of one, both against truth.

Usage: python bench/bench_modules.py [--quick] [--figure docs/figures/modules_survey.png]
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

import gridnav
from gridnav import GridModules, PathIntegrator
from gridnav.pipeline import EstimatorConfig, run_log
from gridnav.sim import load_scenario, simulate


def best_of(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def cost(repeats: int, steps: int):
    velocities = np.tile([0.3, 0.1], (steps, 1))
    one = PathIntegrator(gridnav.GridCellNetwork())
    integrator = best_of(lambda: one.run(velocities, 0.1), repeats) / steps
    single = GridModules(spacings=[1.0])
    ref = best_of(lambda: single.update_many(velocities, 0.1), repeats) / steps
    print("## 1. Cost of M modules (30 x 30, one step each per update)\n")
    print("| modules | us per update (min) | ratio to one module | bound (M) |\n|---:|---:|---:|---:|")
    print(f"| 1 (PathIntegrator.run, for reference) | {1e6 * integrator:.2f} | {integrator / ref:.2f} | - |")
    print(f"| 1 | {1e6 * ref:.2f} | 1.00 | 1 |")
    for M in (2, 3, 5):
        g = GridModules(spacings=GridModules.default_spacings(M))
        t = best_of(lambda: g.update_many(velocities, 0.1), repeats) / steps
        print(f"| {M} | {1e6 * t:.2f} | {t / ref:.2f} | {M} |")
    g = GridModules()
    start = time.perf_counter()
    d = g.decode()
    cold = time.perf_counter() - start
    start = time.perf_counter()
    g.decode_near(d["position"])
    warm = time.perf_counter() - start
    print(f"\ndecode of 5 modules over a 500 m square: global search {1e3 * cold:.1f} ms ({d['candidates']} "
          f"candidates), from a good hint {1e6 * warm:.1f} us\n")


def capacity(limit: float):
    print("## 2. Unambiguous range against the number of modules (tolerance 0.05 sheet units)\n")
    print("| M | spacings [m] | measured [m] | expected [m] |\n|---:|---|---:|---:|")
    for M in range(1, 7):
        spacings = GridModules.default_spacings(M)
        measured = GridModules.unambiguous_range(spacings, search_limit=limit)
        expected = GridModules.theoretical_range(spacings)
        shown = f"> {limit:.0f}" if math.isinf(measured) else f"{measured:.1f}"
        print(f"| {M} | {', '.join(f'{s:.2f}' for s in spacings)} | {shown} | {expected:.3g} |")
    print()


def diffusion(seeds: int, steps: int):
    print("## 3. Neural noise: diffusion of one module at rest (20 x 20, alpha = 1)\n")
    print("| noise_std | rms drift after %d steps [m] | D [m^2 per step] |\n|---:|---:|---:|" % steps)
    out = {}
    for sigma in (0.1, 0.25, 0.5):
        ends = []
        for seed in range(seeds):
            g = GridModules(spacings=[1.0], nx=20, ny=20, noise_std=sigma, seed=seed)
            g.update_many(np.zeros((steps, 2)), 0.1)
            ends.append(g.module(0).position)
        var = float(np.mean(np.sum(np.array(ends) ** 2, axis=1)))
        out[sigma] = var / steps
        print(f"| {sigma} | {math.sqrt(var):.3f} | {var / steps:.2e} |")
    print()
    return out


def random_walk_log(steps: int, seed: int):
    """A noise-free random walk at 0.3 m/s: DVL at 10 Hz, heading at 50 Hz, truth."""
    from gridnav.data import DvlSamples, ImuSamples, SensorLog, Trajectory
    rng = np.random.default_rng(seed)
    t = np.arange(steps) * 0.1
    heading = np.cumsum(rng.normal(0, 0.05, steps))
    v_world = 0.3 * np.c_[np.cos(heading), np.sin(heading)]
    truth = np.vstack([np.zeros(2), np.cumsum(0.5 * (v_world[1:] + v_world[:-1]) * 0.1, axis=0)])
    t_imu = np.arange(0.0, t[-1] + 0.1, 0.02)
    imu = ImuSamples(t=t_imu, yaw=np.angle(np.exp(1j * np.interp(t_imu, t, heading))))
    dvl = DvlSamples(t=t, v_body=np.c_[np.full(steps, 0.3), np.zeros(steps), np.zeros(steps)],
                     valid=np.ones(steps, bool), cov=np.tile(np.eye(3) * 1e-6, (steps, 1, 1)))
    return SensorLog(dvl=dvl, imu=imu, truth=Trajectory(t=t, xy=truth), name="walk")


def with_fixes(log, period_s: float, std_m: float, seed: int):
    """The log with a fix of the truth every period_s (white noise std_m per axis)."""
    from gridnav.data import PositionFixes
    rng = np.random.default_rng(seed)
    t = np.arange(period_s, log.truth.t[-1], period_s)
    xy = np.c_[np.interp(t, log.truth.t, log.truth.xy[:, 0]), np.interp(t, log.truth.t, log.truth.xy[:, 1])]
    xy += rng.normal(0.0, std_m, xy.shape)
    cov = np.tile(np.diag([std_m ** 2, std_m ** 2, np.nan]), (len(t), 1, 1))
    log.fixes = PositionFixes(t=t, xyz=np.c_[xy, np.full(len(t), np.nan)], cov=cov, source=["fix"] * len(t))
    return log


def error_correction(steps: int, seeds: int):
    """The estimator's grid estimate under neural noise (noise_std 0.5), noise-free sensors."""
    print("## 4. Error correction under neural noise (noise_std 0.5 of the mean activity, 20 x 20 "
          "sheets, 10 Hz, a 0.3 m/s random walk, noise-free sensors, so every error is the network's)\n")
    cases = {"one module, integrated": (dict(modules=1), None),
             "5 modules, phase-decoded, no feedback": (dict(modules=5, module_feedback=False), None),
             "5 modules, phase-decoded, with feedback": (dict(modules=5, module_feedback=True), None),
             "one module, a 0.1 m fix every 60 s": (dict(modules=1), 60.0),
             "5 modules with feedback, a 0.1 m fix every 60 s": (dict(modules=5, module_feedback=True), 60.0)}
    checkpoints = np.unique(np.linspace(steps // 10, steps - 1, 10).astype(int))
    errors = {k: [] for k in cases}
    stats = {k: dict(failures=0, reanchors=0, residual=0.0, far=0, outputs=0) for k in cases}
    for seed in range(seeds):
        for name, (kw, period) in cases.items():
            log = random_walk_log(steps, seed)
            if period:
                log = with_fixes(log, period, 0.1, seed)
            r = run_log(log, EstimatorConfig(nx=20, ny=20, noise_std=0.5, seed=10 * seed, **kw), n_snapshots=0)
            ref = np.c_[np.interp(r.t, log.truth.t, log.truth.xy[:, 0]),
                        np.interp(r.t, log.truth.t, log.truth.xy[:, 1])]
            e = np.linalg.norm(r.grid_xy - ref, axis=1)
            errors[name].append(e[checkpoints])
            st = stats[name]
            st["far"] += int(np.sum(e > 0.5))
            st["outputs"] += len(e)
            st["failures"] += r.stats["phase_decode_failures"]
            st["reanchors"] += r.stats["module_reanchors"]
            st["residual"] = max(st["residual"], float(np.max(r.phase_residual)))
    t_min = (checkpoints + 1) * 0.1 / 60
    print("| grid estimate, rms error over %d seeds [m] | " % seeds + " | ".join(f"{t:.0f} min" for t in t_min) + " |")
    print("|---|" + "---:|" * len(t_min))
    for name, values in errors.items():
        rms = np.sqrt(np.mean(np.array(values) ** 2, axis=0))
        print(f"| {name} | " + " | ".join(f"{e:.3f}" for e in rms) + " |")
    print("\n| grid estimate | outputs > 0.5 m off (half the finest spacing) | decodes that failed | "
          "re-anchorings | largest phase residual (sheet units) |")
    print("|---|---:|---:|---:|---:|")
    for name, st in stats.items():
        print(f"| {name} | {st['far']} of {st['outputs']} | {st['failures']} | {st['reanchors']} | "
              f"{st['residual']:.3f} |")
    print("\n(A failed decode finds no position consistent with every phase; the estimate then carries on "
          "from the last decoded position with the velocity, and with feedback the modules are re-anchored there.)\n")


def survey(figure):
    print("## 5. The one-hour survey without fixes: phase-decoded (5 modules) against integrated (1)\n")
    log = simulate(load_scenario("survey_usbl"), seed=1)
    log.fixes = None
    x0 = (float(np.interp(log.dvl.t[0], log.truth.t, log.truth.xy[:, 0])),
          float(np.interp(log.dvl.t[0], log.truth.t, log.truth.xy[:, 1])))
    out = {}
    for M in (1, 5):
        start = time.perf_counter()
        r = run_log(log, EstimatorConfig(modules=M, initial_position=x0), n_snapshots=0)
        out[M] = (r, time.perf_counter() - start)
    ref = np.c_[np.interp(out[1][0].t, log.truth.t, log.truth.xy[:, 0]),
                np.interp(out[1][0].t, log.truth.t, log.truth.xy[:, 1])]
    print("| grid estimate | RMSE vs truth [m] | final [m] | max distance to the other [m] "
          "| largest phase residual | replay [s] |")
    print("|---|---:|---:|---:|---:|---:|")
    gap = np.max(np.linalg.norm(out[1][0].grid_xy - out[5][0].grid_xy, axis=1))
    for M, label in ((1, "1 module, integrated"), (5, "5 modules, phase-decoded")):
        r, seconds = out[M]
        e = np.linalg.norm(r.grid_xy - ref, axis=1)
        print(f"| {label} | {np.sqrt(np.mean(e ** 2)):.3f} | {e[-1]:.3f} | {gap:.4f} | "
              f"{np.max(r.phase_residual):.4f} | {seconds:.2f} |")
    five = out[5][0]
    print(f"\n5 modules: {five.stats['module_reanchors']} re-anchorings, {five.stats['phase_decode_failures']} "
          f"failed decodes over {len(five.t)} outputs\n")
    if figure:
        plot_survey(log, out[1][0], five, ref, figure)
        print(f"figure: {figure}\n")


def plot_survey(log, one, five, ref, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw=dict(width_ratios=[1, 1.3]))
    ax.plot(log.truth.xy[:, 0], log.truth.xy[:, 1], color="0.6", lw=2.5, label="truth")
    ax.plot(one.grid_xy[:, 0], one.grid_xy[:, 1], lw=1.2, label="1 module, integrated")
    ax.plot(five.grid_xy[:, 0], five.grid_xy[:, 1], "--", lw=1.2, label="5 modules, phase-decoded")
    ax.set(xlabel="x east [m]", ylabel="y north [m]", title="survey_usbl without fixes (1 h)", aspect="equal")
    ax.legend(loc="best", fontsize=8)
    minutes = (one.t - one.t[0]) / 60
    bx.plot(minutes, np.linalg.norm(one.grid_xy - ref, axis=1), label="1 module vs truth")
    bx.plot(minutes, np.linalg.norm(five.grid_xy - ref, axis=1), "--", label="5 modules vs truth")
    bx.plot(minutes, 100 * np.linalg.norm(five.grid_xy - one.grid_xy, axis=1), label="decoded - integrated (x100)")
    bx.set(xlabel="time [min]", ylabel="distance [m]", title="errors: the sensors' dead reckoning, both ways")
    bx.grid(alpha=0.3)
    ax2 = bx.twinx()
    ax2.plot(minutes, five.phase_residual, color="0.5", lw=0.5, alpha=0.6)
    ax2.set_ylabel("phase residual (sheet units, grey)")
    ax2.set_ylim(0, 0.1)
    bx.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and seeds, no survey")
    parser.add_argument("--figure", help="write the survey figure (PNG) here")
    args = parser.parse_args()
    started = time.perf_counter()
    cost(3 if args.quick else 7, 1000)
    capacity(1000.0 if args.quick else 5000.0)
    diffusion(4 if args.quick else 8, 2000 if args.quick else 4000)
    error_correction(6000 if args.quick else 18000, 2 if args.quick else 3)
    if not args.quick:
        survey(args.figure)
    print(f"({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
