"""The fusion without a heading prior (issue 17): it aligns its dead-reckoned track to the fixes
whatever the compass's offset, follows the offset's wander, and counts its start.

The alignment over the whole circle (0, 90, 179, -135 deg), the re-alignment after a rotation
jump, the wander's std against the truth and the Procrustes solver itself are tested in C++
(cpp/tests/test_fixes.cpp: Procrustes.*, FixGate.*, Fusion.*)."""
import dataclasses
import math

import numpy as np

from gridnav import fixes as gf
from gridnav.pipeline import EstimatorConfig, run_log
from gridnav.sim import load_scenario, simulate


def _run(fix_period=None, **config):
    """compass_offset (an AHRS 110 deg off plus wander, 1 Hz GNSS), 4 minutes, from the truth."""
    log = simulate(load_scenario("compass_offset", {"duration_s": 240.0}), seed=2)
    if fix_period:
        log = dataclasses.replace(log, fixes=gf.subset_fixes(log.fixes, gf.thin_fixes(log.fixes, fix_period)))
    x0 = (float(np.interp(log.dvl.t[0], log.truth.t, log.truth.xy[:, 0])),
          float(np.interp(log.dvl.t[0], log.truth.t, log.truth.xy[:, 1])))
    r = run_log(log, EstimatorConfig(initial_position=x0, **config), n_snapshots=0)
    ref = np.c_[np.interp(r.t, log.truth.t, log.truth.xy[:, 0]), np.interp(r.t, log.truth.t, log.truth.xy[:, 1])]
    late = r.t > r.t[0] + 60.0
    return r, float(np.sqrt(np.mean(np.sum((r.fusion_xy - ref)[late] ** 2, axis=1)))), late


def test_compass_110_deg_off_with_wander_the_fusion_aligns_and_follows_it():
    r, rmse, late = _run()
    assert r.stats["fusion_alignments"] == 1
    assert rmse < 1.2, rmse
    assert r.stats["fusion_fixes_rejected"] + r.stats["fusion_recoveries"] <= 2, r.stats
    assert math.degrees(math.sqrt(r.heading_offset_var[late].min())) > 0.3  # not frozen
    # The random walk held at its floor: the std freezes, the wander shows in rejected fixes.
    frozen, rmse_frozen, _ = _run(heading_offset_random_walk_max=math.radians(0.1))
    assert frozen.stats["fusion_fixes_rejected"] + frozen.stats["fusion_recoveries"] >= 5, frozen.stats
    assert rmse_frozen > rmse
    # One fix per 20 s: the prior start (align off) cannot take a 110 deg offset within its
    # 30 deg prior, the alignment can.
    sparse, rmse_sparse, _ = _run(fix_period=20.0)
    prior, rmse_prior, _ = _run(fix_period=20.0, align=False)
    assert sparse.stats["fusion_alignments"] == 1 and prior.stats["fusion_alignments"] == 0
    assert rmse_prior > 2.0 * rmse_sparse, (rmse_prior, rmse_sparse)
