"""The offline smoother and honest covariance (issue 17, items 5-8): the RTS pass against a batch
least-squares solution, the NEES of a correctly specified linear filter within its chi-square
bounds, the smoothed estimator and the covariances in every output, withheld fixes never reaching
an estimator or the smoother, TUM files for evo on a log without truth, figures in seconds from
the start, plain numbers in the parameter notes."""
import csv
import dataclasses
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from gridnav import _core, cli, plots
from gridnav import fixes as gf
from gridnav import metrics as gm
from gridnav.experiment import config_differences, evaluate
from gridnav.io import write_bag
from gridnav.io.tum import read_tum
from gridnav.pipeline import EstimatorConfig

FAST = EstimatorConfig(settle_steps=50)


# --- the RTS pass -----------------------------------------------------------------------------------

def _kalman(F, Q, H, R, m0, P0, ys, measured):
    """A forward Kalman filter: (x_pred, P_pred, x_filt, P_filt), row 0 the prior's."""
    n = len(m0)
    xp, Pp, xf, Pf = [], [], [], []
    x, P = m0.copy(), P0.copy()
    for k, y in enumerate(ys):
        if k:
            x, P = F @ x, F @ P @ F.T + Q
        xp.append(x.copy()), Pp.append(P.copy())
        if measured[k]:
            S = H @ P @ H.T + R
            K = P @ H.T @ np.linalg.inv(S)
            x = x + K @ (y - H @ x)
            P = (np.eye(n) - K @ H) @ P
        xf.append(x.copy()), Pf.append(P.copy())
    return np.array(xp), np.array(Pp), np.array(xf), np.array(Pf)


def test_rts_smoother_equals_batch_least_squares():
    """A short linear-Gaussian case (constant velocity, position measured, one step without): the
    smoothed means and covariances equal the batch solution's to 1e-9."""
    rng = np.random.default_rng(3)
    dt, N = 0.5, 12
    F = np.array([[1.0, dt], [0.0, 1.0]])
    Q = np.array([[dt ** 3 / 3, dt ** 2 / 2], [dt ** 2 / 2, dt]]) * 0.2
    H, R = np.array([[1.0, 0.0]]), np.array([[0.3]])
    m0, P0 = np.array([0.5, 1.0]), np.diag([2.0, 0.5])
    ys = [np.array([0.4 * k + rng.normal()]) for k in range(N)]
    measured = [k != 5 for k in range(N)]
    xp, Pp, xf, Pf = _kalman(F, Q, H, R, m0, P0, ys, measured)
    xs, Ps = _core.RtsSmoother(2).smooth(np.broadcast_to(F, (N, 2, 2)), xp, Pp, xf, Pf)
    # Batch: the information matrix of the stacked states and its right-hand side.
    A, b = np.zeros((2 * N, 2 * N)), np.zeros(2 * N)
    A[:2, :2] += np.linalg.inv(P0)
    b[:2] += np.linalg.inv(P0) @ m0
    G = np.hstack([-F, np.eye(2)])
    for k in range(N - 1):
        A[2 * k:2 * k + 4, 2 * k:2 * k + 4] += G.T @ np.linalg.inv(Q) @ G
    for k in range(N):
        if measured[k]:
            A[2 * k:2 * k + 2, 2 * k:2 * k + 2] += H.T @ np.linalg.inv(R) @ H
            b[2 * k:2 * k + 2] += H.T @ np.linalg.inv(R) @ ys[k]
    batch_x = np.linalg.solve(A, b).reshape(N, 2)
    batch_P = np.linalg.inv(A)
    np.testing.assert_allclose(xs, batch_x, rtol=0, atol=1e-9)
    for k in range(N):
        np.testing.assert_allclose(Ps[k], batch_P[2 * k:2 * k + 2, 2 * k:2 * k + 2], rtol=0, atol=1e-9)
    assert np.max(np.abs(xs[:-1] - xf[:-1])) > 1e-3  # the later measurements moved the earlier states
    with pytest.raises(ValueError, match=r"x_filt must have shape \(n, 2\)"):
        _core.RtsSmoother(2).smooth(F[None], xp[:1], Pp[:1], np.zeros((1, 3)), Pf[:1])
    bad = Pp.copy()
    bad[3, 0, 0] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        _core.RtsSmoother(2).smooth(np.broadcast_to(F, (N, 2, 2)), xp, bad, xf, Pf)
    bad[3] = np.diag([1.0, -1.0])  # indefinite: an error, not a silent result
    with pytest.raises(RuntimeError, match="time point 3 is not positive semi-definite"):
        _core.RtsSmoother(2).smooth(np.broadcast_to(F, (N, 2, 2)), xp, bad, xf, Pf)
    singular = Pp.copy()
    singular[3] = np.diag([Pp[3, 0, 0], 0.0])  # semi-definite: the pseudo-inverse, finite
    xs_singular, _ = _core.RtsSmoother(2).smooth(np.broadcast_to(F, (N, 2, 2)), xp, singular, xf, Pf)
    assert np.all(np.isfinite(xs_singular))


