"""gridnav.analysis: rate maps, autocorrelograms, gridness, spacing and orientation; replaying a run.

The network tests drive a 16 x 16 sheet along a smooth random walk in a 6 m x 6 m box
(0.2-0.5 m/s, 10 Hz) and map a few of its cells: every cell's fields must form a hexagonal
lattice of spacing 1/alpha, oriented at -beta modulo 60 deg (the sheet sees the velocity rotated
by +beta, so the world fields turn by -beta).
"""
import json
import math

import numpy as np
import pytest
from matplotlib.image import imread
from scipy import ndimage

import gridnav
from gridnav import analysis as ga
from gridnav import cli
from gridnav.analysis.cellmaps import analyse_cells, write_cell_maps
from gridnav.analysis.figures import plot_cells
from gridnav.pipeline import EstimatorConfig, run_log
from gridnav.sim import load_scenario, simulate

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SIXTY = math.pi / 3


def read_png(path):
    with open(path, "rb") as fh:
        assert fh.read(8) == PNG_SIGNATURE
    image = imread(path)[..., :3]
    assert image.shape[0] > 200 and image.shape[1] > 300
    assert image.std() > 0.05, "image is (nearly) uniform"
    return image


def mod60_distance(a, b):
    """Distance between two angles (rad) modulo 60 deg, in [0, 30 deg]."""
    d = (a - b) % SIXTY
    return min(d, SIXTY - d)


def walk_record(alpha=1.0, beta=0.0, duration=1000.0, box=(0.0, 6.0, 0.0, 6.0), cells=(0, 100, 200), seed=2,
                n=16):
    _, pos, vel = ga.random_walk(duration, 0.1, box=box, seed=seed)
    net = gridnav.GridCellNetwork(n, n)
    integrator = gridnav.PathIntegrator(net, alpha=alpha, beta=beta)
    integrator.reset(pos[0])
    record = ga.record_integrator(integrator, vel, 0.1, list(cells))
    return pos, record


@pytest.fixture(scope="module")
def walks():
    """Random-walk recordings for beta = 0 and beta = 0.3 rad (alpha = 1: spacing 1 m)."""
    return {beta: walk_record(beta=beta) for beta in (0.0, 0.3)}


# --------------------------------------------------------------------------- the network's cells
@pytest.mark.parametrize("beta", [0.0, 0.3])
def test_network_cells_are_hexagonal_with_spacing_one_over_alpha(walks, beta):
    pos, record = walks[beta]
    assert np.max(np.abs(record.position - pos)) < 0.05  # the integrator follows the walk
    maps = ga.rate_map(record.position, record.activity, record.dt, bin_size=0.1, smoothing=0.1)
    assert maps.coverage > 0.5
    for k in range(len(record.cells)):
        score = ga.grid_score(ga.autocorrelogram(maps.cell(k)))
        assert score.gridness > 0.8, (record.cells[k], score)
        assert score.n_peaks == 6
        assert abs(score.spacing_m - 1.0) < 0.05, score.spacing_m
        dist = np.hypot(score.peaks[:, 0], score.peaks[:, 1])
        assert np.all(np.abs(dist - 1.0) < 0.05), dist          # all six at one distance
        angles = np.sort(np.arctan2(score.peaks[:, 1], score.peaks[:, 0]) % (2 * math.pi))
        gaps = np.diff(np.r_[angles, angles[0] + 2 * math.pi])
        assert np.all(np.abs(gaps - SIXTY) < math.radians(4)), np.degrees(gaps)   # 60 deg apart
        assert score.rotations[60] > 0.8 and score.rotations[120] > 0.8
        assert max(score.rotations[30], score.rotations[90], score.rotations[150]) < 0.0


@pytest.mark.parametrize("beta", [0.0, 0.3])
def test_orientation_is_minus_beta_modulo_60_degrees(walks, beta):
    _, record = walks[beta]
    maps = ga.rate_map(record.position, record.activity, record.dt, bin_size=0.1, smoothing=0.1)
    for k in range(len(record.cells)):
        orientation = ga.grid_orientation(ga.autocorrelogram(maps.cell(k)))
        assert 0.0 <= orientation < SIXTY
        assert mod60_distance(orientation, -beta) < math.radians(2), math.degrees(orientation)
        if beta:  # the sign is visible: +beta (17.2 deg) is 25 deg away from -beta (42.8 deg) mod 60
            assert mod60_distance(orientation, beta) > math.radians(20)


