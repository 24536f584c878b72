"""gridnav sweep on Dask distributed, its rows and resume, and the columnar log cache.

Clusters are small (two single-threaded worker processes), on 127.0.0.1 with free ports, and every
process a test starts is stopped by it.  Worker processes get this tree's gridnav through
PYTHONPATH."""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")
pd = pytest.importorskip("pandas")

import gridnav  # noqa: E402
from gridnav import sweep  # noqa: E402
from gridnav.cli import main  # noqa: E402
from gridnav.experiment import BAG_START_S, evaluate  # noqa: E402
from gridnav.io import load_log, write_bag  # noqa: E402
from gridnav.pipeline import EstimatorConfig  # noqa: E402
from gridnav.logcache import LogCache  # noqa: E402
from gridnav.sim import load_scenario, simulate  # noqa: E402

TREE_PYTHON = str(Path(gridnav.__file__).resolve().parents[1])
METRICS = ("rmse_m", "max_error_m", "final_error_m", "drift_pct")


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = TREE_PYTHON + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.pop("DASK_DISTRIBUTED__DASHBOARD__ENABLED", None)
    return env


@pytest.fixture(scope="module")
def client():
    """A LocalCluster of two single-threaded worker processes on 127.0.0.1."""
    from distributed import Client, LocalCluster
    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = _env()["PYTHONPATH"]
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()
    if old is None:
        os.environ.pop("PYTHONPATH", None)
    else:
        os.environ["PYTHONPATH"] = old


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """Two short simulated bags (with truth) and a corrupt one."""
    folder = tmp_path_factory.mktemp("bags")
    paths = []
    for name, seed in (("circle", 1), ("rectangle_waves", 2)):
        log = simulate(load_scenario(name, {"duration_s": 20.0}), seed=seed)
        paths.append(write_bag(log.shifted(BAG_START_S), folder / f"{name}.bag"))
    bad = folder / "broken.bag"
    bad.write_bytes(b"#ROSBAG V2.0\n" + b"\x00garbage" * 20)
    return [str(p) for p in paths], str(bad)


_REPLAYS: dict = {}


def _serial_replay(tmp_path, bag, params: dict) -> dict:
    """metrics.json of a serial `gridnav replay` of one bag with these parameters (each replayed once)."""
    memo = (bag, json.dumps({k: float(v) for k, v in params.items()}, sort_keys=True))
    if memo not in _REPLAYS:
        _REPLAYS[memo] = _replay(tmp_path, bag, params)
    return _REPLAYS[memo]


def _replay(tmp_path, bag, params: dict) -> dict:
    out = tmp_path / f"replay_{Path(bag).stem}_{'_'.join(f'{k}{v}' for k, v in params.items())}"
    argv = ["replay", bag, "-o", str(out), "-q"] + [a for k, v in params.items() for a in ("--param", f"{k}={v}")]
    assert main(argv) == 0
    doc = json.loads((out / "metrics.json").read_text())
    (entry,) = doc.values()
    return entry


def test_sweep_rows_equal_serial_replay_and_a_bad_log_is_an_error_row(client, bags, tmp_path):
    good, bad = bags
    out = tmp_path / "sweep"
    stats = {}
    frame = sweep.run(good + [bad], {"alpha": [0.5, 1.0]}, client, output=out, stats=stats)
    assert stats["tasks"] == 6 and stats["run"] == 6 and stats["failed"] == 2
    assert len(frame) == 6 and frame["key"].is_unique
    failed = frame[frame["status"] == "failed"]
    assert set(failed["log"]) == {"broken"} and all("broken.bag" in e for e in failed["error"])
    ok = frame[frame["status"] == "ok"]
    assert len(ok) == 4
    for _, row in ok.iterrows():
        bag = next(p for p in good if Path(p).stem == row["log"])
        entry = _serial_replay(tmp_path, bag, {"alpha": row["param_alpha"]})
        for est in ("grid", "ekf", "dead_reckoning"):
            for m in METRICS:
                assert abs(row[f"{est}_{m}"] - entry[est][m]) <= 1e-9, (row["log"], est, m)
        assert abs(row["distance_m"] - entry["grid"]["distance_m"]) <= 1e-9
    # the tables hold the same rows; the report names the best parameters and the failure
    table = pd.read_parquet(out / "results.parquet")
    assert sorted(table["key"]) == sorted(frame["key"])
    assert len(pd.read_csv(out / "results.csv")) == 6
    report = (out / "report.md").read_text()
    best = ok.groupby("param_alpha")["grid_rmse_m"].mean().idxmin()
    assert f"lowest mean over the logs: **alpha={best}**" in report
    assert "## Failed tasks" in report and "broken" in report
    assert (out / "per_log.png").stat().st_size > 1000
    assert ok["n_dvl_received"].min() > 100 and (ok["wall_s"] > 0).all()
    # --fail-fast: the failed log stops the sweep; what finished is kept
    stopped = {}
    frame = sweep.run([bad] + good, {"alpha": [3.0]}, client, output=tmp_path / "ff", fail_fast=True,
                      stats=stopped, report=False)
    assert "broken" in stopped["stopped"] and (frame["status"] == "failed").sum() == 1