def test_angle_components_may_be_kept_wrapped():
    """A filter that keeps an angle wrapped (its update at point 4 wrapped it by -2 pi, that at 7
    back): with the component named as an angle the smoothed states equal the unwrapped case's
    modulo 2 pi; without, they do not."""
    rng = np.random.default_rng(5)
    N = 10
    F, Q = np.array([[1.0, 0.5], [0.0, 1.0]]), np.diag([0.01, 0.02])
    H, R = np.array([[1.0, 0.0]]), np.array([[0.05]])
    ys = [np.array([3.0 + 0.05 * k + 0.2 * rng.normal()]) for k in range(N)]
    xp, Pp, xf, Pf = _kalman(F, Q, H, R, np.array([3.0, 0.1]), np.eye(2), ys, [True] * N)
    Fs = np.broadcast_to(F, (N, 2, 2))
    ref, ref_P = _core.RtsSmoother(2).smooth(Fs, xp, Pp, xf, Pf)
    xp_w, xf_w = xp.copy(), xf.copy()
    xf_w[4:7, 0] -= 2 * np.pi  # filtered at 4-6 and predicted at 5-7 held as angle - 2 pi
    xp_w[5:8, 0] -= 2 * np.pi
    xs, Ps = _core.RtsSmoother(2, angles=[0]).smooth(Fs, xp_w, Pp, xf_w, Pf)
    np.testing.assert_allclose(np.remainder(xs[:, 0] - ref[:, 0] + np.pi, 2 * np.pi) - np.pi, 0.0, atol=1e-9)
    np.testing.assert_allclose(xs[:, 1], ref[:, 1], atol=1e-9)
    np.testing.assert_allclose(Ps, ref_P, atol=1e-12)
    unwrapped, _ = _core.RtsSmoother(2).smooth(Fs, xp_w, Pp, xf_w, Pf)
    assert np.max(np.abs(unwrapped[:, 1] - ref[:, 1])) > 0.1
    with pytest.raises(ValueError, match=r"angles must be indices in \[0, 1\]"):
        _core.RtsSmoother(2, angles=[2])


def test_nothing_is_carried_back_across_a_reset():
    """A fusion history with a reset (a re-alignment) at point 5, 100 m away: the smoothed points
    before it equal the smoothing of the history up to it alone (the jump is not carried back)."""
    from gridnav.smoother import PREDICT, RESET, UPDATE, smooth_fusion_history
    rng = np.random.default_rng(2)
    steps = []
    x, P = np.zeros(4), np.eye(4)
    Q = np.diag([0.1, 0.1, 1e-4, 1e-6])
    for k in range(9):
        x, P = x + rng.normal(scale=0.1, size=4), P + Q
        steps.append((PREDICT, float(k), x.copy(), P.copy(), Q))
        if k in (2, 7):  # a fix: the position known to 1 m
            K = P[:, :2] @ np.linalg.inv(P[:2, :2] + np.eye(2))
            x = x + K @ (rng.normal(size=2) - x[:2])
            P = (np.eye(4) - K @ np.eye(2, 4)) @ P
            steps.append((UPDATE, k + 0.5, x.copy(), P.copy(), np.zeros((4, 4))))
        if k == 5:
            x = x + np.array([100.0, 0.0, 0.0, 0.0])
            P = np.diag([1.0, 1.0, P[2, 2], P[3, 3]])
            steps.append((RESET, k + 0.5, x.copy(), P.copy(), np.zeros((4, 4))))

    def history(rows):
        return {"kind": np.array([r[0] for r in rows]), "t": np.array([r[1] for r in rows]),
                "x": np.array([r[2] for r in rows]), "P": np.array([r[3] for r in rows]),
                "Q": np.array([r[4] for r in rows]), "F": np.broadcast_to(np.eye(4), (len(rows), 4, 4))}

    whole = smooth_fusion_history(history(steps))
    cut = next(i for i, r in enumerate(steps) if r[1] == 5.0)  # point 5's prediction
    before = smooth_fusion_history(history(steps[:cut]))
    np.testing.assert_allclose(whole.x[:5], before.x, atol=1e-12)
    np.testing.assert_allclose(whole.P[:5], before.P, atol=1e-12)
    assert np.all(np.abs(whole.x[:5, 0]) < 10.0)  # the 100 m jump stayed after the reset


