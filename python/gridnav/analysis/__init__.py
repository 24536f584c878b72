"""Analysis tools of grid-cell studies: rate maps, spatial autocorrelograms, gridness, spacing,
orientation, and recording cells' activity along a trajectory or a finished run.

Every function takes a trajectory (positions (n, 2), world ENU metres) and the activity of cells
over time ((n,) or (n, K)), however many modules or networks produced it::

    from gridnav.analysis import rate_map, autocorrelogram, grid_score
    m = rate_map(position, activity, dt, bin_size=0.05, smoothing=0.05)   # RateMap, NaN = unvisited
    ac = autocorrelogram(m.cell(0))                                      # Autocorrelogram
    s = grid_score(ac)       # s.gridness, s.spacing_m, s.orientation_rad, s.peaks (m)

Modules: :mod:`.ratemap` (rate maps, autocorrelograms), :mod:`.gridness` (score, spacing,
orientation; the procedure is documented there), :mod:`.recording` (random walk, recording a
PathIntegrator or every module of a GridModules, replaying a RunResult), :mod:`.figures` (PNG
figures), :mod:`.cellmaps` (maps, scores, figures and JSON of recorded cells of one or several
modules, for ``gridnav ratemap``), :mod:`.demo` (the demo's rate-map figures).
"""
from .gridness import ROTATIONS_DEG, GridScore, grid_orientation, grid_score, grid_spacing, gridness
from .ratemap import Autocorrelogram, RateMap, autocorrelogram, rate_map
from .recording import (ActivityRecord, parse_cells, parse_modules, random_walk, record_integrator, record_modules,
                        replay_run, spread_cells)

__all__ = [
    "ActivityRecord", "Autocorrelogram", "GridScore", "RateMap", "ROTATIONS_DEG", "autocorrelogram",
    "grid_orientation", "grid_score", "grid_spacing", "gridness", "parse_cells", "parse_modules",
    "random_walk", "rate_map", "record_integrator", "record_modules", "replay_run", "spread_cells",
]