def test_second_sweep_reads_no_log_and_a_corrupt_cache_entry_is_rebuilt(client, bags, tmp_path):
    good, _ = bags
    out = tmp_path / "sweep"
    cache = tmp_path / "cache"
    first = {}
    sweep.run(good, {"alpha": [1.0]}, client, output=out, cache=cache, stats=first, report=False)
    assert first["cache"] == {"hits": 0, "misses": 2, "rebuilt": 0}
    again = {}  # new parameters, same logs: every task reads the cache, none a bag
    frame = sweep.run(good, {"alpha": [0.5, 2.0]}, client, output=out, cache=cache, stats=again, report=False)
    assert again["run"] == 4 and again["cache"] == {"hits": 4, "misses": 0, "rebuilt": 0}
    assert set(frame["cache"]) == {"hit"}
    # damage one table of one entry: that entry is rebuilt from the bag, never trusted
    victim = sorted(cache.glob("*/dvl.parquet"))[0]
    victim.write_bytes(victim.read_bytes()[:-40] + b"\x00" * 40)
    rebuilt = {}
    frame2 = sweep.run(good, {"alpha": [0.75]}, client, output=out, cache=cache, stats=rebuilt, report=False)
    assert rebuilt["cache"] == {"hits": 1, "misses": 0, "rebuilt": 1}
    for _, row in frame2.iterrows():  # the rebuilt entry gives what reading the bag gives
        bag = next(p for p in good if Path(p).stem == row["log"])
        log = load_log(bag)
        log.name = row["log"]
        entry = evaluate(log, EstimatorConfig(alpha=0.75)).entry
        assert abs(row["grid_rmse_m"] - entry["grid"]["rmse_m"]) <= 1e-9


def test_replay_cache_gives_the_same_metrics(bags, tmp_path):
    good, _ = bags
    plain = _serial_replay(tmp_path, good[0], {"alpha": 1.0})  # alpha=1 is the default
    cache = tmp_path / "cache"
    for i in range(2):  # a miss, then a hit
        out = tmp_path / f"cached{i}"
        assert main(["replay", good[0], "-o", str(out), "-q", "--cache", str(cache)]) == 0
        (entry,) = json.loads((out / "metrics.json").read_text()).values()
        assert entry == plain
    assert len(list(cache.glob("*/manifest.json"))) == 1


def test_cache_round_trip_is_exact_and_keyed_by_content(tmp_path):
    log = simulate(load_scenario("survey_usbl", {"duration_s": 30.0}), seed=3)
    cache = LogCache(tmp_path / "c")
    got, outcome = cache.simulated("survey_usbl", 3, lambda: log)
    assert outcome == "miss"
    back, outcome = cache.simulated("survey_usbl", 3, lambda: pytest.fail("rebuilt a good entry"))
    assert outcome == "hit"
    for kind in ("dvl", "imu", "fixes", "depth", "truth"):
        a, b = getattr(log, kind), getattr(back, kind)
        for name, value in vars(a).items():
            if name == "source":
                assert list(getattr(b, name)) == list(value)
            else:
                np.testing.assert_array_equal(getattr(b, name), value, err_msg=f"{kind}.{name}")
    assert back.name == log.name and len(log.fixes) > 0
    # a different seed, or an edited file, is another entry
    _, outcome = cache.simulated("survey_usbl", 4, lambda: log)
    assert outcome == "miss"
    f = tmp_path / "x.bag"
    f.write_bytes(b"a")
    from gridnav.logcache import file_content_hash
    h1 = file_content_hash(f)
    f.write_bytes(b"b")
    assert file_content_hash(f) != h1


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(predicate, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _stop(proc):
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)