def test_nees_of_a_correctly_specified_linear_case_lies_within_its_chi_square_bounds():
    """200 independent runs of a 2-D random walk observed in noise: the filter's and the smoother's
    NEES (gridnav.metrics.consistency) at one time over the runs average chi2(2 R) / R, inside its
    99.9 % bounds, and the 95 % ellipse holds 95 % of them within binomial bounds; a covariance
    one third too small is caught."""
    rng = np.random.default_rng(11)
    runs, N, q, r = 200, 30, 0.05, 0.4
    F, Q, H, R = np.eye(2), q * np.eye(2), np.eye(2), r * np.eye(2)
    filt, smooth, truth = [], [], []
    for _ in range(runs):
        x = rng.normal(size=2)                                  # x_0 ~ N(0, I)
        xs, ys = [], []
        for k in range(N):
            if k:
                x = x + rng.normal(scale=np.sqrt(q), size=2)
            xs.append(x.copy())
            ys.append(x + rng.normal(scale=np.sqrt(r), size=2))
        xp, Pp, xf, Pf = _kalman(F, Q, H, R, np.zeros(2), np.eye(2), ys, [k % 3 == 0 for k in range(N)])
        sx, sP = _core.RtsSmoother(2).smooth(np.broadcast_to(F, (N, 2, 2)), xp, Pp, xf, Pf)
        k = N // 2 + 1                                          # a step without measurement
        filt.append((xf[k], Pf[k]))
        smooth.append((sx[k], sP[k]))
        truth.append(xs[k])
    t = np.arange(runs, dtype=float)
    truth = np.array(truth)
    lo, hi = stats.chi2.ppf([0.0005, 0.9995], 2 * runs) / runs
    share = 100.0 * np.array(stats.binom.ppf([0.0005, 0.9995], runs, 0.95)) / runs
    for name, pairs in (("filter", filt), ("smoother", smooth)):
        est, cov = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
        c = gm.consistency(t, est, cov, t, truth)
        assert c["samples"] == runs
        assert lo <= c["nees"] <= hi, (name, c, lo, hi)
        assert share[0] <= c["in_95_pct"] <= share[1], (name, c, share)
        over = gm.consistency(t, est, cov / 3.0, t, truth)
        assert over["nees"] > hi and over["in_95_pct"] < share[0]
    assert np.mean([np.trace(p[1]) for p in smooth]) < np.mean([np.trace(p[1]) for p in filt])


def test_consistency_against_withheld_fixes_adds_the_fix_covariance():
    t = np.array([0.0, 1.0, 2.0])
    est = np.zeros((3, 2))
    cov = np.broadcast_to(np.eye(2), (3, 2, 2))
    points_t, points = np.array([0.5, 1.5]), np.array([[2.0, 0.0], [0.0, 1.0]])
    c = gm.consistency(t, est, cov, points_t, points, np.broadcast_to(3.0 * np.eye(2), (2, 2, 2)), ref_points=True)
    assert c == {"nees": pytest.approx((4.0 / 4 + 1.0 / 4) / 2), "in_95_pct": 100.0, "samples": 2}
    with pytest.raises(ValueError, match="non-finite"):
        gm.consistency(t, est, np.full((3, 2, 2), np.nan), t, est)


# --- the smoothed estimator in the outputs ----------------------------------------------------------

@pytest.fixture(scope="module")
def smoothed_run(tmp_path_factory):
    """harbour_gnss (4 min, GNSS at 2 Hz, AHRS 20 deg off plus a wander), one fix per 20 s fed."""
    out = tmp_path_factory.mktemp("sim") / "out"
    assert cli.main(["simulate", "harbour_gnss", "--seed", "1", "-o", str(out), "--fix-period", "20", "--smooth",
                     "--tum", "-q", "--param", "settle_steps=50"]) == 0
    return out


