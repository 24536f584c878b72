"""Runs with absolute fixes (issue 9, items 3-5): --fix-period withholding and the metrics against
withheld fixes, the start at the first fix, fixes.csv, the new trajectory.csv columns, the fusion
in metrics.json and its plot, and the new command-line options with their errors."""
import csv
import dataclasses
import json
import math

import numpy as np
import pytest

from gridnav import cli
from gridnav import fixes as gf
from gridnav import metrics as gm
from gridnav import plots
from gridnav.data import PositionFixes
from gridnav.experiment import evaluate, write_fixes_csv, write_trajectory_csv
from gridnav.io import write_bag
from gridnav.pipeline import EstimatorConfig
from gridnav.sim import load_scenario, simulate


def fixes_at(t, source=None):
    k = len(t)
    return PositionFixes(t=np.asarray(t, float), xyz=np.c_[np.arange(k), np.zeros(k), np.full(k, np.nan)],
                         cov=np.broadcast_to(np.eye(3), (k, 3, 3)), source=source)


# --- --fix-period ------------------------------------------------------------------------------

def test_thin_fixes_keeps_the_first_fix_of_each_window_of_each_source():
    f = fixes_at([0.0, 0.5, 1.0, 3.2, 3.3, 9.9, 10.0], source=["usbl", "gps"] * 3 + ["usbl"])
    # usbl at 0, 1, 3.3, 10 (windows 0, 0, 1, 3); gps at 0.5, 3.2, 9.9 (its own windows from 0.5: 0, 0, 3)
    np.testing.assert_array_equal(gf.thin_fixes(f, 3.0), [1, 1, 0, 0, 1, 1, 1])
    np.testing.assert_array_equal(gf.thin_fixes(f, None), np.ones(7, bool))
    np.testing.assert_array_equal(gf.thin_fixes(f, 0.1), np.ones(7, bool))
    shifted = fixes_at([100.0, 102.9, 103.0])
    np.testing.assert_array_equal(gf.thin_fixes(shifted, 3.0), [1, 0, 1])  # windows start at the first fix
    for bad in (0.0, -1.0, float("nan"), "x"):
        with pytest.raises(ValueError, match="--fix-period"):
            gf.thin_fixes(f, bad)


def test_withheld_fixes_are_the_reference_without_truth(no_truth):
    run = evaluate(no_truth, fix_period=20.0, n_snapshots=0)
    used, f = run.fix_used, no_truth.fixes
    assert run.reference == "withheld fixes"
    assert 5 < used.sum() < 20 and (~used).sum() > 100
    # Only the used fixes reached the estimators.
    assert len(run.result.fixes["t"]) == used.sum()
    np.testing.assert_array_equal(run.result.fixes["t"], f.t[used])
    # The metrics: the estimates at the withheld fixes' times, against them.
    r = run.result
    w = ~used & (f.t >= r.t[0]) & (f.t <= r.t[-1])
    # flagged reference outliers (over the withheld fixes) are left out of max_error_m only
    outlier = np.zeros(len(f), bool)
    outlier[np.flatnonzero(~used)] = run.summary.ref_outliers
    assert run.entry["reference_outliers"] == int(outlier[w].sum()) >= 1  # this survey has some
    for key, xy in (("grid", r.grid_xy), ("ekf", r.ekf_xy), ("fusion", r.fusion_xy), ("dead_reckoning", r.dr_xy)):
        at = np.c_[np.interp(f.t[w], r.t, xy[:, 0]), np.interp(f.t[w], r.t, xy[:, 1])]
        err = np.hypot(*(at - f.xyz[w, :2]).T)
        m = run.entry[key]
        assert m["rmse_m"] == pytest.approx(float(np.sqrt(np.mean(err ** 2))), rel=1e-12)
        assert m["max_error_m"] == pytest.approx(float(err[~outlier[w]].max()), rel=1e-12)
        assert m["max_error_m"] < float(err.max())
        assert m["median_error_m"] == pytest.approx(float(np.median(err)), rel=1e-12)
        assert m["within_5m_pct"] == pytest.approx(100.0 * np.mean(err <= 5.0), rel=1e-12)
        assert m["final_error_m"] == pytest.approx(float(err[-1]), rel=1e-12)
        assert m["distance_m"] == pytest.approx(gm.path_length(r.dr_xy))  # not the noisy fixes' path
    assert set(run.entry) == {"grid", "ekf", "fusion", "dead_reckoning", "grid_vs_dead_reckoning_pct",
                              "reference_outliers", "consistency"}
    # The estimators start at the first fed fix, with its std.
    cfg = r.config
    assert tuple(cfg.initial_position) == pytest.approx(tuple(f.xyz[0, :2]))
    assert cfg.initial_position_std == pytest.approx(math.sqrt(0.5 * (f.cov[0, 0, 0] + f.cov[0, 1, 1])))