def test_real_cluster_worker_killed_and_client_killed_lose_no_row(tmp_path):
    """A `dask scheduler` and two `dask worker` processes; one worker is killed mid-sweep (its
    tasks re-run elsewhere, no row twice); then a client is killed and the sweep resumed."""
    from distributed import Client
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = _env()
    procs = []
    try:
        procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                                       "--port", str(port), "--no-dashboard"], env=env, start_new_session=True,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        for _ in range(2):
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                                           "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                           "--host", "127.0.0.1"],
                                          env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                                          stderr=subprocess.DEVNULL))
        with Client(address, timeout=60) as c:
            c.wait_for_workers(2, timeout=60)
            pids = set(c.run(os.getpid).values())
            victim = next(p for p in procs[1:] if p.pid in pids)
            out = tmp_path / "sweep"
            logs = [{"scenario": "circle", "seed": s, "overrides": {"duration_s": 120.0}} for s in (1, 2, 3, 4)]
            grid = {"alpha": [0.5, 1.0]}
            rows = out / "rows"

            def kill_when_started():
                _wait(lambda: rows.is_dir() and len(list(rows.glob("*.json"))) >= 1, 120, "a first row")
                os.killpg(victim.pid, signal.SIGKILL)

            import threading
            killer = threading.Thread(target=kill_when_started)
            killer.start()
            stats = {}
            frame = sweep.run(logs, grid, c, output=out, stats=stats, report=False)
            killer.join()
            assert victim.poll() is not None  # it really died mid-sweep
            assert len(frame) == 8 and frame["key"].is_unique and (frame["status"] == "ok").all()
            assert len(list(rows.glob("*.json"))) == 8
            assert stats["run"] == 8

            # a client killed part-way: what finished stays, the next run does only the rest
            out2 = tmp_path / "sweep2"
            seeds = "5-8"
            cmd = [sys.executable, "-m", "gridnav.cli", "sweep", "--scenario", "circle", "--seeds", seeds,
                   "--duration", "120", "--grid", "alpha=0.5,1", "-o", str(out2), "--scheduler", address, "-q"]
            client_proc = subprocess.Popen(cmd, env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                                           stderr=subprocess.DEVNULL)
            procs.append(client_proc)
            _wait(lambda: len(list((out2 / "rows").glob("*.json"))) >= 1 if (out2 / "rows").is_dir() else False,
                  120, "a first row of the killed client")
            os.killpg(client_proc.pid, signal.SIGKILL)
            client_proc.wait(10)
            kept = {p.name for p in (out2 / "rows").glob("*.json")}
            assert 1 <= len(kept)
            resumed = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
            assert resumed.returncode == 0, resumed.stderr
            skipped = int(resumed.stdout.split("tasks: ")[1].split(" finished before")[0])
            assert skipped >= len(kept) and f"{8 - skipped} run" in resumed.stdout
            table = pd.read_parquet(out2 / "results.parquet")
            assert len(table) == 8 and table["key"].is_unique
            assert kept <= {p.name for p in (out2 / "rows").glob("*.json")}
    finally:
        for p in reversed(procs):
            _stop(p)


def test_sweep_options_are_checked(tmp_path):
    with pytest.raises(ValueError, match="alpha"):
        sweep.expand_grid({"alpha": [1.0, -1.0]})
    with pytest.raises(ValueError, match="nosuch"):
        sweep.expand_grid({"nosuch": [1]})
    assert sweep.parse_seeds("1-3,7") == [1, 2, 3, 7]
    with pytest.raises(ValueError, match="--seeds"):
        sweep.parse_seeds("3-1")
    assert main(["sweep", "--scenario", "circle", "--grid", "alpha=0.5,-2", "-o", str(tmp_path / "x")]) == 2
    assert main(["sweep", "-o", str(tmp_path / "x")]) == 2
    (tmp_path / "y").mkdir()
    (tmp_path / "y" / "mine.txt").write_text("keep")
    assert main(["sweep", "--scenario", "circle", "-o", str(tmp_path / "y")]) == 2
    assert (tmp_path / "y" / "mine.txt").read_text() == "keep"


def test_tune_beats_the_defaults_on_held_out_simulated_logs(client, tmp_path):
    """The DVL's 0.5 deg mounting yaw error is the same in every simulated run: a heading offset
    tuned on some logs lowers the error on the logs held out, in every fold."""
    yaml = pytest.importorskip("yaml")
    pytest.importorskip("optuna")
    from gridnav import tune
    from gridnav.cli import _estimator_config, build_parser
    from gridnav.tomlfile import read_toml
    logs = [{"scenario": "lawnmower", "seed": s, "overrides": {"duration_s": 90.0}} for s in (1, 2, 3, 4)]
    out = tmp_path / "tune"
    doc = tune.run(logs, tune.parse_space(["heading_offset=-0.03:0.03"]), client, trials=5, folds=2,
                   params={"ekf": False}, output=out, seed=0)
    assert len(doc["folds"]) == 2
    for fold in doc["folds"]:
        assert set(fold["held_out"]).isdisjoint(fold["train"])
        assert fold["held_out_rmse_m"] < fold["defaults_held_out_rmse_m"], fold
        assert fold["train_rmse_m"] <= fold["defaults_train_rmse_m"]
    assert doc["best_rmse_m"] < doc["defaults_rmse_m"]
    best = doc["best"]["heading_offset"]
    assert 0.0 < best <= 0.03  # the mounting error is +0.5 deg
    node = yaml.safe_load((out / "best.yaml").read_text())
    assert node["estimator"] == {"ekf": False, "heading_offset": best}
    assert read_toml(out / "best.toml")["estimator"]["heading_offset"] == best
    args = build_parser().parse_args(["replay", "x.bag", "-o", "o", "--params-file", str(out / "best.toml")])
    assert _estimator_config(args).heading_offset == best and not _estimator_config(args).ekf
    assert "held-out: tuned" in (out / "report.md").read_text()
    with pytest.raises(ValueError, match="--range"):
        tune.parse_space(["alpha=2:1"])
    with pytest.raises(ValueError, match="--folds"):
        tune.run(logs[:2], {"heading_offset": (-0.01, 0.01)}, client, folds=3, output=tmp_path / "t2")