def test_simulate_smooth_writes_the_smoothed_estimator_everywhere(smoothed_run):
    out = smoothed_run
    (name, entry), = json.loads((out / "metrics.json").read_text()).items()
    assert {"grid", "ekf", "fusion", "smoothed", "dead_reckoning", "consistency"} <= set(entry)
    assert set(entry["smoothed"]) == set(gm.METRIC_KEYS)
    assert entry["smoothed"]["rmse_m"] < entry["fusion"]["rmse_m"]
    assert set(entry["consistency"]) == {"grid", "ekf", "fusion", "smoothed", "dead_reckoning"}
    for c in entry["consistency"].values():
        assert set(c) == {"nees", "in_95_pct", "samples"} and c["samples"] > 100
    traj = np.genfromtxt(out / "trajectory.csv", delimiter=",", names=True)
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:13] == "t,grid_x,grid_y,ekf_x,ekf_y,dr_x,dr_y,ref_x,ref_y,fusion_x,fusion_y,z,gap".split(",")
    assert header[13:15] == ["smoothed_x", "smoothed_y"]
    for key in ("grid", "ekf", "dr", "fusion", "smoothed"):
        assert header.count(f"{key}_cov_xx") == header.count(f"{key}_cov_xy") == header.count(f"{key}_cov_yy") == 1
        assert np.all(traj[f"{key}_cov_xx"] >= 0) and np.all(traj[f"{key}_cov_yy"] >= 0)
        assert np.all(traj[f"{key}_cov_xy"] ** 2 <= traj[f"{key}_cov_xx"] * traj[f"{key}_cov_yy"] * (1 + 1e-6) + 1e-18)
    # The smoother knows at least what the filter knew: its variance is never larger.
    assert np.all(traj["smoothed_cov_xx"] <= traj["fusion_cov_xx"] * (1 + 1e-9) + 1e-12)
    assert np.mean(traj["smoothed_cov_xx"]) < 0.9 * np.mean(traj["fusion_cov_xx"])
    # TUM: every estimator, the fusion and the smoother included; the truth is the reference.
    names = sorted(p.name for p in out.glob("*.tum"))
    assert names == ["dead_reckoning.tum", "ekf.tum", "fusion.tum", "grid.tum", "reference.tum", "smoothed.tum"]
    for key in ("fusion", "smoothed"):
        t, xyz, _ = read_tum(out / f"{key}.tum")
        np.testing.assert_allclose(t, traj["t"], atol=1e-9)
        np.testing.assert_allclose(xyz[:, 0], traj[f"{key}_x"], atol=1e-8)
        np.testing.assert_allclose(xyz[:, 1], traj[f"{key}_y"], atol=1e-8)
    report = (out / "report.md").read_text()
    assert "Covariance consistency" in report and "smoother (RTS over the fusion)" in report
    for png in ("trajectories", "errors", "fusion"):
        assert (out / f"{name}_{png}.png").read_bytes()[:4] == b"\x89PNG"


def test_nothing_withheld_reaches_an_estimator_or_the_smoother(no_truth):
    """The withheld fixes moved 500 m away, or removed from the log: every estimate, the smoothed
    one and its covariance included, stays bit for bit the same."""
    base = evaluate(no_truth, FAST, fix_period=20.0, n_snapshots=0, smooth=True)
    withheld = ~base.fix_used
    assert withheld.sum() > 100 and base.reference == "withheld fixes"
    moved = no_truth.fixes.xyz.copy()
    moved[withheld, 0] += 500.0
    far = dataclasses.replace(no_truth, fixes=dataclasses.replace(no_truth.fixes, xyz=moved))
    other = evaluate(far, FAST, fix_period=20.0, n_snapshots=0, smooth=True)
    keep = base.fix_used
    fed_only = dataclasses.replace(no_truth, fixes=gf.subset_fixes(no_truth.fixes, keep))
    alone = evaluate(fed_only, FAST, n_snapshots=0, smooth=True)
    for run in (other, alone):
        for key in ("grid_xy", "ekf_xy", "fusion_xy", "fusion_cov", "smoothed_xy", "smoothed_cov"):
            np.testing.assert_array_equal(getattr(run.result, key), getattr(base.result, key), err_msg=key)
    assert other.entry["smoothed"] != base.entry["smoothed"]  # the moved fixes are the reference
    assert not np.array_equal(base.result.smoothed_xy, base.result.fusion_xy)


def test_smooth_needs_the_fusion(survey):
    from gridnav.pipeline import run_log
    with pytest.raises(ValueError, match="smooth=True needs the grid-Kalman fusion"):
        run_log(survey, EstimatorConfig(settle_steps=50, fusion=False), smooth=True)


# --- TUM for evo on a log without truth ------------------------------------------------------------

def _evo_ape():
    here = Path(sys.executable).parent / "evo_ape"
    exe = str(here) if here.exists() else shutil.which("evo_ape")
    if exe is None:
        pytest.skip("evo_ape not found: evo is not installed (scripts/setup.sh installs it)")
    return exe


