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
    from gridnav.experiment import _stats_notes
    assert any(f"{int(far.sum())} fixes were invalid" in n for n in _stats_notes(run))


def test_a_huge_first_fix_covariance_does_not_abort_the_log():
    """A first fix with covariance 1.7e308 (before: the run failed on a non-finite EKF covariance)."""
    run = evaluate(_log([0.0, 10.0, 20.0], [0.0, 5.0, 10.0], std=[math.sqrt(1.7e308), 0.1, 0.1]), CONFIG)
    assert run.fix_table()["grid"][0] == "invalid"
    assert _ends(run)["grid"][0] == pytest.approx(SPEED * 99.9, abs=0.3)


# --- readers: fixes on another clock, implausible datums ---------------------------------------

def _csv_run(tmp_path, fixes):
    (tmp_path / "r1_dvl.csv").write_text("time,vx,vy,vz\n" + "\n".join(
        f"{10 + 0.1 * i:.1f},0.5,0.0,0.0" for i in range(40)) + "\n")
    (tmp_path / "r1_ahrs.csv").write_text("time,yaw\n" + "\n".join(
        f"{9.95 + 0.05 * i:.2f},0.0" for i in range(90)) + "\n")
    (tmp_path / "r1_fixes.csv").write_text(fixes)
    return tmp_path / "r1_dvl.csv"


def test_fixes_on_another_clock_are_warned_about_and_none_is_applied(tmp_path):
    """Fixes 1.7e9 s before the DVL (Unix time against time since boot): a reader warning (before:
    all applied at the first DVL sample), and no estimator takes them."""
    from gridnav.io import load_log
    log = load_log(_csv_run(tmp_path, "time,x,y\n" + "".join(f"{1.7e9 + t:.1f},{t},0\n" for t in range(4))))
    assert log.report["fixes_outside_dvl_span"] == 4
    assert any("none of the 4 position fixes lies inside the DVL's time span" in w and "another clock" in w
               for w in log.report["warnings"])
    run = evaluate(log, CONFIG)
    assert run.fix_table()["status"] == ["outside_log"] * 4
    assert run.config.initial_position == (0.0, 0.0)


def test_a_fix_inside_the_span_is_no_clock_warning(tmp_path):
    from gridnav.io import load_log
    log = load_log(_csv_run(tmp_path, "time,x,y\n10.5,1.0,2.0\n30.0,9.0,2.0\n"))
    assert log.report["fixes_outside_dvl_span"] == 1
    assert not any("another clock" in w for w in log.report["warnings"])
    assert any("1 of 2 position fixes are stamped outside" in n for n in log.report["notes"])


def _gps_bag(tmp_path, lat, lon):
    from test_fixes_io import T0, base_entries, navsat, write_raw_bag
    entries = base_entries() + [("/gps/fix", navsat(T0 + t, lat, lon + 1e-5 * t), None) for t in (1.0, 2.0, 3.0)]
    return write_raw_bag(tmp_path / "gps.bag", entries)


@pytest.mark.parametrize("datum, expected", [
    ((47.6062, -122.349, 1e5), "--datum altitude 100000 m is outside [-11000, 9000] m"),
    ((40.0, -122.349, 0.0), "km from --datum 40,-122.349 (median): more than 100 km"),
])
def test_an_implausible_datum_is_a_reader_warning(tmp_path, datum, expected):
    """A --datum far from the NavSatFix fixes (thousands of km) or with an absurd altitude: a
    warning (--strict: exit 3); before, none."""
    from gridnav.io import read_bag
    log = read_bag(_gps_bag(tmp_path, 47.6062, -122.349), fix_topics=["/gps/fix"], fix_std=3.0, datum=datum)
    assert any(expected in w for w in log.report["warnings"]), log.report["warnings"]
    near = read_bag(tmp_path / "gps.bag", fix_topics=["/gps/fix"], fix_std=3.0, datum=(47.6062, -122.349, 10.0))
    assert not any("datum" in w for w in near.report["warnings"])


def test_a_datum_altitude_beyond_the_earth_is_refused():
    from gridnav.io.bag import check_datum
    with pytest.raises(ValueError, match=r"datum altitude must lie in \[-2e\+07, 2e\+07\] m"):
        check_datum((47.6, -122.3, 1e300))
