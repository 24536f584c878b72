"""End-to-end: scenario runs, bag replay equals the direct run, real pool logs, the CLI."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gridnav import cli
from gridnav.io import read_bag, write_bag, load_log
from gridnav.pipeline import EstimatorConfig, StreamingEstimator, run_log
from gridnav.sim import load_scenario, simulate

POOL = Path(__file__).resolve().parents[2] / "shared" / "data" / "robosub_pool"


def _events(log, imu_delay=0.0):
    """(kind, index, arrival time) for every sample, sorted by arrival."""
    return sorted([("imu", i, t + imu_delay) for i, t in enumerate(log.imu.t)] +
                  [("dvl", i, t) for i, t in enumerate(log.dvl.t)], key=lambda e: e[2])


def _feed(log, order, config=None):
    """Feed a StreamingEstimator in the given arrival order; returns (outputs, stats)."""
    est = StreamingEstimator(config or EstimatorConfig())
    for kind, i, _ in order:
        if kind == "imu":
            est.add_imu(log.imu.t[i], log.imu.yaw[i], log.imu.yaw_rate[i], log.imu.yaw_var[i],
                        log.imu.yaw_rate_var[i])
        else:
            est.add_dvl(log.dvl.t[i], log.dvl.v_body[i], log.dvl.valid[i], log.dvl.cov[i])
    return est.poll() + est.flush(), est.stats


@pytest.fixture(scope="module")
def short_circle():
    return simulate(load_scenario("circle", {"duration_s": 30}), seed=4)


def test_bag_replay_equals_direct_run(short_circle, tmp_path):
    bag = tmp_path / "circle.bag"
    write_bag(short_circle, bag)
    direct = run_log(short_circle)
    replay = run_log(read_bag(bag, dvl_topic="/dvl/twist", imu_topic="/imu/data"))
    assert len(direct.t) == len(replay.t) == len(short_circle.dvl)
    np.testing.assert_allclose(replay.grid_xy, direct.grid_xy, atol=1e-9, rtol=0)
    np.testing.assert_allclose(replay.ekf_xy, direct.ekf_xy, atol=1e-9, rtol=0)
    np.testing.assert_allclose(replay.dr_xy, direct.dr_xy, atol=1e-9, rtol=0)
    # The A50 message path gives the same run as the twist path.
    a50 = run_log(read_bag(bag, dvl_topic="/dvl/data", imu_topic="/imu/data"))
    np.testing.assert_allclose(a50.grid_xy[:, :], direct.grid_xy, atol=1e-6, rtol=0)


def test_streaming_is_independent_of_interleaving(short_circle):
    """The same messages fed sensor by sensor in two different interleavings give identical outputs."""
    log = short_circle
    a, _ = _feed(log, _events(log))
    # IMU delivered 0.3 s late (transport delay below max_latency_s).
    b, _ = _feed(log, _events(log, imu_delay=0.3))
    assert len(a) == len(b) > 0
    assert max(np.max(np.abs(x.grid_xy - y.grid_xy)) for x, y in zip(a, b)) == 0.0
    assert max(np.max(np.abs(x.ekf_state - y.ekf_state)) for x, y in zip(a, b)) == 0.0


def test_invalid_dvl_samples_are_never_integrated():
    log = simulate(load_scenario("circle", {"duration_s": 10}), seed=2)
    invalid_before = int(np.sum(~log.dvl.valid))
    assert not np.any(~log.dvl.valid[20:25])
    log.dvl.valid[20:25] = False
    log.dvl.v_body[20:25] = [50.0, -50.0, 0.0]  # garbage a bad ping could carry
    res = run_log(log)
    assert res.stats["dvl_invalid"] == 5 + invalid_before
    # Over the invalid pings the last valid velocity is held: steps stay those of ~0.2 m/s at 10 Hz,
    # the garbage (50 m/s) never enters.
    step = np.linalg.norm(np.diff(res.grid_xy, axis=0), axis=1)
    assert step.max() < 0.05
    held = np.linalg.norm(np.diff(res.dr_xy[19:26], axis=0), axis=1)
    assert np.all(np.abs(held - held[0]) < 0.005)


@pytest.mark.skipif(not POOL.exists(), reason="shared pool logs not present")
@pytest.mark.parametrize("run", ["night1", "stationary"])
def test_real_pool_logs_agree_with_dead_reckoning(run):
    log = load_log(POOL / f"{run}_dvl.csv", mapping="robosub_pool")
    assert len(log.dvl) == {"night1": 722, "stationary": 600}[run]
    res = run_log(log)
    distance = float(np.sum(np.linalg.norm(np.diff(res.dr_xy, axis=0), axis=1)))
    divergence = np.max(np.linalg.norm(res.grid_xy - res.dr_xy, axis=1))
    assert divergence < 0.01 * distance       # the bound
    # the README's figures (full attitude): 0.10 % on night1, 0.45 % on the 0.5 m stationary wander
    assert divergence < {"night1": 0.0015, "stationary": 0.005}[run] * distance
    assert np.all(np.isfinite(res.ekf_xy))
    if run == "stationary":
        assert np.linalg.norm(res.grid_xy[-1] - res.grid_xy[0]) < 0.5
        assert np.max(np.linalg.norm(res.grid_xy - res.grid_xy[0], axis=1)) < 0.5


def test_demo_writes_every_artefact(tmp_path, capsys):
    out = tmp_path / "demo"
    assert cli.main(["demo", "-o", str(out), "-q"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc) == {"circle", "rectangle_waves", "harbour_gnss"}
    # The fix-aided section: one fix per 20 s fed; the fusion and the smoother beside grid and EKF,
    # the heading offset drawn against the simulated truth (the note gives the figures).
    harbour = doc.pop("harbour_gnss")
    assert set(harbour) == {"grid", "ekf", "fusion", "smoothed", "dead_reckoning", "grid_vs_dead_reckoning_pct",
                            "consistency"}
    assert harbour["fusion"]["rmse_m"] < harbour["dead_reckoning"]["rmse_m"]
    assert harbour["smoothed"]["rmse_m"] < harbour["fusion"]["rmse_m"]
    for kind in ("trajectories", "errors", "fusion"):
        assert (out / "harbour_gnss" / f"harbour_gnss_{kind}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name, entry in doc.items():
        assert set(entry) == {"grid", "ekf", "dead_reckoning", "grid_vs_dead_reckoning_pct", "consistency"}
        for est in ("grid", "ekf", "dead_reckoning"):
            assert set(entry[est]) == {"rmse_m", "max_error_m", "final_error_m", "drift_pct", "distance_m",
                                       "median_error_m", "p95_error_m", "within_1m_pct", "within_2m_pct",
                                       "within_5m_pct"}
        assert entry["grid_vs_dead_reckoning_pct"] < 1.0
        for kind in ("trajectories", "errors", "activity"):
            png = out / name / f"{name}_{kind}.png"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    assert "circle" in report and "rectangle_waves" in report
    assert "harbour_gnss: fusion heading offset against the simulated truth: final" in report
    assert "12 fed to the estimators, 351 withheld" in report
    printed = capsys.readouterr().out
    assert "| circle | grid cells |" in printed


def test_simulate_cli_writes_bag_and_csv(tmp_path):
    out = tmp_path / "sim"
    bag = tmp_path / "run.bag"
    assert cli.main(["simulate", "circle", "-o", str(out), "--duration", "12", "--bag", str(bag), "--animate",
                     "-q"]) == 0
    assert (out / "circle_activity.gif").read_bytes()[:4] == b"GIF8"
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert header == ("t,grid_x,grid_y,ekf_x,ekf_y,dr_x,dr_y,ref_x,ref_y,fusion_x,fusion_y,z,gap,"
                      + ",".join(f"{k}_cov_{c}" for k in ("grid", "ekf", "dr", "fusion") for c in ("xx", "xy", "yy")))
    assert bag.stat().st_size > 0
    # ROS time 0 means "unset": the bag starts at 1000 s, so no stamp is replaced on reading.
    log = read_bag(bag)
    assert log.dvl.t[0] == pytest.approx(1000.0) and "zero header stamp" not in " ".join(log.report["notes"])
    replay = tmp_path / "replay"
    assert cli.main(["replay", str(bag), "-o", str(replay), "-q", "--param", "modules=3"]) == 0
    summary = json.loads((replay / "summary.json").read_text())
    assert summary["config"]["modules"] == 3  # what the estimators ran with is recorded
    assert "estimator parameters other than the defaults: " in (replay / "report.md").read_text()
    assert "modules=3" in (replay / "report.md").read_text()
    assert cli.main(["replay", str(bag), "-o", str(replay), "-q"]) == 0
    doc = json.loads((replay / "metrics.json").read_text())
    direct = json.loads((out / "metrics.json").read_text())["circle"]
    for est in ("grid", "ekf", "dead_reckoning"):  # the bag replays the run: same numbers
        for key, value in direct[est].items():
            assert doc["run"][est][key] == pytest.approx(value, rel=1e-6, abs=1e-9), (est, key)
    assert (replay / "summary.json").exists()


def test_cli_reports_bad_input_clearly(tmp_path, capsys):
    assert cli.main(["simulate", "circle", "-o", str(tmp_path), "--set", "dvl.rate_hz=40", "-q"]) == 2
    assert "dvl.rate_hz" in capsys.readouterr().err
    assert cli.main(["simulate", "circle", "-o", str(tmp_path), "--param", "sigma=-1", "-q"]) == 2
    assert "sigma" in capsys.readouterr().err
    assert cli.main(["replay", str(tmp_path / "missing.bag"), "-o", str(tmp_path), "-q"]) == 2
    assert "missing.bag" in capsys.readouterr().err
    assert cli.main(["simulate", "no_such_scenario", "-o", str(tmp_path), "-q"]) == 2


def test_console_script_entry_point():
    out = subprocess.run([sys.executable, "-m", "gridnav.cli", "scenarios"], capture_output=True, text=True, check=True)
    assert "circle" in out.stdout and "rectangle_waves" in out.stdout


@pytest.mark.parametrize("scenario", ["circle", "rectangle_waves"])
def test_paper_scenarios_grid_tracks_dead_reckoning_and_matches_ekf(scenario):
    """Grid cells stay within 1 % of distance of dead reckoning on every seed, and their RMSE
    against truth is within 10 % of the EKF's. Errors are a few centimetres, so single runs differ
    by sensor noise alone (+-30 %); the EKF comparison is over the mean of five seeds."""
    from gridnav.experiment import evaluate
    grid, ekf = [], []
    for seed in range(1, 6):
        entry = evaluate(simulate(load_scenario(scenario), seed=seed)).entry
        assert entry["grid_vs_dead_reckoning_pct"] < 1.0
        assert entry["grid"]["drift_pct"] < 1.0
        grid.append(entry["grid"]["rmse_m"])
        ekf.append(entry["ekf"]["rmse_m"])
    assert abs(np.mean(grid) - np.mean(ekf)) <= 0.10 * np.mean(ekf)


def test_late_heading_start_is_aligned_to_the_reference():
    """DVL samples before the first heading are dropped; the estimators must start at the truth
    position of the first sample they process, not of the first DVL stamp."""
    from gridnav.data import ImuSamples, SensorLog
    from gridnav.experiment import evaluate
    log = simulate(load_scenario("circle", {"duration_s": 30}), seed=3)
    keep = log.imu.t >= 3.0
    imu = ImuSamples(t=log.imu.t[keep], yaw=log.imu.yaw[keep], yaw_rate=log.imu.yaw_rate[keep],
                     yaw_var=log.imu.yaw_var[keep], yaw_rate_var=log.imu.yaw_rate_var[keep])
    late = SensorLog(dvl=log.dvl, imu=imu, truth=log.truth, name="late")
    run = evaluate(late)
    assert run.result.stats["dvl_before_heading"] + run.result.stats["dvl_no_heading"] > 20
    reference = evaluate(log).entry["grid"]["rmse_m"]
    assert run.entry["grid"]["rmse_m"] < 2 * reference + 0.01  # no start offset of ~0.5 m


def test_reordered_stamps_give_the_offline_result(short_circle):
    """Samples that arrive out of stamp order, while the later one is still waiting, are put back
    in order (as the offline reader sorts them): the outputs equal the in-order run exactly.
    A sample that arrives after a newer one was already processed cannot be; it is counted."""
    log = short_circle
    events = _events(log)
    reference, _ = _feed(log, events)
    swapped = list(events)
    # DVL sample 101 arrives just before sample 100 (no heading for either has arrived yet).
    k100 = next(k for k, e in enumerate(swapped) if e[:2] == ("dvl", 100))
    k101 = next(k for k, e in enumerate(swapped) if e[:2] == ("dvl", 101))
    swapped.insert(k100, swapped.pop(k101))
    # Two consecutive IMU samples, with IMU on both sides, swap places.
    k = next(k for k in range(400, len(swapped) - 3) if all(e[0] == "imu" for e in swapped[k - 1:k + 3]))
    swapped[k], swapped[k + 1] = swapped[k + 1], swapped[k]
    outputs, stats = _feed(log, swapped)
    assert stats["dvl_reordered"] == 1 and stats["imu_reordered"] == 1
    assert stats["dvl_out_of_order"] == 0 and stats["imu_out_of_order"] == 0
    assert len(outputs) == len(reference)
    assert max(np.max(np.abs(x.grid_xy - y.grid_xy)) for x, y in zip(outputs, reference)) == 0.0
    assert max(np.max(np.abs(x.ekf_state - y.ekf_state)) for x, y in zip(outputs, reference)) == 0.0
    # Too late: sample 100 arrives after 101 was processed -> dropped and counted.
    late = [e for e in events if e[:2] != ("dvl", 100)]
    k_after = next(k for k, e in enumerate(late) if e[0] == "imu" and e[2] > log.dvl.t[101]) + 1
    late.insert(k_after, ("dvl", 100, log.dvl.t[100]))
    outputs, stats = _feed(log, late)
    assert stats["dvl_out_of_order"] == 1 and len(outputs) == len(reference) - 1


def test_implausible_velocities_are_treated_as_invalid():
    log = simulate(load_scenario("circle", {"duration_s": 10}), seed=2)
    log.dvl.valid[40] = True
    log.dvl.v_body[40] = [1e9, 0.0, 0.0]  # finite but absurd
    res = run_log(log)
    assert res.stats["dvl_implausible"] == 1
    assert np.all(np.isfinite(res.grid_xy)) and np.max(np.abs(res.grid_xy)) < 10


def test_published_covariance_is_consistent_on_a_long_mission():
    """On the few-hundred-metre lawnmower the final error lies within 3 sigma of the reported
    grid covariance, and sigma is not absurdly large either."""
    from gridnav.experiment import evaluate
    log = simulate(load_scenario("lawnmower"), seed=1)
    run = evaluate(log)
    final_error = run.entry["grid"]["final_error_m"]
    sigma = float(np.sqrt(np.max(np.linalg.eigvalsh(run.result.grid_cov[-1]))))
    assert final_error < 3 * sigma, (final_error, sigma)
    assert sigma < 20 * max(final_error, 0.05), (final_error, sigma)


@pytest.mark.skipif(not POOL.exists(), reason="shared pool logs not present")
def test_cli_frame_options_apply_to_csv_logs(tmp_path):
    out_a, out_b = tmp_path / "a", tmp_path / "b"
    csv = str(POOL / "stationary_dvl.csv")
    assert cli.main(["replay", csv, "--csv-mapping", "robosub_pool", "-o", str(out_a), "-q"]) == 0
    assert cli.main(["replay", csv, "--csv-mapping", "robosub_pool", "--dvl-mounting", "0,0,90deg",
                     "-o", str(out_b), "-q"]) == 0
    a = np.genfromtxt(out_a / "trajectory.csv", delimiter=",", names=True)
    b = np.genfromtxt(out_b / "trajectory.csv", delimiter=",", names=True)
    assert np.max(np.hypot(a["dr_x"] - b["dr_x"], a["dr_y"] - b["dr_y"])) > 0.05
    assert "dvl_mounting=0,0,90deg" in (out_b / "summary.json").read_text()


@pytest.mark.skipif(not POOL.exists(), reason="shared pool logs not present")
def test_replay_of_a_folder_of_csv_runs(tmp_path):
    out = tmp_path / "pool"
    assert cli.main(["replay", str(POOL), "--csv-mapping", "robosub_pool", "-o", str(out), "-q"]) == 0
    doc = json.loads((out / "metrics.json").read_text())
    assert set(doc) == {"night1", "stationary"}
    for run in doc.values():  # no reference: distance and grid-vs-DR only
        assert set(run["grid"]) == {"distance_m"} and run["grid_vs_dead_reckoning_pct"] < 1.0
    assert (out / "night1" / "trajectory.csv").exists() and (out / "stationary" / "summary.json").exists()
