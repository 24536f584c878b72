"""The fusion's start by alignment and wander tracking (issue 17), per seed, against the truth.

Usage: python bench/bench_align.py SCENARIO SEEDS [FIX_PERIOD_S [CONFIG_JSON]]
  e.g. python bench/bench_align.py compass_offset 1,2,3,4,5
       python bench/bench_align.py harbour_gnss 1,2,3,4,5 20
       python bench/bench_align.py survey_sparse 1 0 '{"align": false}'
Each seed is simulated and run as `gridnav simulate` runs it (gridnav.experiment.evaluate: the
estimators start at the truth; with FIX_PERIOD_S > 0 one fix per window is fed, the rest
withheld); prints each estimator's RMSE against the truth, the fusion's fix decisions and
re-alignments, and the means over the seeds.
"""
import json
import sys

import numpy as np

from gridnav.experiment import evaluate
from gridnav.pipeline import EstimatorConfig
from gridnav.sim import load_scenario, simulate


def main() -> int:
    scen, seeds = sys.argv[1], [int(s) for s in sys.argv[2].split(",")]
    period = float(sys.argv[3]) if len(sys.argv) > 3 and float(sys.argv[3]) > 0 else None
    over = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
    acc = {}
    for seed in seeds:
        run = evaluate(simulate(load_scenario(scen), seed=seed), EstimatorConfig(**over), fix_period=period,
                       n_snapshots=0)
        e, st = run.entry, run.result.stats
        row = {k: round(e[k]["rmse_m"], 3) for k in ("grid", "ekf", "fusion", "dead_reckoning") if k in e}
        for k, v in row.items():
            acc.setdefault(k, []).append(v)
        counts = {k: st.get(k) for k in ("fusion_fixes_accepted", "fusion_fixes_rejected", "fusion_recoveries",
                                         "grid_recoveries", "ekf_recoveries", "fusion_alignments")}
        print(seed, row, counts, flush=True)
    print("mean", {k: round(float(np.mean(v)), 3) for k, v in acc.items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