def test_spacing_follows_alpha():
    """alpha = 2 sheet units per metre: fields 0.5 m apart (a 3 m box, a shorter walk)."""
    _, record = walk_record(alpha=2.0, duration=400.0, box=(0.0, 3.0, 0.0, 3.0), cells=(37,))
    maps = ga.rate_map(record.position, record.activity, record.dt, bin_size=0.05, smoothing=0.05)
    score = ga.grid_score(maps.cell(0))
    assert score.gridness > 0.8
    assert abs(score.spacing_m - 0.5) < 0.025


def test_fields_sit_where_the_cells_place_on_the_sheet_predicts(walks):
    pos, record = walks[0.3]
    maps = ga.rate_map(record.position, record.activity, record.dt, bin_size=0.05, smoothing=0.05)
    for k in range(len(record.cells)):
        rate = maps.rate[k]
        iy, ix = np.unravel_index(np.nanargmax(rate), rate.shape)
        peak = np.array([maps.x_centres[ix], maps.y_centres[iy]])
        centres = record.field_centres(k, maps.extent)
        assert 25 < len(centres) < 60  # ~ 36 m^2 / (sqrt(3)/2 m^2 per field)
        assert np.min(np.hypot(*(centres - peak).T)) < 0.08


# --------------------------------------------------------------------------- negative controls
def test_shuffled_activity_scores_low(walks):
    _, record = walks[0.0]
    shuffled = record.activity[np.random.default_rng(0).permutation(len(record.t))]
    maps = ga.rate_map(record.position, shuffled, record.dt, bin_size=0.1, smoothing=0.1)
    for k in range(len(record.cells)):
        assert ga.gridness(ga.autocorrelogram(maps.cell(k))) < 0.3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_map_scores_low(seed):
    noise = ndimage.gaussian_filter(np.random.default_rng(seed).normal(size=(60, 60)), 3)
    assert ga.gridness(ga.autocorrelogram(noise, 0.1)) < 0.3


@pytest.mark.parametrize("angle_deg", [0, 17, 45, 90])
def test_band_pattern_scores_low(walks, angle_deg):
    """A band (stripe) cell sampled along the same walk: periodic in one direction only."""
    _, record = walks[0.0]
    th = math.radians(angle_deg)
    activity = np.exp(2 * np.cos(2 * math.pi * (record.position @ [math.cos(th), math.sin(th)]) / 1.0))
    maps = ga.rate_map(record.position, activity, record.dt, bin_size=0.1, smoothing=0.1)
    assert ga.gridness(maps) < 0.3


def test_square_lattice_scores_negative():
    y, x = np.mgrid[0:80, 0:80] * 0.05
    square = np.cos(2 * math.pi * x) + np.cos(2 * math.pi * y)
    assert ga.gridness(ga.autocorrelogram(square, 0.05)) < -0.5


# --------------------------------------------------------------------------- synthetic grids
@pytest.mark.parametrize("phi_deg", [0.0, 12.0, 42.8, 59.0])
def test_ideal_hexagonal_pattern_spacing_and_orientation(phi_deg):
    """Three plane waves 60 deg apart: spacing 0.8 m, orientation phi (mod 60 deg)."""
    phi, spacing = math.radians(phi_deg), 0.8
    k = 4 * math.pi / (math.sqrt(3) * spacing)
    y, x = np.mgrid[0:100, 0:100] * 0.05
    pattern = sum(np.cos(k * (x * math.cos(a) + y * math.sin(a)))
                  for a in (phi + math.pi / 6 + j * SIXTY for j in range(3)))
    score = ga.grid_score(ga.autocorrelogram(pattern, 0.05))
    assert score.gridness > 1.0
    assert abs(score.spacing_m - spacing) < 0.01 * spacing
    assert mod60_distance(score.orientation_rad, phi) < math.radians(1)


def test_without_peaks_the_scores_are_nan():
    y, x = np.mgrid[0:40, 0:40] * 0.1
    single = np.exp(-((x - 2) ** 2 + (y - 2) ** 2) / 0.5 ** 2)
    score = ga.grid_score(ga.autocorrelogram(single, 0.1))
    assert score.n_peaks == 0 and math.isnan(score.gridness) and math.isnan(score.spacing_m)
    assert score.as_dict()["gridness"] is None