def test_replay_tum_without_truth_writes_the_withheld_fixes_as_reference_for_evo(survey, tmp_path):
    bag = tmp_path / "short.bag"
    write_bag(survey, bag)
    d = survey.report["datum"]
    out = tmp_path / "replay"
    assert cli.main(["replay", str(bag), "-o", str(out), "--truth-topic", "", "--fix-topic", "/usbl/pose",
                     "--fix-topic", "/gps/fix", "--fix-period", "20", "--datum", f"{d['lat_deg']},{d['lon_deg']}",
                     "--tum", "--smooth", "-q", "--param", "settle_steps=50"]) == 0
    assert sorted(p.name for p in out.glob("*.tum")) == [
        "dead_reckoning.tum", "ekf.tum", "fusion.tum", "grid.tum", "reference.tum", "smoothed.tum"]
    rows = [r for r in csv.DictReader(open(out / "fixes.csv")) if r["status"] == "withheld"]
    ref_t, ref_xyz, ref_q = read_tum(out / "reference.tum")
    assert len(ref_t) == len(rows) > 100
    np.testing.assert_allclose(ref_t, [float(r["t"]) for r in rows], atol=1e-6)
    np.testing.assert_allclose(ref_xyz[:, 0], [float(r["x"]) for r in rows], atol=1e-6)
    assert np.all(ref_q[:, 3] == 1.0)  # no orientation
    entry = json.loads((out / "metrics.json").read_text())["short"]
    assert entry["consistency"]["fusion"]["samples"] == len(rows)
    home = tmp_path / "home"
    home.mkdir()
    env = dict(os.environ, HOME=str(home), MPLBACKEND="Agg")
    for key in ("fusion", "smoothed"):
        zip_path = home / f"{key}.zip"
        proc = subprocess.run([_evo_ape(), "tum", "reference.tum", f"{key}.tum", "-r", "trans_part",
                               "--project_to_plane", "xy", "--save_results", str(zip_path), "--no_warnings"],
                              cwd=out, env=env, capture_output=True, text=True, timeout=300)
        if proc.returncode != 0 and "No module named" in proc.stderr:
            pytest.skip(f"evo_ape cannot run here: {proc.stderr.strip()[-300:]}")
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
        with zipfile.ZipFile(zip_path) as z:
            result = json.loads(z.read("stats.json"))
        # evo pairs each fix with the nearest output stamp; gridnav interpolates: close, not equal.
        assert abs(result["rmse"] - entry[key]["rmse_m"]) < 0.1 * entry[key]["rmse_m"] + 0.05, (key, result)


# --- figures and notes ------------------------------------------------------------------------------

def test_time_axes_read_seconds_from_the_start(tmp_path, monkeypatch):
    figures = []  # (x label, x limits) of the bottom axes of each figure, when it is saved
    real_save = plots._save

    def save(fig, path, **kw):
        ax = [a for a in fig.axes if a.get_xlabel().startswith("time")][-1]  # the time axis (not the CDF)
        figures.append((ax.get_xlabel(), ax.get_xlim()))
        return real_save(fig, path, **kw)

    monkeypatch.setattr(plots, "_save", save)
    t = 1.432235e9 + np.arange(0.0, 100.0, 0.5)
    n = len(t)
    plots.plot_errors(tmp_path / "e.png", t, {"grid": np.ones(n)}, fix_times={"used": t[::20]}, t0=t[0])
    plots.plot_fusion_states(tmp_path / "f.png", t, np.zeros(n), np.full(n, 1e-4), np.zeros(n), np.full(n, 1e-6),
                             t0=t[0], smoothed_heading_offset=np.zeros(n))
    plots.plot_differences(tmp_path / "d.png", t, {"grid vs dead reckoning": np.ones(n)}, t0=t[0])
    assert len(figures) == 3
    for label, (lo, hi) in figures:
        assert label == "time from start [s]"
        assert -10.0 < lo < 1.0 and 99.0 < hi < 110.0
    plots.plot_errors(tmp_path / "g.png", t, {"grid": np.ones(n)})  # without t0: as before
    assert figures[-1][0] == "time [s]" and figures[-1][1][0] > 1e9


def test_parameter_notes_print_plain_numbers():
    config = EstimatorConfig(initial_position=(np.float64(1.5), np.float64(0.0)), sigma=np.float64(0.2))
    notes = config_differences(config)
    assert "initial_position=(1.5, 0.0)" in notes and "sigma=0.2" in notes
    assert not any("np." in n for n in notes)
