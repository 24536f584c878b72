"""TUM trajectories (gridnav.io.tum, --tum): the format, what replay and simulate write, and evo."""
import json
import math
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from gridnav import cli
from gridnav.io import read_bag, write_bag
from gridnav.io.bag_writer import write_rosbag2
from gridnav.io.tum import read_tum, write_tum, yaw_to_quaternion
from gridnav.sim import load_scenario, simulate

FAST = ["-q", "--param", "settle_steps=50"]
ESTIMATORS = ("grid", "ekf", "dead_reckoning")


# --- the format ---------------------------------------------------------------------------------

def test_write_and_read_back(tmp_path):
    t = np.array([0.0, 0.1, 0.2, 0.3, 1745022366.123456789])
    xyz = np.array([[1.0, 2.0, -0.5], [np.nan, 0, 0], [3.0, 4.0, 0.25], [5, 6, 7], [1e-9, -2e-9, 0]])
    yaw = np.array([0.0, 1.0, math.pi / 2, np.nan, -3.0])
    path, left_out = write_tum(tmp_path / "a.tum", t, xyz, yaw_to_quaternion(yaw), comment="two\nlines")
    assert left_out == 1
    lines = Path(path).read_text().splitlines()
    assert lines[:2] == ["# two", "# lines"] and len(lines) == 6
    assert lines[2] == ("0.000000000 1.000000000 2.000000000 -0.500000000 "
                        "0.000000000000 0.000000000000 0.000000000000 1.000000000000")
    tt, pp, qq = read_tum(path)
    keep = [0, 2, 3, 4]
    np.testing.assert_allclose(tt, t[keep], rtol=0, atol=5e-7)     # ns in the file; a double at 1.7e9 s
    np.testing.assert_allclose(pp, xyz[keep], rtol=0, atol=5e-10)
    np.testing.assert_allclose(qq[1], [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)], atol=1e-12)
    np.testing.assert_allclose(qq[2], [0, 0, 0, 1])                 # no heading: identity
    assert np.allclose(2 * np.arctan2(qq[:, 2], qq[:, 3])[[0, 1, 3]], yaw[[0, 2, 4]], atol=1e-11)
    path2, _ = write_tum(tmp_path / "b.tum", t[:2], xyz[:2, :2])   # 2-D positions: z = 0, identity
    assert read_tum(path2)[1].tolist() == [[1.0, 2.0, 0.0]]


def test_a_bad_row_is_named(tmp_path):
    path = tmp_path / "bad.tum"
    path.write_text("# ok\n0 1 2 3 0 0 0 1\n\n0.1 1 2 3 0 0 1\n")
    with pytest.raises(ValueError, match=r"bad.tum: line 4: a TUM row is 8 numbers"):
        read_tum(path)


# --- what the commands write --------------------------------------------------------------------

@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "out"
    assert cli.main(["simulate", "circle", "--duration", "30", "--seed", "3", "-o", str(out), "--tum"] + FAST) == 0
    return out


def test_simulate_tum_files_are_the_trajectories(simulated):
    names = sorted(p.name for p in simulated.glob("*.tum"))
    assert names == ["dead_reckoning.tum", "ekf.tum", "grid.tum", "reference.tum"]
    traj = np.loadtxt(simulated / "trajectory.csv", delimiter=",", skiprows=1)
    for key, col in (("grid", 1), ("ekf", 3), ("dead_reckoning", 5)):
        t, xyz, q = read_tum(simulated / f"{key}.tum")
        np.testing.assert_allclose(t, traj[:, 0], atol=1e-9)
        np.testing.assert_allclose(xyz[:, :2], traj[:, col:col + 2], atol=1e-9)
        assert np.all(np.abs(xyz[:, 2]) < 0.05)                    # the run's z, from 0
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-11)
        assert np.all(q[:, :2] == 0)                                # yaw only
    log = simulate(load_scenario("circle", {"duration_s": 30}), seed=3)
    t, xyz, q = read_tum(simulated / "reference.tum")
    np.testing.assert_allclose(t, log.truth.t, atol=1e-9)
    np.testing.assert_allclose(xyz[:, :2], log.truth.xy, atol=1e-9)
    np.testing.assert_allclose(xyz[:, 2], log.truth.z, atol=1e-9)   # the scenario's depth
    yaw = 2 * np.arctan2(q[:, 2], q[:, 3])
    assert np.allclose(np.angle(np.exp(1j * (yaw - log.truth.yaw))), 0, atol=1e-9)
    assert "grid.tum" in (simulated / "report.md").read_text()


