"""Sweeps on Dask and the columnar log cache, against issue 18's targets (not a timed test).

  * reading: a cold read of a simulated survey bag (survey_usbl: DVL, IMU, USBL and GPS fixes,
    depth, truth) through replay's reader, per message; the same log from the cache (a hit), per
    message, and the ratio (target: cached >= 20 x faster than cold; cold <= 10 us per message);
  * per-task overhead: a sweep task on a cached log (one worker) against the direct
    ``evaluate`` of the same cached log in this process (target <= 10 %);
  * scaling: a 40-task sweep (4 logs x 10 parameter sets, log cache warm) with 1 and with 2
    workers (target: 2 workers >= 1.7 x as fast on a 2-core box);
  * what a 1,000-log campaign of such logs would cost in worker-hours, from these figures.

Usage: python bench/bench_sweep.py [--duration 3600] [--task-duration 600] [--repeat 3]
(--duration: seconds of the survey bag read; --task-duration: of the logs of the 40-task sweep).
Print the machine's load with the figures: on a shared machine they are upper bounds.
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from gridnav import sweep
from gridnav.cli import _csv_mapping, _fix_options, _frames, read_log, reader_namespace
from gridnav.experiment import BAG_START_S, evaluate
from gridnav.io import write_bag
from gridnav.logcache import LogCache
from gridnav.pipeline import EstimatorConfig
from gridnav.sim import load_scenario, simulate


def best_of(repeat, fn):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=3600.0, help="survey bag length, s (default 3600)")
    ap.add_argument("--task-duration", type=float, default=600.0, help="length of the sweep's logs, s")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    try:
        print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at start")
        log = simulate(load_scenario("survey_usbl", {"duration_s": a.duration}), seed=1)
        bag = write_bag(log.shifted(BAG_START_S), work / "survey.bag")
        args = reader_namespace({"fix_topic": ["/usbl/pose", "/gps/fix"], "depth_topic": "/pressure"})
        config = EstimatorConfig()
        frames, mapping, fix_options = _frames(args), _csv_mapping(args), _fix_options(args)
        cold_s, (cold, _) = best_of(a.repeat, lambda: read_log(args, bag, config, frames, mapping, fix_options))
        messages = sum(int(v) for v in cold.report.get("messages", {}).values()) if isinstance(
            cold.report.get("messages"), dict) else 0
        if not messages:
            messages = len(cold.dvl) + len(cold.imu) + len(cold.fixes or ()) + len(cold.depth or ()) + len(
                cold.truth or ())
        cache = LogCache(work / "cache")
        build_s, (_, outcome) = best_of(1, lambda: read_log(args, bag, config, frames, mapping, fix_options, cache))
        hit_s, (cached, outcome) = best_of(a.repeat, lambda: read_log(args, bag, config, frames, mapping,
                                                                      fix_options, cache))
        assert outcome == "hit"
        print(f"\nreading {bag.stat().st_size / 1e6:.1f} MB, {messages} messages ({a.duration:g} s survey_usbl):")
        print(f"  cold read      {cold_s:8.3f} s  {cold_s / messages * 1e6:7.2f} us/message  (target <= 10)")
        print(f"  cache build    {build_s:8.3f} s  (a cold read + writing the Parquet tables)")
        print(f"  cached read    {hit_s:8.3f} s  {hit_s / messages * 1e6:7.2f} us/message  "
              f"{cold_s / hit_s:6.1f} x faster than cold  (target >= 20 x)")
        est_s, _ = best_of(a.repeat, lambda: evaluate(cached, config))
        print(f"  estimators     {est_s:8.3f} s  on the same log (evaluate: grid cells, EKF, fusion, DR)")

        # per-task overhead: the same cached log as sweep tasks on one worker
        client, cluster = sweep.start_client(workers=1, dashboard=False)
        try:
            n = 6
            specs = [sweep.LogSpec(name="survey", path=str(bag), reader={"fix_topic": ["/usbl/pose", "/gps/fix"],
                                                                          "depth_topic": "/pressure"})]
            grid = {"seed": list(range(n))}  # the network seed: same work, distinct tasks
            out = work / "overhead"
            sweep.run(specs, {"seed": [99]}, client, output=out, cache=work / "cache", report=False)  # warm worker
            t = time.perf_counter()
            frame = sweep.run(specs, grid, client, output=out, cache=work / "cache", report=False)
            per_task = (time.perf_counter() - t) / n
            direct_s, _ = best_of(a.repeat, lambda: evaluate(read_log(args, bag, config, frames, mapping, fix_options,
                                                                      cache)[0], config))
            print(f"\nper task on the cached log ({n} tasks, 1 worker): {per_task:.3f} s; direct cached read + "
                  f"evaluate here {direct_s:.3f} s: overhead {100 * (per_task / direct_s - 1):+.1f} % (target <= 10 %)"
                  f"; in-worker wall {frame['wall_s'].mean():.3f} s")
        finally:
            client.close()
            cluster.close()

        # scaling: 40 tasks on 1 and 2 workers, cache warm
        logs = [{"scenario": "lawnmower", "seed": s, "overrides": {"duration_s": a.task_duration}} for s in range(4)]
        grid = {"alpha": [0.5 + 0.1 * i for i in range(10)]}
        times = {}
        for workers in (1, 2):
            client, cluster = sweep.start_client(workers=workers, dashboard=False)
            try:
                client.run(lambda: __import__("gridnav.sweep"))
                out = work / f"scale{workers}"
                sweep.run(logs, {"alpha": [9.0]}, client, output=out, cache=work / "cache", report=False)  # warm
                t = time.perf_counter()
                sweep.run(logs, grid, client, output=out, cache=work / "cache", report=False)
                times[workers] = time.perf_counter() - t
            finally:
                client.close()
                cluster.close()
        print(f"\n40-task sweep (4 lawnmower logs of {a.task_duration:g} s x 10 alphas): 1 worker {times[1]:.2f} s, "
              f"2 workers {times[2]:.2f} s: {times[1] / times[2]:.2f} x (target >= 1.7 x on 2 cores)")

        # campaign
        hours = a.duration / 3600.0
        per_log_first = (build_s + per_task) / hours   # s of work per hour of log, first parameter set
        per_log_more = per_task / hours                 # each further parameter set (cache hit)
        print(f"\n1,000-log campaign of 1 h logs like this one: reading and caching + the first parameter set "
              f"{1000 * per_log_first / 3600:.1f} worker-hours; each further parameter set "
              f"{1000 * per_log_more / 3600:.1f} worker-hours (cold reading alone {1000 * cold_s / hours / 3600:.1f}).")
        print(f"load average {os.getloadavg()[0]:.1f} at the end")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
