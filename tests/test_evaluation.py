"""Evaluation options (issue 19): per-source --fix-period, --holdout-topic, --holdout-every; the
error distribution (median, p95, within 1/2/5 m), reference outliers left out of max, and the
innovation statistics per source."""
import csv
import json

import numpy as np
import pytest

from gridnav import cli
from gridnav import fixes as gf
from gridnav import metrics as gm
from gridnav.data import PositionFixes
from gridnav.experiment import evaluate
from gridnav.io import write_bag



def fixes_at(t, source):
    k = len(t)
    return PositionFixes(t=np.asarray(t, float), xyz=np.c_[np.arange(k), np.zeros(k), np.full(k, np.nan)],
                         cov=np.broadcast_to(np.eye(3), (k, 3, 3)), source=list(source))


# --- which fixes are fed --------------------------------------------------------------------------

def test_fix_period_thins_each_source_so_the_gps_is_used():
    # USBL and GPS both at 1 Hz, the USBL first in every second: over all sources the GPS was
    # never fed ("0 used"); each source on its own windows, both are.
    t = np.repeat(np.arange(200.0), 2) + np.tile([0.0, 0.1], 200)
    f = fixes_at(t, ["usbl", "gps"] * 200)
    used = gf.thin_fixes(f, 60.0)
    src = np.array(f.source)
    assert used[src == "usbl"].sum() == 4 and used[src == "gps"].sum() == 4
    # per source: 20 s for the USBL, 100 s for the others
    used = gf.thin_fixes(f, gf.check_fix_period(["usbl=20", "100"]))
    assert used[src == "usbl"].sum() == 10 and used[src == "gps"].sum() == 2
    # a source without a period (and no plain number) is fed in full
    used = gf.thin_fixes(f, {"usbl": 50.0})
    assert used[src == "usbl"].sum() == 4 and used[src == "gps"].all()


def test_holdout_topic_and_every():
    t = np.arange(20.0)
    f = fixes_at(t, ["usbl", "gps"] * 10)
    src = np.array(f.source)
    used = gf.thin_fixes(f, gf.FixSelection.build(holdout_topics=["gps"]))
    np.testing.assert_array_equal(used, src == "usbl")
    used = gf.thin_fixes(f, gf.FixSelection.build(holdout_every=3))
    # every third fix of each source is withheld: usbl fixes 0..9 -> 2, 5, 8 withheld
    np.testing.assert_array_equal(np.flatnonzero(~used[src == "usbl"]), [2, 5, 8])
    np.testing.assert_array_equal(np.flatnonzero(~used[src == "gps"]), [2, 5, 8])


@pytest.mark.parametrize("kwargs, needle", [
    ({"holdout_every": 1}, "--holdout-every must be an integer >= 2"),
    ({"holdout_every": 2.5}, "--holdout-every must be an integer >= 2"),
    ({"fix_period": ["=10"]}, "--fix-period SOURCE=S needs a source"),
    ({"fix_period": ["usbl=0"]}, "--fix-period"),
    ({"fix_period": ["10", "20"]}, "--fix-period given twice"),
    ({"holdout_topics": [""]}, "--holdout-topic must name a fix source"),
    ({"fix_period": ["usbl=10"], "holdout_topics": ["usbl"]}, "has no effect"),
])
def test_selection_options_are_checked(kwargs, needle):
    with pytest.raises(ValueError, match=needle):
        gf.FixSelection.build(**kwargs)


def test_a_named_source_must_be_in_the_log(no_truth):
    with pytest.raises(ValueError, match="--holdout-topic /gps: no fix of the log comes from '/gps'; its fix "
                                         "sources: usbl, gps|--holdout-topic /gps: no fix of the log comes from "
                                         "'/gps'; its fix sources: gps, usbl"):
        evaluate(no_truth, fix_period=gf.FixSelection.build(holdout_topics=["/gps"]), n_snapshots=0)


def test_holdout_every_and_per_source_period_reach_the_estimators(no_truth):
    run = evaluate(no_truth, fix_period=gf.FixSelection.build(["usbl=30"], holdout_every=4), n_snapshots=0)
    src = np.array(no_truth.fixes.source)
    used = run.fix_used
    n_usbl = int((src == "usbl").sum())
    assert 0 < used[src == "usbl"].sum() <= n_usbl // 30 + 1
    n_gps = int((src == "gps").sum())
    assert used[src == "gps"].sum() == n_gps - n_gps // 4
    assert run.reference == "withheld fixes"
    assert len(run.result.fixes["t"]) == used.sum()


# --- metrics ------------------------------------------------------------------------------------