def test_without_truth_or_withheld_fixes_metrics_stay_differences(no_truth):
    run = evaluate(no_truth, n_snapshots=0)
    assert run.reference == "" and np.all(run.fix_used)
    for key in ("grid", "ekf", "fusion", "dead_reckoning"):
        assert set(run.entry[key]) == {"distance_m"}
    bare = evaluate(dataclasses.replace(no_truth, fixes=None), n_snapshots=0)
    assert set(bare.entry) == {"grid", "ekf", "dead_reckoning", "grid_vs_dead_reckoning_pct"}  # no fusion
    assert tuple(bare.result.config.initial_position) == (0.0, 0.0)


def test_truth_stays_the_reference_with_fix_period(survey):
    run = evaluate(survey, fix_period=30.0, n_snapshots=0)
    assert run.reference == "truth"
    assert run.result.config.initial_position_std == 0.0
    assert len(run.result.fixes["t"]) == run.fix_used.sum() < len(survey.fixes)


def test_an_explicit_initial_position_is_kept(no_truth):
    run = evaluate(no_truth, EstimatorConfig(initial_position=(5.0, -3.0)), n_snapshots=0)
    assert tuple(run.result.config.initial_position) == (5.0, -3.0)


# --- files -------------------------------------------------------------------------------------

def test_fixes_csv_lists_every_fix_with_each_estimators_decision(no_truth, tmp_path):
    run = evaluate(no_truth, fix_period=15.0, n_snapshots=0)
    path = write_fixes_csv(tmp_path / "fixes.csv", run)
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(gf.FIXES_CSV_COLUMNS)
    f = no_truth.fixes
    assert len(rows) == len(f)
    np.testing.assert_allclose([float(r["t"]) for r in rows], f.t, atol=1e-9)
    np.testing.assert_allclose([float(r["x"]) for r in rows], f.xyz[:, 0], atol=1e-9)
    assert [r["source"] for r in rows] == f.source
    assert [r["status"] == "used" for r in rows] == list(run.fix_used)
    rec = run.result.fixes
    used = [r for r in rows if r["status"] == "used"]
    for name in ("grid", "ekf", "fusion"):
        assert [r[name] for r in used] == [gf.DECISION_NAMES[int(c)] for c in rec[name]]
        np.testing.assert_allclose([float(r[f"{name}_mahalanobis"]) for r in used], rec[f"{name}_mahalanobis"],
                                   atol=1e-9)
    withheld = [r for r in rows if r["status"] == "withheld"]
    assert withheld and all(r["grid"] == r["ekf"] == r["fusion"] == "" == r["grid_mahalanobis"] for r in withheld)
    z = [r["z"] for r in rows]
    assert "" in z  # GPS fixes have no z (empty cell), USBL fixes do
    assert any(v for v in z)


