"""The start without a truth is anchored at the first fix's own stamp; fixes outside the log's
span, implausible fixes and exact-looking fixes are handled (issue 15, items 2 and 9)."""
import math

import numpy as np
import pytest

from gridnav.data import DvlSamples, ImuSamples, PositionFixes, SensorLog
from gridnav.experiment import evaluate
from gridnav.pipeline import EstimatorConfig

SPEED = 0.5  # m/s along +x (east), heading 0
CONFIG = EstimatorConfig(nx=16, ny=16)


def _log(fix_t, fix_x, std=0.05, duration=100.0, fix_y=None):
    """A straight run east at SPEED from x = 0: DVL at 10 Hz from t = 0, heading 0 at 20 Hz, fixes
    at fix_t with x = fix_x (y = fix_y or 0) and a horizontal std."""
    t = np.arange(0.0, duration, 0.1)
    n = len(t)
    t_imu = np.arange(0.0, duration + 0.5, 0.05)
    m = len(t_imu)
    k = len(fix_t)
    xyz = np.c_[np.asarray(fix_x, float), np.zeros(k) if fix_y is None else np.asarray(fix_y, float),
                np.full(k, np.nan)]
    cov = np.zeros((k, 3, 3))
    cov[:, 0, 0] = cov[:, 1, 1] = np.asarray(std, float) ** 2
    cov[:, 2, 2] = np.nan
    return SensorLog(dvl=DvlSamples(t=t, v_body=np.tile([SPEED, 0.0, 0.0], (n, 1)), valid=np.ones(n, bool),
                                    cov=np.tile(np.eye(3) * 0.02 ** 2, (n, 1, 1))),
                     imu=ImuSamples(t=t_imu, yaw=np.zeros(m), yaw_rate=np.zeros(m), yaw_var=np.full(m, 1e-4),
                                    yaw_rate_var=np.full(m, 1e-4), roll=np.full(m, np.nan),
                                    pitch=np.full(m, np.nan)),
                     fixes=PositionFixes(t=np.asarray(fix_t, float), xyz=xyz, cov=cov, source=["gps"] * k),
                     name="straight")


def _ends(run):
    r = run.result
    return {"grid": r.grid_xy[-1], "ekf": r.ekf_xy[-1], "dr": r.dr_xy[-1], "fusion": r.fusion_xy[-1]}


def test_a_lone_fix_at_the_end_anchors_the_start_at_its_own_stamp():
    """One exact fix x = 49.5 m at t = 99 s: every estimator ends at 49.95 m (before: 99.45 m,
    the fix placed at the first DVL time) and the fix is accepted, not rejected."""
    run = evaluate(_log([99.0], [49.5], std=0.01), CONFIG)
    for name, xy in _ends(run).items():
        assert xy[0] == pytest.approx(49.95, abs=0.05), name
        assert abs(xy[1]) < 0.05, name
    table = run.fix_table()
    assert table["status"] == ["used"]
    for name in ("grid", "ekf", "fusion"):
        assert table[name] == ["accepted"], name
    assert run.config.initial_position[0] == pytest.approx(0.0, abs=0.05)


def test_fixes_starting_late_do_not_offset_the_track():
    """Fixes from 50 s on (three of them): the track is right from the start (before: 25 m off)."""
    fix_t = [50.0, 60.0, 70.0]
    run = evaluate(_log(fix_t, [SPEED * t for t in fix_t]), CONFIG)
    r = run.result
    truth = SPEED * r.t
    for name, xy in (("grid", r.grid_xy), ("dr", r.dr_xy), ("ekf", r.ekf_xy), ("fusion", r.fusion_xy)):
        assert np.max(np.abs(xy[:, 0] - truth)) < 0.3, name
    assert all(d in ("accepted", "recovered") for name in ("grid", "ekf", "fusion") for d in run.fix_table()[name])


def test_a_fix_far_after_the_log_is_counted_and_not_applied():
    """A CSV fix 10^6 s after the log: not fed (outside_log in fixes.csv, counted in the notes),
    and the track is not shifted by it (before: the whole track started at it)."""
    from gridnav.experiment import _stats_notes
    run = evaluate(_log([10.0, 1e6], [5.0, 1234.0]), CONFIG)
    assert run.fix_table()["status"] == ["used", "outside_log"]
    assert run.fix_table()["grid"] == ["accepted", ""]
    assert _ends(run)["grid"][0] == pytest.approx(SPEED * 99.9, abs=0.3)
    assert len(run.result.fixes["t"]) == 1
    assert any("1 stamped outside the log's DVL span" in n for n in _stats_notes(run))


def test_an_exact_looking_fix_is_floored_at_a_millimetre():
    """A fix with std 1e-15 m counts as 1 mm (MIN_FIX_STD_M, the core's kMinFixStdM): the start's
    std, and the grid estimate's covariance right after the fix, are (1 mm)^2 instead of
    collapsing to 1e-30 m^2 (which leaves no room for any later fix's disagreement)."""
    from gridnav.fixes import MIN_FIX_STD_M
    from gridnav.pipeline import StreamingEstimator
    run = evaluate(_log([0.0, 30.0], [0.0, 15.0], std=[1e-15, 1e-15]), CONFIG)
    assert run.config.initial_position_std == pytest.approx(MIN_FIX_STD_M)
    est = StreamingEstimator(CONFIG)
    for k in range(31):
        est.add_imu(0.1 * k, yaw=0.0)
        est.add_dvl(0.1 * k, [SPEED, 0.0, 0.0], True)
    est.add_fix(3.0, [1.5, 0.0], np.eye(2) * 1e-30)
    est.flush()
    smallest = np.linalg.eigvalsh(est.position_covariance())[0]
    assert smallest == pytest.approx(MIN_FIX_STD_M ** 2, rel=0.5)
    assert est.stats["grid_fixes_accepted"] == 1


def test_implausible_fix_positions_are_invalid_not_recovered_to():
    """Fixes at 1e200 m: refused as invalid (beyond 2e7 m), never taken by a recovery (before:
    taken after five rejections, every estimator ended at 1e200)."""
    fix_t = np.arange(0.0, 100.0, 2.0)
    x = np.where(fix_t >= 20.0, 1e200, SPEED * fix_t)
    run = evaluate(_log(fix_t, x), CONFIG)
    for name, xy in _ends(run).items():
        assert xy[0] == pytest.approx(SPEED * 99.9, abs=0.3), name
    table = run.fix_table()
    far = np.asarray(table["x"]) > 1e7
    assert set(np.asarray(table["grid"], dtype=object)[far]) == {"invalid"}
    assert run.result.stats["fixes_invalid"] == int(far.sum())


def test_a_huge_first_fix_covariance_does_not_abort_the_log():
    """A first fix with covariance 1.7e308 (before: the run failed on a non-finite EKF covariance)."""
    run = evaluate(_log([0.0, 10.0, 20.0], [0.0, 5.0, 10.0], std=[math.sqrt(1.7e308), 0.1, 0.1]), CONFIG)
    assert run.fix_table()["grid"][0] == "invalid"
    assert _ends(run)["grid"][0] == pytest.approx(SPEED * 99.9, abs=0.3)
