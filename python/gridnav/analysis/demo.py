"""The demo's rate-map figures (called by :func:`gridnav.experiment.demo`).

* ``circle_ratemaps.png``: four cells along the demo's circle run. A 1.5 m circle crosses each
  cell's 1 m field lattice at a handful of places, so this shows where along the path the cells
  fire (and that it is where their place on the sheet predicts), not a grid: there are too few
  visited bins for an autocorrelogram or a gridness score.
* ``survey_ratemaps.png`` and ``survey_scores.json``: the same four cells on a short, dense
  lawnmower survey of a 5 x 5 m square (the built-in ``lawnmower`` with 25 lanes of 5 m, 0.2 m
  apart, at 0.4 m/s, :data:`SURVEY_OVERRIDES`, about 7 simulated minutes), which visits enough of
  the plane for autocorrelograms, gridness, spacing and orientation.

* ``modules_ratemaps.png`` and ``modules_scores.json`` (:func:`write_demo_module_rate_maps`):
  two cells of each of three grid modules (``EstimatorConfig(modules=3)``: spacings 1, 1.41 and
  2 m, orientations -0, -7 and -14 deg mod 60) along a 1000 s random walk in a 6 x 6 m box
  (:data:`MODULE_WALK`), fed straight to the modules (GridModules, no estimator): each module's
  own integrated position is the frame of its maps.

Maps are drawn over the grid-cell estimate's own positions: the frame in which the network's
fields are a lattice. Against the true path the same fields blur by the estimate's drift.
"""
from __future__ import annotations

from pathlib import Path
from typing import List, Sequence

import numpy as np

from .cellmaps import analyse_cells, write_cell_maps
from .figures import plot_cells
from .ratemap import rate_map
from .recording import random_walk, record_modules, replay_run, spread_cells

__all__ = ["SURVEY_OVERRIDES", "DEMO_CELLS", "MODULE_WALK", "DEMO_MODULES", "DEMO_MODULE_CELLS",
           "write_demo_rate_maps", "write_demo_module_rate_maps"]

#: The dense survey: lawnmower.toml with these overrides (``gridnav ratemap lawnmower --set ...``).
SURVEY_OVERRIDES = {"path.lane_length_m": 5.0, "path.lane_spacing_m": 0.2, "path.lanes": 25,
                    "path.speed_mps": 0.4, "controller.lookahead_m": 0.5, "controller.acceptance_radius_m": 0.15,
                    "disturbance.current_speed_mps": 0.0}
#: How many cells the demo maps (spread over the sheet, gridnav.analysis.spread_cells).
DEMO_CELLS = 4
_BIN_M = 0.05          # circle: bins and smoothing (m)
_SMOOTH_M = 0.05
_SURVEY_BIN_M = 0.1    # survey: lanes 0.2 m apart leave every other 0.05 m row of bins empty
_SURVEY_SMOOTH_M = 0.1
#: The modules' random walk: duration (s), step (s), box (xmin, xmax, ymin, ymax) m, seed offset.
MODULE_WALK = {"duration_s": 1000.0, "dt": 0.1, "box": (0.0, 6.0, 0.0, 6.0)}
#: Grid modules (EstimatorConfig.modules) and cells per module in the modules' figure.
DEMO_MODULES = 3
DEMO_MODULE_CELLS = 2
_MODULE_BIN_M = 0.1    # modules: bins and smoothing (m)
_MODULE_SMOOTH_M = 0.1