# --------------------------------------------------------------------------- rate maps
def test_rate_map_is_occupancy_normalized():
    # Two bins: 3 s at activity 1 and 1 s at activity 5 in the first, 2 s at 4 in the second.
    pos = np.array([[0.05, 0.05], [0.05, 0.05], [0.15, 0.05]])
    act = np.array([1.0, 5.0, 4.0])
    dt = np.array([3.0, 1.0, 2.0])
    m = ga.rate_map(pos, act, dt, bin_size=0.1, smoothing=0.0, extent=(0.0, 0.3, 0.0, 0.1))
    np.testing.assert_allclose(m.x_edges, [0.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(m.y_edges, [0.0, 0.1])
    assert m.rate.shape == (1, 3)
    assert m.rate[0, 0] == pytest.approx((3 * 1 + 1 * 5) / 4.0)
    assert m.rate[0, 1] == pytest.approx(4.0)
    assert math.isnan(m.rate[0, 2])                  # unvisited: NaN
    np.testing.assert_allclose(m.occupancy, [[4.0, 2.0, 0.0]])
    assert m.coverage == pytest.approx(2 / 3)


def test_smoothing_is_normalized_by_smoothed_occupancy():
    """A constant activity gives a constant map however uneven the sampling; unvisited bins stay NaN."""
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 2, (3000, 2)) ** 2 / 2     # dense near the origin, sparse far away
    m = ga.rate_map(pos, np.full(len(pos), 0.7), rng.uniform(0.05, 0.2, len(pos)), bin_size=0.1, smoothing=0.2)
    visited = m.visited
    assert 0.3 < visited.mean() < 1.0
    np.testing.assert_allclose(m.rate[visited], 0.7, rtol=1e-12)
    assert np.all(np.isnan(m.rate[~visited]))


def test_rate_map_of_several_cells_equals_each_cell_alone(walks):
    _, record = walks[0.0]
    both = ga.rate_map(record.position, record.activity, record.dt, bin_size=0.1, smoothing=0.1)
    assert both.rate.shape[0] == len(record.cells)
    for k in range(len(record.cells)):
        alone = ga.rate_map(record.position, record.activity[:, k], record.dt, bin_size=0.1, smoothing=0.1)
        np.testing.assert_array_equal(both.cell(k).rate, alone.rate)


def test_min_occupancy_and_samples_outside_the_extent():
    pos = np.array([[0.05, 0.05], [0.15, 0.05], [5.0, 5.0]])
    m = ga.rate_map(pos, [1.0, 2.0, 9.0], [0.5, 2.0, 1.0], bin_size=0.1, smoothing=0.0,
                    extent=(0.0, 0.2, 0.0, 0.1), min_occupancy=1.0)
    assert math.isnan(m.rate[0, 0]) and m.rate[0, 1] == 2.0
    assert m.occupancy.sum() == pytest.approx(2.5)  # the sample at (5, 5) lies outside


@pytest.mark.parametrize("kwargs, match", [
    ({"bin_size": 0.0}, "bin_size"), ({"bin_size": float("nan")}, "bin_size"),
    ({"smoothing": -0.1}, "smoothing"), ({"min_occupancy": -1}, "min_occupancy"),
    ({"extent": (1, 0, 0, 1)}, "extent"), ({"dt": [1.0]}, "dt"), ({"dt": -1.0}, "dt"),
])
def test_rate_map_rejects_bad_parameters(kwargs, match):
    pos = np.zeros((3, 2))
    args = {"dt": None, **kwargs}
    with pytest.raises(ValueError, match=match):
        ga.rate_map(pos, np.ones(3), **args)


def test_rate_map_rejects_bad_shapes():
    with pytest.raises(ValueError, match="position"):
        ga.rate_map(np.zeros((3, 3)), np.ones(3))
    with pytest.raises(ValueError, match="activity"):
        ga.rate_map(np.zeros((3, 2)), np.ones(4))
    with pytest.raises(ValueError, match="position"):
        ga.rate_map(np.array([[0.0, np.nan]]), np.ones(1))


# --------------------------------------------------------------------------- autocorrelogram
def test_autocorrelogram_is_pearson_over_overlapping_valid_bins():
    rng = np.random.default_rng(0)
    ny, nx = 7, 9
    x = rng.normal(size=(ny, nx))
    x[rng.random((ny, nx)) < 0.3] = np.nan
    ac = ga.autocorrelogram(x, 0.1, min_overlap=3)
    assert ac.r.shape == (2 * ny - 1, 2 * nx - 1) and ac.centre == (ny - 1, nx - 1)
    np.testing.assert_allclose(ac.lags_x[[0, -1]], [-(nx - 1) * 0.1, (nx - 1) * 0.1])
    for dy in range(-(ny - 1), ny):
        for dx in range(-(nx - 1), nx):
            a, b = [], []
            for i in range(max(0, -dy), min(ny, ny - dy)):
                for j in range(max(0, -dx), min(nx, nx - dx)):
                    if np.isfinite(x[i, j]) and np.isfinite(x[i + dy, j + dx]):
                        a.append(x[i, j])
                        b.append(x[i + dy, j + dx])
            got = ac.r[ny - 1 + dy, nx - 1 + dx]
            assert ac.overlap[ny - 1 + dy, nx - 1 + dx] == len(a)
            if len(a) >= 3 and np.std(a) > 0 and np.std(b) > 0:
                assert got == pytest.approx(np.corrcoef(a, b)[0, 1], abs=1e-12)
            else:
                assert math.isnan(got)
    np.testing.assert_allclose(ac.r, ac.r[::-1, ::-1], atol=1e-12, equal_nan=True)   # symmetric
    assert ac.r[ac.centre] == 1.0


def test_autocorrelogram_rejects_bad_input():
    with pytest.raises(ValueError, match="min_overlap"):
        ga.autocorrelogram(np.ones((4, 4)), min_overlap=1)
    with pytest.raises(ValueError, match="2-D"):
        ga.autocorrelogram(np.ones(4))
    with pytest.raises(ValueError, match="bin_size"):
        ga.autocorrelogram(np.ones((4, 4)), bin_size=-1)
    m = ga.rate_map(np.zeros((3, 2)), np.ones((3, 2)), bin_size=0.1)
    with pytest.raises(ValueError, match="single-cell"):
        ga.autocorrelogram(m)


def test_grid_score_rejects_bad_parameters():
    ac = ga.autocorrelogram(np.random.default_rng(0).normal(size=(10, 10)))
    with pytest.raises(ValueError, match="field_threshold"):
        ga.grid_score(ac, field_threshold=1.5)
    with pytest.raises(ValueError, match="n_peaks"):
        ga.grid_score(ac, n_peaks=2)
    with pytest.raises(ValueError, match="odd"):
        ga.grid_score(np.ones((4, 5)))


# --------------------------------------------------------------------------- recording a run
def _with_gap_and_invalid_streak(log):
    """The circle log with 7 s of DVL missing (a gap > max_gap_s) and 6 s of invalid pings."""
    d = log.dvl
    t0 = d.t[0]
    keep = ~((d.t > t0 + 20) & (d.t < t0 + 27))
    valid = d.valid[keep].copy()
    t = d.t[keep]
    valid[(t > t0 + 40) & (t < t0 + 46)] = False
    log.dvl = type(d)(t=t, v_body=d.v_body[keep], valid=valid, cov=d.cov[keep])
    return log


@pytest.mark.parametrize("case", ["rectangle_waves", "circle_gap"])
def test_replay_reproduces_the_estimators_network(case):
    if case == "circle_gap":
        log = _with_gap_and_invalid_streak(simulate(load_scenario("circle", {"duration_s": 70.0}), seed=1))
        config = EstimatorConfig(nx=20, ny=20, initial_position=(1.5, 0.0))
    else:
        log = simulate(load_scenario("rectangle_waves", {"duration_s": 60.0}), seed=1)
        config = EstimatorConfig(beta=0.3, alpha=1.3)
    run = run_log(log, config, n_snapshots=5)
    integrated = run.interval_dt > 0
    assert (~integrated[1:]).any() == (case == "circle_gap")   # intervals left out by gaps
    if case == "circle_gap":
        assert run.stats["dvl_gaps"] >= 2 and run.stats["dvl_invalid"] > 0
    else:
        assert run.stats["dvl_invalid"] > 0                    # held velocities over invalid pings
    n = config.nx * config.ny
    record = ga.replay_run(run, np.arange(n))
    assert np.max(np.abs(record.position - run.grid_xy)) < 1e-9
    # The whole network, at the estimator's snapshot times.
    for t_snap, grid in run.snapshots:
        k = int(np.searchsorted(run.t, t_snap))
        np.testing.assert_allclose(record.activity[k].reshape(config.ny, config.nx), grid, rtol=0, atol=1e-12)
    np.testing.assert_allclose(record.activity.sum(axis=1), 1.0, atol=1e-9)
    assert np.all(record.dt[~integrated] == 0)


def test_replay_uses_recorded_cells_when_fixes_moved_the_bump():
    """Place cells move the bump besides the velocities: a replay cannot follow, the recording can."""
    log = simulate(load_scenario("circle", {"duration_s": 40.0}), seed=1)
    t_fix = log.truth.t[::50][1:]
    xy = np.c_[np.interp(t_fix, log.truth.t, log.truth.xy[:, 0]), np.interp(t_fix, log.truth.t, log.truth.xy[:, 1])]
    log.fixes = gridnav.data.PositionFixes(t=t_fix, xyz=np.c_[xy + 0.3, np.full(len(t_fix), np.nan)],
                                           cov=np.tile(np.diag([0.04, 0.04, np.nan]), (len(t_fix), 1, 1)))
    run = run_log(log, EstimatorConfig(nx=20, ny=20), n_snapshots=3)
    assert run.stats["grid_fixes_accepted"] > 0
    with pytest.raises(ValueError, match="record_cells"):
        ga.replay_run(run, [0, 5])
    cells = np.arange(400)
    recorded = run_log(log, EstimatorConfig(nx=20, ny=20, record_cells=list(cells)), n_snapshots=3)
    record = ga.replay_run(recorded, [5, 17])
    np.testing.assert_array_equal(record.activity, recorded.cell_activity[:, [5, 17]])
    for t_snap, grid in recorded.snapshots:
        k = int(np.searchsorted(recorded.t, t_snap))
        np.testing.assert_allclose(recorded.cell_activity[k].reshape(20, 20), grid, rtol=0, atol=1e-15)


def test_record_integrator_and_cells_validate():
    integrator = gridnav.PathIntegrator(gridnav.GridCellNetwork(16, 16))
    with pytest.raises(ValueError, match="cells"):
        ga.record_integrator(integrator, np.zeros((3, 2)), 0.1, [256])
    with pytest.raises(ValueError, match="velocities"):
        ga.record_integrator(integrator, np.zeros((3, 3)), 0.1, [0])
    with pytest.raises(ValueError, match="dt"):
        ga.record_integrator(integrator, np.zeros((3, 2)), -0.1, [0])
    with pytest.raises(ValueError, match="speed_range"):
        ga.random_walk(10.0, speed_range=(0.5, 0.2))
    assert ga.parse_cells("0, 17,230", 256).tolist() == [0, 17, 230]
    with pytest.raises(ValueError, match="outside"):
        ga.parse_cells("0,999", 256)
    cells = ga.spread_cells(30, 30, 4)
    assert cells.tolist() == [7 * 30 + 7, 7 * 30 + 22, 22 * 30 + 7, 22 * 30 + 22]
    assert len(set(ga.spread_cells(4, 4, 16).tolist())) == 16


def test_random_walk_stays_in_its_box():
    t, pos, vel = ga.random_walk(300.0, 0.1, box=(-1.0, 2.0, 0.0, 3.0), seed=5)
    assert pos[:, 0].min() >= -1.0 and pos[:, 0].max() <= 2.0 and pos[:, 1].min() >= 0 and pos[:, 1].max() <= 3
    speed = np.hypot(*vel[1:].T)
    assert speed.min() >= 0.2 - 1e-9 and speed.max() <= 0.5 + 1e-9
    np.testing.assert_allclose(pos[0] + np.cumsum(vel * 0.1, axis=0), pos, atol=1e-9)
    assert t[-1] == pytest.approx(300.0)


# --------------------------------------------------------------------------- figures, CLI, demo
def test_figures_and_scores_json(walks, tmp_path):
    _, record = walks[0.3]
    result = analyse_cells(record.position, record, bin_size=0.1, smoothing=0.1)
    doc, files = write_cell_maps(tmp_path / "out", result, record, nx=16, title="walk")
    names = sorted(p.rsplit("/", 1)[-1] for p in files)
    assert names == ["cell_0.png", "cell_100.png", "cell_200.png", "ratemaps.png", "scores.json"]
    for f in files:
        if f.endswith(".png"):
            read_png(f)
    saved = json.loads((tmp_path / "out" / "scores.json").read_text())
    assert saved == json.loads(json.dumps(doc))
    assert saved["parameters"]["bin_size_m"] == 0.1 and saved["parameters"]["smoothing_m"] == 0.1
    for entry in saved["cells"]:
        assert entry["gridness"] > 0.8 and abs(entry["spacing_m"] - 1.0) < 0.05
        assert set(entry) >= {"cell", "ix", "iy", "gridness", "spacing_m", "orientation_rad", "n_peaks"}
    with pytest.raises(ValueError, match="labels"):
        plot_cells(tmp_path / "x.png", result.maps, ["a"])


def test_ratemap_cli_on_a_scenario(tmp_path, capsys):
    out = tmp_path / "rm"
    assert cli.main(["ratemap", "circle", "--duration", "40", "--seed", "2", "--cells", "0,17", "--bin-size", "0.1",
                     "--smoothing", "0.1", "-o", str(out), "-q"]) == 0
    doc = json.loads((out / "scores.json").read_text())
    assert [c["cell"] for c in doc["cells"]] == [0, 17]
    assert doc["source"]["scenario"] == "circle" and doc["source"]["seed"] == 2
    assert doc["parameters"]["bin_size_m"] == 0.1 and doc["positions"] == "grid"
    for name in ("cell_0.png", "cell_17.png", "ratemaps.png"):
        read_png(out / name)
    assert "gridness" in capsys.readouterr().out
    assert cli.main(["ratemap", "circle", "--duration", "20", "--n-cells", "1", "--positions", "truth",
                     "-o", str(tmp_path / "t"), "-q"]) == 0
    assert json.loads((tmp_path / "t" / "scores.json").read_text())["positions"] == "truth"


@pytest.mark.parametrize("argv, message", [
    (["--cells", "0,5000"], "outside"), (["--n-cells", "0"], "--n-cells"), (["--bin-size", "0"], "--bin-size"),
    (["--cells", "1", "--n-cells", "2"], "either"),
])
def test_ratemap_cli_rejects_bad_options(tmp_path, capsys, argv, message):
    assert cli.main(["ratemap", "circle", "--duration", "5", "-o", str(tmp_path), "-q"] + argv) == 2
    assert message in capsys.readouterr().err


def test_ratemap_cli_on_a_bag(tmp_path):
    from gridnav.io import write_bag
    log = simulate(load_scenario("circle", {"duration_s": 30.0}), seed=1)
    bag = tmp_path / "run1.bag"
    write_bag(log, bag)
    out = tmp_path / "rm"
    assert cli.main(["ratemap", str(bag), "--n-cells", "2", "-o", str(out), "-q"]) == 0
    doc = json.loads((out / "scores.json").read_text())
    assert doc["source"]["kind"] == "log" and doc["source"]["name"] == "run1" and len(doc["cells"]) == 2
    assert cli.main(["ratemap", str(bag), "--seed", "3", "-o", str(out), "-q"]) == 2   # scenario options


def test_demo_rate_maps(tmp_path):
    from gridnav.analysis.demo import write_demo_rate_maps
    from gridnav.experiment import evaluate
    run = evaluate(simulate(load_scenario("circle", {"duration_s": 40.0}), seed=1), n_snapshots=0)
    run.tank = (-3.0, 3.0, -2.0, 2.0)
    files = write_demo_rate_maps(tmp_path, [run], seed=1)
    names = sorted(f.rsplit("/", 1)[-1] for f in files)
    assert names == ["circle_ratemaps.png", "survey_ratemaps.png", "survey_scores.json"]
    for f in files:
        if f.endswith(".png"):
            read_png(f)
    doc = json.loads((tmp_path / "ratemaps" / "survey_scores.json").read_text())
    for entry in doc["cells"]:
        assert entry["gridness"] > 0.8 and abs(entry["spacing_m"] - 1.0) < 0.05
