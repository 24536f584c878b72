"""Rate maps of the cells of several grid modules (issue 11, item 4): record_modules, replay_run(module=),
gridnav ratemap --param modules=M [--module ...], the demo's modules figure."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gridnav import analysis as ga
from gridnav import cli
from gridnav.pipeline import EstimatorConfig, run_log
from gridnav.sim import load_scenario, simulate

SIXTY = math.pi / 3
STEP = math.radians(7.0)  # EstimatorConfig.module_orientation_step's default


def mod60_distance(a, b):
    d = (a - b) % SIXTY
    return min(d, SIXTY - d)


@pytest.fixture(scope="module")
def module_walk():
    """Three modules of spacings 0.5, 0.71, 1.0 m (alpha = 2, ratio sqrt 2), beta = 0.3 rad, 16 x 16 sheets,
    driven along a 600 s random walk in a 4 x 4 m box; cells 0 and 100 of each."""
    _, pos, vel = ga.random_walk(600.0, 0.1, box=(0.0, 4.0, 0.0, 4.0), seed=2)
    config = EstimatorConfig(modules=3, alpha=2.0, beta=0.3, nx=16, ny=16, initial_position=tuple(pos[0]))
    records = ga.record_modules(config.make_modules(), vel, 0.1, [0, 100])
    return pos, records


def test_every_module_has_hexagonal_fields_of_its_own_spacing_and_orientation(module_walk):
    pos, records = module_walk
    assert [r.module for r in records] == [0, 1, 2]
    for m, record in enumerate(records):
        expected_spacing = 0.5 * math.sqrt(2.0) ** m       # 1 / alpha_m, alpha_m = alpha / ratio^m
        expected_orientation = -(0.3 + m * STEP)            # world fields turn by -beta_m
        assert record.input_spacing_m == pytest.approx(expected_spacing)
        assert mod60_distance(record.field_orientation_rad, expected_orientation) < 1e-12
        np.testing.assert_array_equal(record.flat_cells, m * 256 + np.array([0, 100]))
        assert np.max(np.abs(record.position - pos)) < 0.05   # each module follows the walk
        maps = ga.rate_map(record.position, record.activity, record.dt, bin_size=0.05, smoothing=0.05,
                           extent=(0.0, 4.0, 0.0, 4.0))
        for k in range(2):
            score = ga.grid_score(ga.autocorrelogram(maps.cell(k)))
            assert score.gridness > 0.8, (m, k, score.gridness)
            assert score.n_peaks == 6
            assert abs(score.spacing_m - expected_spacing) < 0.05 * expected_spacing, (m, score.spacing_m)
            assert mod60_distance(score.orientation_rad, expected_orientation) < math.radians(2), (m, score)
            if m:  # the modules differ by 7 deg: the measured orientation tells them apart
                assert mod60_distance(score.orientation_rad, -0.3) > math.radians(5)


def test_record_modules_chooses_modules_and_validates(module_walk):
    import gridnav
    g = gridnav.GridModules(spacings=[1.0, 2.0], nx=12, ny=12)
    (only,) = ga.record_modules(g, np.zeros((3, 2)), 0.1, [5], which=[1])
    assert only.module == 1 and only.flat_offset == 144 and only.activity.shape == (3, 1)
    with pytest.raises(ValueError, match=r"which: module must be an integer in \[0, 2\)"):
        ga.record_modules(g, np.zeros((3, 2)), 0.1, [5], which=[2])
    with pytest.raises(ValueError, match=r"cells must be in \[0, 144\)"):
        ga.record_modules(g, np.zeros((3, 2)), 0.1, [144])
    with pytest.raises(ValueError, match=r"--module: module 3 is outside \[0, 2\]"):
        ga.parse_modules("0,3", 3)


def test_replay_run_reads_the_recorded_cells_of_the_chosen_module():
    """An estimator run of three modules recording cells of each: replay_run(module=m) returns that module's
    columns, and each cell's strongest bin sits near a field centre its module's lattice predicts."""
    log = simulate(load_scenario("circle", {"duration_s": 60.0}), seed=1)
    cells = np.array([0, 17, 230])
    config = EstimatorConfig(modules=3, record_cells=[int(m * 900 + c) for m in range(3) for c in cells])
    result = run_log(log, config)
    for m in range(3):
        record = ga.replay_run(result, cells, module=m)
        assert record.module == m and record.gamma == pytest.approx(math.sqrt(2.0) ** m)
        np.testing.assert_array_equal(record.activity, result.cell_activity[:, 3 * m:3 * m + 3])
        maps = ga.rate_map(record.position, record.activity, record.dt, bin_size=0.05, smoothing=0.05)
        for k in range(len(cells)):
            rate = maps.rate[k]
            iy, ix = np.unravel_index(np.nanargmax(rate), rate.shape)
            peak = np.array([maps.x_centres[ix], maps.y_centres[iy]])
            centres = record.field_centres(k, maps.extent)
            # the circle crosses a field off its centre: within a fifth of the spacing (a wrong lattice: p ~ 0.15)
            assert np.min(np.hypot(*(centres - peak).T)) < 0.2 * record.gamma, (m, k)
    with pytest.raises(ValueError, match=r"module must be an integer in \[0, 3\)"):
        ga.replay_run(result, cells, module=3)
    with pytest.raises(ValueError, match="record_cells"):
        ga.replay_run(result, [5], module=1)     # cell 905 was not recorded


def test_ratemap_cli_with_several_modules(tmp_path, capsys):
    out = tmp_path / "rm"
    assert cli.main(["ratemap", "circle", "--duration", "40", "--seed", "2", "--param", "modules=3", "--cells", "0,17",
                     "--module", "0,2", "--bin-size", "0.1", "--smoothing", "0.1", "-o", str(out), "-q"]) == 0
    doc = json.loads((out / "scores.json").read_text())
    assert [(c["module"], c["cell"], c["flat_cell"]) for c in doc["cells"]] == [
        (0, 0, 0), (0, 17, 17), (2, 0, 1800), (2, 17, 1817)]
    for entry in doc["cells"]:
        m = entry["module"]
        assert entry["expected_spacing_m"] == pytest.approx(math.sqrt(2.0) ** m)
        assert entry["expected_orientation_deg"] == pytest.approx((-7.0 * m) % 60.0)
        assert {"spacing_error_pct", "orientation_error_deg", "gridness", "spacing_m"} <= set(entry)
        assert entry["figure"] == f"module{m}_cell_{entry['cell']}.png" and (out / entry["figure"]).is_file()
    assert [d["module"] for d in doc["modules"]] == [0, 2]
    assert sorted(doc["estimator"]["record_cells"]) == [0, 17, 1800, 1817]
    assert (out / "ratemaps.png").is_file()
    assert "module" in capsys.readouterr().out
    # Default: --n-cells cells from every module; more than six in all: one overview per module.
    out2 = tmp_path / "all"
    assert cli.main(["ratemap", "circle", "--duration", "20", "--param", "modules=3", "--n-cells", "3",
                     "-o", str(out2), "-q"]) == 0
    doc = json.loads((out2 / "scores.json").read_text())
    assert [c["module"] for c in doc["cells"]] == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert sorted(p.name for p in out2.glob("ratemaps*.png")) == [f"ratemaps_module{m}.png" for m in range(3)]


@pytest.mark.parametrize("argv, message", [
    (["--param", "modules=3", "--module", "3"], "--module: module 3 is outside [0, 2]"),
    (["--param", "modules=3", "--module", "one"], "--module: 'one' is not an integer module index; accepted: 0 .. 2"),
    (["--module", "1"], "--module: module 1 is outside [0, 0]"),
])
def test_ratemap_cli_rejects_a_bad_module(tmp_path, capsys, argv, message):
    assert cli.main(["ratemap", "circle", "--duration", "5", "-o", str(tmp_path / "x"), "-q"] + argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()   # rejected before any work


def test_demo_module_rate_maps(tmp_path):
    from gridnav.analysis.demo import write_demo_module_rate_maps
    files = write_demo_module_rate_maps(tmp_path, seed=1)
    assert sorted(f.rsplit("/", 1)[-1] for f in files) == ["modules_ratemaps.png", "modules_scores.json"]
    doc = json.loads((tmp_path / "ratemaps" / "modules_scores.json").read_text())
    assert [c["module"] for c in doc["cells"]] == [0, 0, 1, 1, 2, 2]
    for entry in doc["cells"]:
        assert entry["gridness"] > 0.8 and abs(entry["spacing_error_pct"]) < 5.0, entry
        assert abs(entry["orientation_error_deg"]) < 2.0