def test_trajectory_csv_keeps_its_columns_and_appends_fusion_z_and_gap(survey, tmp_path):
    lost = (survey.dvl.t > 60.0) & (survey.dvl.t < 72.0)  # 12 s of invalid pings: a gap (> max_gap_s)
    dvl = dataclasses.replace(survey.dvl, valid=survey.dvl.valid & ~lost)
    log = dataclasses.replace(survey, dvl=dvl)
    run = evaluate(log, n_snapshots=0)
    path = write_trajectory_csv(tmp_path / "trajectory.csv", run, log)
    lines = open(path).read().splitlines()
    assert lines[0].startswith("t,grid_x,grid_y,ekf_x,ekf_y,dr_x,dr_y,ref_x,ref_y,fusion_x,fusion_y,z,gap,")
    data = np.genfromtxt(path, delimiter=",", skip_header=1)
    r = run.result
    np.testing.assert_allclose(data[:, 9:11], r.fusion_xy, atol=1e-8)
    np.testing.assert_allclose(data[:, 11], r.z, atol=1e-8)
    np.testing.assert_array_equal(data[:, 12], r.in_gap.astype(float))
    assert 0 < r.in_gap.sum() and set(lines[1].split(",")[-1]) <= {"0", "1"}
    assert r.z.min() < -5.0  # the dive
    bare = dataclasses.replace(log, truth=None, fixes=None)
    path = write_trajectory_csv(tmp_path / "t2.csv", evaluate(bare, n_snapshots=0), bare)
    assert open(path).readline().strip().startswith("t,grid_x,grid_y,ekf_x,ekf_y,dr_x,dr_y,fusion_x,fusion_y,z,gap,")


# --- metrics and plots -------------------------------------------------------------------------

def test_point_metrics_hand_worked():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    pts_t = np.array([0.5, 0.5, 2.0, 9.0])              # a shared stamp; one point after the run
    pts = np.array([[0.5, 3.0], [0.5, -4.0], [2.0, 0.0], [0.0, 0.0]])
    m = gm.point_metrics(t, xy, pts_t, pts, distance_m=3.0)
    assert m["rmse_m"] == pytest.approx(math.sqrt((9 + 16 + 0) / 3))
    assert m["max_error_m"] == 4.0 and m["final_error_m"] == 0.0 and m["distance_m"] == 3.0
    run = gm.RunSummary("p", t, xy, xy, xy, ref_t=pts_t, ref_xy=pts, ref_points=True, fusion_xy=xy)
    entry = gm.summarize_run(run)
    assert entry["fusion"] == entry["grid"] == m
    with pytest.raises(ValueError, match="strictly increasing"):
        gm.RunSummary("p", t, xy, xy, xy, ref_t=pts_t, ref_xy=pts)  # a trajectory may not repeat a stamp
    with pytest.raises(ValueError, match="no reference point"):
        gm.point_errors(t, xy, [10.0], [[0.0, 0.0]])


def test_fusion_plot_and_fix_markers(tmp_path):
    t = np.linspace(0, 100, 201)
    path = plots.plot_fusion_states(tmp_path / "f.png", t, np.radians(2) * (1 - np.exp(-t / 20)),
                                    np.full(201, 1e-4), 0.005 * np.ones(201), np.full(201, 1e-6),
                                    title="fusion", fix_times={"used": t[::20], "withheld": t[5::20]})
    assert open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="heading_offset_var"):
        plots.plot_fusion_states(tmp_path / "g.png", t, t, -np.ones(201), t, t)
    with pytest.raises(ValueError, match="dvl_scale"):
        plots.plot_fusion_states(tmp_path / "g.png", t, t, t, t[:-1], t)
    # The simulated truth of the heading offset, drawn over the estimate (issue 17's demo).
    args = (t, np.radians(2) * (1 - np.exp(-t / 20)), np.full(201, 1e-4), 0.005 * np.ones(201), np.full(201, 1e-6))
    with_truth = plots.plot_fusion_states(tmp_path / "h.png", *args, true_heading_offset=np.radians(3) + 0 * t)
    without = plots.plot_fusion_states(tmp_path / "i.png", *args)
    assert open(with_truth, "rb").read() != open(without, "rb").read()
    with pytest.raises(ValueError, match="true_heading_offset has 200 samples"):
        plots.plot_fusion_states(tmp_path / "g.png", *args, true_heading_offset=t[:-1])
    with pytest.raises(ValueError, match="true_heading_offset"):
        plots.plot_fusion_states(tmp_path / "g.png", *args, true_heading_offset=np.full(201, np.nan))
    xy = np.c_[t, t]
    path = plots.plot_trajectories(tmp_path / "t.png", None, None, {"grid": xy},
                                   fixes={"accepted": xy[::10], "rejected": xy[:2] + 5, "withheld": xy[5::10]},
                                   fixes_by="grid cells")
    assert open(path, "rb").read(4) == b"\x89PNG"
    with pytest.raises(ValueError, match="unknown category"):
        plots.plot_trajectories(tmp_path / "u.png", None, None, {"grid": xy}, fixes={"maybe": xy})
    path = plots.plot_errors(tmp_path / "e.png", t, {"grid": np.abs(np.sin(t))}, fix_times={"used": t[::7]})
    assert open(path, "rb").read(4) == b"\x89PNG"