def test_error_distribution_hand_worked():
    d = gm.error_distribution([0.5, 1.5, 2.5, 10.0])
    assert d["median_error_m"] == pytest.approx(2.0)
    assert d["p95_error_m"] == pytest.approx(2.5 + 0.85 * 7.5)  # rank 0.95 * 3 = 2.85
    assert (d["within_1m_pct"], d["within_2m_pct"], d["within_5m_pct"]) == (25.0, 50.0, 75.0)
    with pytest.raises(ValueError, match="err"):
        gm.error_distribution([])


def test_reference_outliers_far_from_estimates_and_neighbours():
    t_est = np.linspace(0.0, 100.0, 101)
    est = np.c_[t_est, np.zeros_like(t_est)]  # 1 m/s east
    t_ref = np.arange(5.0, 100.0, 10.0)
    ref = np.c_[t_ref, np.zeros_like(t_ref)]
    ref[4] += [0.0, 50.0]  # a 50 m multipath jump
    std = np.ones(t_ref.size)
    flagged = gm.flag_reference_outliers(t_ref, ref, std, {"grid": est}, t_est, est)
    np.testing.assert_array_equal(np.flatnonzero(flagged), [4])
    # a constant offset of every point (a datum error) is not an outlier: neighbours agree
    shifted = np.c_[t_ref, np.full_like(t_ref, 30.0)]
    assert not gm.flag_reference_outliers(t_ref, shifted, std, {"grid": est}, t_est, est).any()
    # left out of max (and only of max), counted in the entry
    run = gm.RunSummary("s", t_est, est, est, est, ref_t=t_ref, ref_xy=ref, ref_points=True, ref_outliers=flagged)
    entry = gm.summarize_run(run)
    assert entry["reference_outliers"] == 1
    assert entry["grid"]["max_error_m"] == pytest.approx(0.0, abs=1e-9)
    assert entry["grid"]["rmse_m"] == pytest.approx(50.0 / np.sqrt(t_ref.size))


def test_innovation_statistics_with_every_fix_fed(no_truth):
    run = evaluate(no_truth, n_snapshots=0)
    assert run.reference == ""  # every fix fed: no reference, but the innovations per source
    assert set(run.innovation) == {"usbl", "gps"}
    table = run.fix_table()
    src = np.array(table["source"])
    for source, per in run.innovation.items():
        d = np.asarray(table["grid_mahalanobis"], float)[src == source]
        d = d[np.isfinite(d)]
        assert per["grid"]["fixes"] == d.size > 0
        assert per["grid"]["median_mahalanobis"] == pytest.approx(float(np.median(d)))
        assert per["grid"]["inside_gate_pct"] == pytest.approx(100.0 * np.mean(d <= 3.717))


# --- the command line -----------------------------------------------------------------------------

def test_replay_holdout_topic_evaluates_against_that_source(survey, tmp_path):
    bag = write_bag(survey.shifted(1000.0), tmp_path / "short.bag")
    d = survey.report["datum"]
    out = tmp_path / "replay"
    assert cli.main(["replay", str(bag), "-o", str(out), "--truth-topic", "", "--fix-topic", "/usbl/pose",
                     "--fix-topic", "/gps/fix", "--depth-topic", "/pressure", "--holdout-topic", "/usbl/pose",
                     "--datum", f"{d['lat_deg']},{d['lon_deg']}", "-q"]) == 0
    rows = list(csv.DictReader(open(out / "fixes.csv")))
    assert {r["status"] for r in rows if r["source"] == "/usbl/pose"} == {"withheld"}
    assert {r["status"] for r in rows if r["source"] == "/gps/fix"} == {"used"}
    entry = json.loads((out / "metrics.json").read_text())["short"]
    assert set(entry["grid"]) == set(gm.METRIC_KEYS) and "reference_outliers" in entry
    report = (out / "report.md").read_text()
    assert "### Error distribution" in report and "fixes fed: --holdout-topic /usbl/pose" in report
    assert "innovations of the fixes from /gps/fix" in report
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["innovation"]) == {"/gps/fix"}


def test_sweep_reader_options_carry_the_selection():
    # a sweep file's reader table ({fix_period = "/usbl/pose=30", holdout_topic = "/gps/fix"}) is read
    # as replay's command line would be
    args = cli.reader_namespace({"fix_period": "/usbl/pose=30", "holdout_topic": "/gps/fix", "holdout_every": 3})
    selection = cli._fix_options(args)["fix_period"]
    assert selection == gf.FixSelection(None, (("/usbl/pose", 30.0),), ("/gps/fix",), 3)
    assert cli.reader_namespace({"fix_period": 10}).fix_period == [10]
    assert cli._fix_options(cli.reader_namespace({"fix_period": 10}))["fix_period"].period == 10.0