def write_demo_rate_maps(out_dir, runs: Sequence, seed: int = 1, show_progress: bool = False) -> List[str]:
    """Write the rate-map figures under out_dir/ratemaps; returns the files written.

    runs: the demo's RunOutputs (the one named "circle" is mapped, if present).
    """
    from ..experiment import evaluate
    from ..progress import ProgressBar
    from ..sim import load_scenario, simulate

    out = Path(out_dir) / "ratemaps"
    files: List[str] = []
    for run in runs:
        if run.name != "circle":
            continue
        config = run.result.config
        cells = spread_cells(config.nx, config.ny, DEMO_CELLS)
        record = replay_run(run.result, cells)
        tank = getattr(run, "tank", None)
        extent = tuple(tank) if tank is not None else None
        maps = rate_map(record.position, record.activity, record.dt, bin_size=_BIN_M, smoothing=_SMOOTH_M,
                        extent=extent)
        labels = [f"cell {int(c)} (ix {int(c) % config.nx}, iy {int(c) // config.nx})" for c in cells]
        centres = [record.field_centres(j, maps.extent) for j in range(len(cells))]
        files.append(plot_cells(out / "circle_ratemaps.png", maps, labels, title=(
            "circle: rate maps along the 1.5 m circle (grid-cell estimate's positions); orange +: field centres "
            "predicted from each cell's place on the sheet (1 m lattice)\n"
            "the circle samples a few fields per cell: too little of the plane for an autocorrelogram"),
            centres=centres, panel_in=3.2))
    scenario = load_scenario("lawnmower", SURVEY_OVERRIDES)
    log = simulate(scenario, seed=seed, progress=ProgressBar("simulate survey", show_progress))
    survey = evaluate(log, None, progress=ProgressBar("estimate survey", show_progress), n_snapshots=0)
    config = survey.result.config
    cells = spread_cells(config.nx, config.ny, DEMO_CELLS)
    record = replay_run(survey.result, cells)
    result = analyse_cells(record.position, record, bin_size=_SURVEY_BIN_M, smoothing=_SURVEY_SMOOTH_M)
    info = {"source": {"kind": "scenario", "scenario": "lawnmower", "overrides": SURVEY_OVERRIDES, "seed": seed,
                       "duration_s": float(record.t[-1] - record.t[0])},
            "positions": "grid-cell estimate (RunResult.grid_xy, replayed)",
            "parameters": {"cells_chosen": "gridnav.analysis.spread_cells"},
            "network": {"nx": config.nx, "ny": config.ny, "alpha": config.alpha, "beta": config.beta,
                        "field_spacing_m": record.gamma,
                        "field_orientation_rad": float((-config.beta) % (np.pi / 3))}}
    _, written = write_cell_maps(out, result, record, nx=config.nx, per_cell=False, info=info,
                                 json_name="survey_scores.json", overview_name="survey_ratemaps.png",
                                 title="dense 5 x 5 m lawnmower survey (lanes 0.2 m apart, 7 min): rate maps and "
                                       "autocorrelograms over the grid-cell estimate's positions (bins 0.1 m)")
    files += written
    return files


def write_demo_module_rate_maps(out_dir, seed: int = 1) -> List[str]:
    """Rate maps of DEMO_MODULE_CELLS cells of each of DEMO_MODULES grid modules, written under
    out_dir/ratemaps: modules_ratemaps.png and modules_scores.json; returns the files written.

    The modules are those of ``EstimatorConfig(modules=DEMO_MODULES)`` (30 x 30 sheets, spacing
    1/alpha_m = sqrt(2)^m m, orientation -beta_m = -m 7 deg mod 60), driven by a random walk
    (:data:`MODULE_WALK`, numpy seed `seed`) through :func:`record_modules`; each module's maps
    are drawn over its own integrated positions, bins and smoothing 0.1 m, over the box.
    """
    from ..pipeline import EstimatorConfig
    from .cellmaps import write_module_cell_maps

    box = MODULE_WALK["box"]
    _, path, velocity = random_walk(MODULE_WALK["duration_s"], MODULE_WALK["dt"], box=box, seed=seed)
    config = EstimatorConfig(modules=DEMO_MODULES, initial_position=tuple(path[0]))
    modules = config.make_modules()
    cells = spread_cells(config.nx, config.ny, DEMO_MODULE_CELLS)
    records = record_modules(modules, velocity, MODULE_WALK["dt"], cells)
    groups = [(analyse_cells(r.position, r, bin_size=_MODULE_BIN_M, smoothing=_MODULE_SMOOTH_M, extent=box), r)
              for r in records]
    info = {"source": {"kind": "random walk", "seed": seed, **MODULE_WALK,
                       "speed_mps": [0.2, 0.5], "fed_to": "gridnav.GridModules (EstimatorConfig.make_modules)"},
            "positions": "each module's own integrated position",
            "parameters": {"cells_chosen": "gridnav.analysis.spread_cells"},
            "modules": [{"module": r.module, "spacing_m": r.input_spacing_m, "beta_rad": r.beta,
                         "orientation_rad": r.field_orientation_rad, "first_flat_cell": r.flat_offset}
                        for r in records]}
    duration = MODULE_WALK["duration_s"]
    _, files = write_module_cell_maps(Path(out_dir) / "ratemaps", groups, nx=config.nx, per_cell=False, info=info,
                                      json_name="modules_scores.json", overview_name="modules_ratemaps.png",
                                      title=f"{DEMO_MODULES} grid modules, {DEMO_MODULE_CELLS} cells each: "
                                            f"{duration:.0f} s random walk in a {box[1] - box[0]:g} x "
                                            f"{box[3] - box[2]:g} m box (seed {seed}), each module's own positions, "
                                            f"bins {_MODULE_BIN_M:g} m")
    return files