# --- command line ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def survey_bag(survey, tmp_path_factory):
    bag = tmp_path_factory.mktemp("bag") / "short.bag"
    write_bag(survey, bag)
    return bag


def test_two_sigma_radii_from_the_estimators_covariances():
    from types import SimpleNamespace

    from gridnav.experiment import two_sigma_radii

    t = np.array([0.0, 10.0])
    cov = np.array([[[4.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 9.0]]])   # major-axis sigma 2 m, 3 m
    tilted = np.array([[[2.0, 1.0], [1.0, 2.0]]] * 2)                        # eigenvalues 3 and 1
    summary = SimpleNamespace(t=t, covariances={"grid": cov, "ekf": tilted, "fusion": np.full((2, 2, 2), np.nan)})
    radii = two_sigma_radii(summary, np.array([0.0, 5.0, 10.0]), {"grid": 0, "ekf": 0, "fusion": 0, "smoothed": 0})
    assert set(radii) == {"grid", "ekf"}       # no envelope from a NaN covariance or a missing one
    assert radii["grid"] == pytest.approx([4.0, 2.0 * math.sqrt(6.5), 6.0])
    assert radii["ekf"] == pytest.approx([2.0 * math.sqrt(3.0)] * 3)


def test_simulate_with_fix_period_writes_fixes_csv_and_the_fusion_plot(tmp_path, monkeypatch):
    calls = []
    real_plot_errors = plots.plot_errors
    monkeypatch.setattr(plots, "plot_errors", lambda *a, **k: calls.append(k) or real_plot_errors(*a, **k))
    scenario = tmp_path / "short.toml"
    scenario.write_text('base = "survey_usbl"\n[path]\nlanes = 2\nlane_length_m = 20.0\n'
                        '[dive]\nsurface_start_s = 10.0\nsurface_end_s = 10.0\n')
    out = tmp_path / "sim"
    assert cli.main(["simulate", str(scenario), "-o", str(out), "--fix-period", "10", "-q"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    entry = next(iter(doc.values()))
    assert set(entry) == {"grid", "ekf", "fusion", "dead_reckoning", "grid_vs_dead_reckoning_pct", "consistency"}
    assert set(entry["fusion"]) == set(gm.METRIC_KEYS)
    name = next(iter(doc))
    for png in ("trajectories", "errors", "fusion", "activity"):
        assert (out / f"{name}_{png}.png").read_bytes()[:4] == b"\x89PNG"
    # the error plot gets each estimator's 2-sigma envelope from its covariance
    assert {"grid", "ekf", "fusion", "dead_reckoning"} <= set(calls[0]["envelopes"])
    rows = list(csv.DictReader(open(out / "fixes.csv")))
    assert {r["status"] for r in rows} == {"used", "withheld"}
    report = (out / "report.md").read_text()
    assert "withheld" in report and "grid-Kalman fusion" in report
    assert ",fusion_x,fusion_y,z,gap," in (out / "trajectory.csv").read_text().splitlines()[0]


def test_replay_bag_with_fix_topics_evaluates_against_withheld_fixes(survey, survey_bag, tmp_path, capsys):
    d = survey.report["datum"]
    out = tmp_path / "replay"
    assert cli.main(["replay", str(survey_bag), "-o", str(out), "--truth-topic", "", "--fix-topic", "/usbl/pose",
                     "--fix-topic", "/gps/fix", "--depth-topic", "/pressure", "--fix-period", "20",
                     "--datum", f"{d['lat_deg']},{d['lon_deg']}", "-q"]) == 0
    doc = json.loads((out / "metrics.json").read_text())["short"]
    assert set(doc["grid"]) == set(gm.METRIC_KEYS) and "fusion" in doc
    summary = json.loads((out / "summary.json").read_text())
    reader = summary["reader"]
    assert set(reader["fixes_per_topic"]) == {"/usbl/pose", "/gps/fix"}
    assert reader["fixes_no_fix_skipped"] == {"/usbl/pose": 0, "/gps/fix": 0}
    assert reader["depth_count"] == len(survey.depth)
    rows = list(csv.DictReader(open(out / "fixes.csv")))
    assert len(rows) == sum(reader["fixes_per_topic"].values())
    assert {r["source"] for r in rows} == {"/usbl/pose", "/gps/fix"}
    assert "reference of the metrics: withheld fixes" in capsys.readouterr().err  # notes: stderr
    traj = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    assert np.nanmin(traj["z"]) < -5.0  # depth from the pressure topic


@pytest.mark.parametrize("extra,needle", [
    (["--fix-std", "-1"], "--fix-std"),
    (["--fix-std", "nan"], "--fix-std"),
    (["--datum", "north"], "--datum expects LAT,LON"),
    (["--datum", "95,10"], "latitude must lie in [-90, 90]"),
    (["--datum", "1,2,3,4"], "--datum"),
    (["--fix-period", "0"], "--fix-period"),
    (["--water-density", "1.025"], "g/cm^3"),
    (["--atmospheric-pressure", "1013.25"], "hPa"),
    (["--heading-offset", "5", "--param", "heading_offset=0.1"], "once"),
    (["--heading-offset", "inf"], "--heading-offset"),
    (["--fix-topic", ""], "--fix-topic must name a topic"),
])
def test_new_options_refuse_bad_values_clearly(survey_bag, tmp_path, capsys, extra, needle):
    out = tmp_path / "o"
    assert cli.main(["replay", str(survey_bag), "-o", str(out), "-q"] + extra) == 2
    err = capsys.readouterr().err
    assert needle in err, err
    assert not out.exists()  # refused before anything was read or written


def test_fix_options_on_csv_logs_and_missing_topics_are_named(survey_bag, tmp_path, capsys):
    (tmp_path / "r_dvl.csv").write_text("time,vx,vy,vz\n1.0,0.1,0,0\n1.1,0.1,0,0\n1.2,0.1,0,0\n")
    (tmp_path / "r_ahrs.csv").write_text("time,yaw\n0.95,0\n1.05,0\n1.15,0\n1.25,0\n")
    assert cli.main(["replay", str(tmp_path / "r_dvl.csv"), "-o", str(tmp_path / "o1"), "--fix-topic", "/usbl",
                     "-q"]) == 2
    assert "--fix-topic applies to bags only" in capsys.readouterr().err
    assert cli.main(["replay", str(survey_bag), "-o", str(tmp_path / "o2"), "--fix-topic", "/nope", "-q"]) == 2
    err = capsys.readouterr().err
    assert "no topic '/nope' (fix)" in err
    assert cli.main(["replay", str(survey_bag), "-o", str(tmp_path / "o3"), "--depth-topic", "/imu/data",
                     "-q"]) == 2
    assert "not a depth type" in capsys.readouterr().err


def test_heading_offset_option_rotates_every_estimator(tmp_path):
    args = cli.build_parser().parse_args(["simulate", "circle", "-o", "x", "--heading-offset", "90"])
    assert cli._estimator_config(args).heading_offset == pytest.approx(math.pi / 2)
    log = simulate(load_scenario("circle", {"duration_s": 20.0}), seed=1)
    log = dataclasses.replace(log, truth=None)
    plain = evaluate(log, n_snapshots=0).result
    turned = evaluate(log, EstimatorConfig(heading_offset=math.pi / 2), n_snapshots=0).result
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])  # +90 deg: x east -> y north
    for a, b in ((plain.dr_xy, turned.dr_xy), (plain.grid_xy, turned.grid_xy), (plain.ekf_xy, turned.ekf_xy)):
        np.testing.assert_allclose((a - a[0]) @ rot.T, b - b[0], atol=0.02)