def test_sweep_file_groups_carry_their_reader_options_and_parameters(tmp_path):
    from gridnav.cli import _sweep_inputs, build_parser
    (tmp_path / "logs").mkdir()
    (tmp_path / "logs" / "a.bag").write_bytes(b"")
    (tmp_path / "sw.toml").write_text(
        '[grid]\nalpha = [0.5, 1]\n[params]\nfusion = false\n'
        '[[logs]]\npaths = ["logs/a.bag"]\nreader = {fix_period = 10, fix_topic = ["/usbl/pose"]}\n'
        'params = {fix_rejection_threshold = 5}\n'
        '[[scenarios]]\nname = "circle"\nseeds = "1-2"\nset = {duration_s = 20}\n')
    args = build_parser().parse_args(["sweep", "--config", str(tmp_path / "sw.toml"), "-o", "o", "--param",
                                      "sigma=0.2", "--grid", "tau=0.9,0.95"])
    specs, per_log, grid, fixed = _sweep_inputs(args)
    assert [s.name for s in specs] == ["a", "circle_seed1", "circle_seed2"]
    assert Path(specs[0].path) == tmp_path / "logs" / "a.bag"
    assert specs[0].reader == {"fix_period": 10, "fix_topic": ["/usbl/pose"]}
    assert per_log == [{"fix_rejection_threshold": 5}, {}, {}]
    assert [s.seed for s in specs[1:]] == [1, 2] and specs[1].overrides == {"duration_s": 20}
    assert grid == {"alpha": [0.5, 1], "tau": [0.9, 0.95]} and fixed == {"sigma": 0.2, "fusion": False}
    tasks = sweep.make_tasks(specs, grid, str(tmp_path / "rows"), None, fixed=fixed, fixed_by_log=per_log)
    assert len(tasks) == 12 and len({t.key for t in tasks}) == 12
    assert tasks[0].fixed == {"sigma": 0.2, "fusion": False, "fix_rejection_threshold": 5}
    (tmp_path / "bad.toml").write_text('[[logs]]\npaths = ["x"]\nfix_topc = 1\n')
    bad = build_parser().parse_args(["sweep", "--config", str(tmp_path / "bad.toml"), "-o", "o"])
    with pytest.raises(ValueError, match="fix_topc"):
        _sweep_inputs(bad)


def test_cache_tells_the_csv_runs_of_one_folder_apart(tmp_path):
    """Two CSV runs side by side share their folder's files but are two logs, two entries."""
    from gridnav.cli import _csv_mapping, _fix_options, _frames, read_log, reader_namespace
    for run, speed in (("a", 0.1), ("b", 0.3)):
        t = np.arange(0.0, 10.0, 0.2)
        np.savetxt(tmp_path / f"{run}_dvl.csv", np.c_[t, np.full_like(t, speed), 0 * t, 0 * t], delimiter=",",
                   header="time,vx,vy,vz", comments="")
        np.savetxt(tmp_path / f"{run}_ahrs.csv", np.c_[t, 0 * t], delimiter=",", header="time,yaw", comments="")
    args = reader_namespace({})
    cache = LogCache(tmp_path / "cache")
    got = {}
    for run in ("a", "b", "a"):
        path = tmp_path / f"{run}_dvl.csv"
        log, outcome = read_log(args, path, EstimatorConfig(), _frames(args), _csv_mapping(args), _fix_options(args),
                                cache)
        got.setdefault(run, []).append((outcome, float(log.dvl.v_body[0, 0])))
    assert got["a"] == [("miss", 0.1), ("hit", 0.1)] and got["b"] == [("miss", 0.3)]