def test_replay_tum_of_bags_with_and_without_ekf(tmp_path):
    log = simulate(load_scenario("circle", {"duration_s": 12}), seed=5)
    one = write_bag(log, tmp_path / "in" / "one.bag")
    two = write_rosbag2(log, tmp_path / "in" / "two")
    out = tmp_path / "out"
    assert cli.main(["replay", str(one), "-o", str(out), "--tum"] + FAST) == 0
    assert sorted(p.name for p in out.glob("*.tum")) == [
        "dead_reckoning.tum", "ekf.tum", "grid.tum", "reference.tum"]
    ref_t, ref_xyz, _ = read_tum(out / "reference.tum")
    bag_truth = read_bag(one).truth
    np.testing.assert_allclose(ref_xyz[:, :2], bag_truth.xy, atol=1e-9)
    assert np.all(ref_xyz[:, 2] == 0)       # the bag reader keeps no reference z: written 0
    assert cli.main(["replay", str(one), str(two), "-o", str(out), "--tum", "--no-ekf"] + FAST) == 0
    for run in ("one", "two"):
        assert sorted(p.name for p in (out / run).glob("*.tum")) == [
            "dead_reckoning.tum", "grid.tum", "reference.tum"]
    np.testing.assert_allclose(read_tum(out / "one" / "grid.tum")[1], read_tum(out / "two" / "grid.tum")[1],
                               atol=1e-9)
    assert cli.main(["replay", str(one), "-o", str(out)] + FAST) == 0   # without --tum: none
    assert not list(out.glob("*.tum"))


# --- evo ----------------------------------------------------------------------------------------

def _evo(tool: str):
    here = Path(sys.executable).parent / tool
    exe = str(here) if here.exists() else shutil.which(tool)
    if exe is None:
        pytest.skip(f"{tool} not found: evo is not installed (scripts/setup.sh installs it with "
                    "`pip install evo`)")
    return exe


def _run_evo(tool, args, cwd, home):
    env = dict(os.environ, HOME=str(home), MPLBACKEND="Agg")   # evo keeps its settings in ~/.evo
    proc = subprocess.run([_evo(tool), *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)
    if proc.returncode != 0 and "No module named" in proc.stderr:
        pytest.skip(f"{tool} is installed but cannot run here: {proc.stderr.strip()[-300:]}")
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return proc


def _evo_stats(tool, args, cwd, home):
    zip_path = Path(home) / f"{tool}_{len(list(Path(home).glob('*.zip')))}.zip"
    _run_evo(tool, [*args, "--save_results", str(zip_path), "--no_warnings"], cwd, home)
    with zipfile.ZipFile(zip_path) as z:
        return json.loads(z.read("stats.json")), np.load(z.open("timestamps.npy"))


def test_evo_ape_agrees_with_the_metrics(simulated, tmp_path):
    """evo_ape tum reference.tum <estimator>.tum, translation part, no alignment: its RMSE in the
    horizontal plane equals metrics.json's rmse_m (the stamps coincide, so evo's nearest-stamp
    association and gridnav's interpolated reference pick the same reference samples); the 3-D
    RMSE adds the depth difference (the scenario runs at z = -0.5 m, the estimators start at 0)."""
    metrics = json.loads((simulated / "metrics.json").read_text())
    (entry,) = metrics.values()
    for key in ESTIMATORS:
        stats, stamps = _evo_stats("evo_ape", ["tum", "reference.tum", f"{key}.tum", "-r", "trans_part",
                                               "--project_to_plane", "xy"], simulated, tmp_path)
        assert abs(stats["rmse"] - entry[key]["rmse_m"]) < 1e-8, (key, stats["rmse"], entry[key]["rmse_m"])
        assert abs(stats["max"] - entry[key]["max_error_m"]) < 1e-8
        t, est, _ = read_tum(simulated / f"{key}.tum")
        assert len(stamps) == len(t)
        stats3, _ = _evo_stats("evo_ape", ["tum", "reference.tum", f"{key}.tum", "-r", "trans_part"],
                               simulated, tmp_path)
        ref_t, ref, _ = read_tum(simulated / "reference.tum")
        dz = est[:, 2] - np.interp(t, ref_t, ref[:, 2])
        expected = math.sqrt(entry[key]["rmse_m"] ** 2 + float(np.mean(dz ** 2)))
        assert abs(stats3["rmse"] - expected) < 1e-8
    proc = _run_evo("evo_rpe", ["tum", "reference.tum", "grid.tum", "-r", "trans_part", "--delta", "1",
                                "--delta_unit", "m", "--no_warnings"], simulated, tmp_path)
    assert "rmse" in proc.stdout
