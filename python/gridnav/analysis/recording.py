"""Record the activity of chosen cells along a trajectory or a finished estimator run.

* :func:`record_integrator`: drive a :class:`gridnav.PathIntegrator` with world velocities and
  record its positions and the activity of some cells after every update;
* :func:`replay_run`: the same for a :class:`gridnav.pipeline.RunResult`: a fresh integrator of
  the run's configuration receives the intervals the estimator reports it integrated, which
  reproduces the estimator's network exactly (or the run's recorded cells are used);
* :func:`record_modules`: the same for every module (or chosen ones) of a :class:`gridnav.GridModules`,
  one :class:`ActivityRecord` per module;
* :func:`random_walk`: a smooth random walk in a box, to map cells densely and cheaply;
* :func:`spread_cells`: cell indices spread evenly over the sheet.

Frames and units: world ENU, metres, seconds; cell indices are flat within a module's sheet,
iy * nx + ix; with several modules the estimator numbers them across modules, module m's cell j
being m nx ny + j (``ActivityRecord.flat_cells``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Sequence, Tuple, Union

import numpy as np

from .._core import GridModules, PathIntegrator

__all__ = ["ActivityRecord", "record_integrator", "record_modules", "replay_run", "random_walk", "spread_cells",
           "parse_cells", "parse_modules"]


@dataclass
class ActivityRecord:
    """Cells' activity along a trajectory.

    t: (n,) s; position: (n, 2) m, world ENU (the integrator's position after each sample);
    activity: (n, K), normalized network activity a of the K cells (the whole sheet sums to 1);
    dt: (n,) s, the time each sample stands for (the interval that ended at it; 0 where none
    was integrated); cells: (K,) flat indices iy * nx + ix.
    For :meth:`field_centres`: cell_xy (K, 2) the cells' sheet positions, origin (2,) m and
    phase0 (2,) sheet units the integrator's position and bump phase before the first sample,
    alpha (sheet units per m), beta (rad) and gamma (m per sheet unit) of the integrator.
    module: the index of the grid module the cells belong to (0 for a single network);
    flat_offset: the estimator's number of the module's first cell (m nx ny), so that
    flat_cells = flat_offset + cells.
    """

    t: np.ndarray
    position: np.ndarray
    activity: np.ndarray
    dt: np.ndarray
    cells: np.ndarray
    cell_xy: np.ndarray
    origin: np.ndarray
    phase0: np.ndarray
    alpha: float
    beta: float
    gamma: float
    module: int = 0
    flat_offset: int = 0

    @property
    def flat_cells(self) -> np.ndarray:
        """(K,) the cells' numbers across modules, m nx ny + j (EstimatorConfig.record_cells)."""
        return np.asarray(self.cells, dtype=np.int64) + int(self.flat_offset)

    @property
    def field_spacing_m(self) -> float:
        """Expected spacing of the cells' fields in the frame of ``position``, metres (gamma)."""
        return float(self.gamma)

    @property
    def input_spacing_m(self) -> float:
        """Expected spacing of the cells' fields in the frame of the input velocities, metres (1/alpha)."""
        return 1.0 / float(self.alpha)

    @property
    def field_orientation_rad(self) -> float:
        """Expected orientation of the fields, -beta modulo 60 deg, in [0, pi/3) rad CCW from east."""
        return float((-self.beta) % (math.pi / 3))

    def field_centres(self, k: int, extent: Sequence[float]) -> np.ndarray:
        """Where the k-th cell's firing fields should be, metres (world ENU), inside extent.

        The bump moves by alpha R(beta) v dt on the sheet (modulo its lattice a1 = (1, 0),
        a2 = (1/2, sqrt(3)/2)) and the integrator's position by gamma R(beta)^T times the bump's
        displacement. Cell k fires most when the bump covers it, so in the frame of
        ``position`` its fields are centred at x = origin + gamma R(beta)^T (c_k - phase0 + lambda)
        for every lattice vector lambda: a hexagonal lattice of spacing gamma metres (= 1/alpha,
        the spacing in the input's frame, by default), oriented at -beta (mod 60 deg).
        extent: (xmin, xmax, ymin, ymax) metres. Returns (m, 2) metres.
        """
        if not -len(self.cells) <= k < len(self.cells):
            raise ValueError(f"k must be in [0, {len(self.cells)}), got {k}")
        ext = np.asarray(extent, dtype=float)
        if ext.shape != (4,) or not np.all(np.isfinite(ext)) or ext[1] < ext[0] or ext[3] < ext[2]:
            raise ValueError(f"extent must be (xmin, xmax, ymin, ymax) metres, got {extent!r}")
        c, s = math.cos(self.beta), math.sin(self.beta)
        to_world = np.array([[c, s], [-s, c]]) * self.gamma  # gamma R(beta)^T
        corners = np.array([[ext[0], ext[2]], [ext[0], ext[3]], [ext[1], ext[2]], [ext[1], ext[3]]])
        reach = np.abs(corners - self.origin).max() / self.gamma + 2.0
        m = int(math.ceil(reach / (math.sqrt(3) / 2))) + 1
        n1, n2 = np.meshgrid(np.arange(-2 * m, 2 * m + 1), np.arange(-m, m + 1))
        lam = np.column_stack([n1.ravel() + 0.5 * n2.ravel(), math.sqrt(3) / 2 * n2.ravel()])
        sheet = self.cell_xy[k] - self.phase0 + lam
        world = self.origin + sheet @ to_world.T
        inside = ((world[:, 0] >= ext[0]) & (world[:, 0] <= ext[1]) & (world[:, 1] >= ext[2])
                  & (world[:, 1] <= ext[3]))
        return world[inside]


def _cells(cells, size: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(cells))
    if arr.ndim != 1 or len(arr) == 0 or not np.issubdtype(arr.dtype, np.integer):
        raise ValueError(f"cells must be a non-empty list of integer cell indices, got {cells!r}")
    if arr.min() < 0 or arr.max() >= size:
        raise ValueError(f"cells must be in [0, {size}) (flat index iy * nx + ix), got {arr.tolist()}")
    return arr.astype(np.int64)


def _velocities_and_dt(velocities, dt) -> Tuple[np.ndarray, np.ndarray]:
    """(v (n, 2) m/s, dt (n,) s) checked: finite, dt a scalar or one per row, >= 0."""
    v = np.asarray(velocities, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2:
        raise ValueError(f"velocities must have shape (n, 2) (m/s), got {v.shape}")
    n = len(v)
    d = np.broadcast_to(np.asarray(dt, dtype=float), (n,)) if np.ndim(dt) == 0 else np.asarray(dt, dtype=float)
    if d.shape != (n,):
        raise ValueError(f"dt must be a scalar or have shape ({n},) (s), got {np.shape(dt)}")
    if not (np.all(np.isfinite(d)) and np.all(d >= 0)):
        raise ValueError("dt must be finite and >= 0 (s)")
    if not np.all(np.isfinite(v)):
        raise ValueError("velocities must be finite")
    return v, np.array(d)


def _integrator_record(integrator: PathIntegrator, cells: np.ndarray, t, position, activity, dt, origin,
                       phase0, module: int = 0) -> ActivityRecord:
    """An ActivityRecord of `cells` of one module's integrator (its network's cell positions and
    gain); flat_offset = module * the sheet size."""
    net = integrator.network
    return ActivityRecord(t=t, position=position, activity=activity, dt=dt, cells=cells,
                          cell_xy=net.cell_positions[cells], origin=np.asarray(origin, dtype=float),
                          phase0=np.asarray(phase0, dtype=float), alpha=float(integrator.alpha),
                          beta=float(integrator.beta), gamma=float(integrator.gamma), module=int(module),
                          flat_offset=int(module) * int(net.size))


def record_integrator(integrator: PathIntegrator, velocities, dt, cells, t0: float = 0.0) -> ActivityRecord:
    """Update `integrator` with each world velocity and record after each update.

    velocities: (n, 2) m/s, world ENU; dt: (n,) or scalar, s >= 0 (dt = 0 leaves the network
    untouched, as PathIntegrator.update does); cells: flat indices in [0, N); t0: s, the time
    before the first sample. Returns an :class:`ActivityRecord` (t = t0 + cumsum(dt); position
    the integrator's position after each update, activity (n, K)). The integrator (and its
    network) is advanced.
    """
    v, d = _velocities_and_dt(velocities, dt)
    n = len(v)
    net = integrator.network
    idx = _cells(cells, net.size)
    origin, phase0 = np.array(integrator.position, dtype=float), np.array(integrator.phase, dtype=float)
    positions = np.empty((n, 2))
    activity = np.empty((n, len(idx)))
    update = integrator.update
    for k in range(n):
        positions[k] = update(v[k, 0], v[k, 1], d[k])
        activity[k] = net.activity[idx]
    return _integrator_record(integrator, idx, float(t0) + np.cumsum(d), positions, activity, d, origin, phase0)


def _module_indices(modules, n_modules: int, name: str = "modules") -> List[int]:
    """None -> all modules; an int or a sequence of ints, each in [0, n_modules), no repeats."""
    if modules is None:
        return list(range(n_modules))
    values = [modules] if isinstance(modules, (int, np.integer)) else list(modules)
    if not values:
        raise ValueError(f"{name} must name at least one module in [0, {n_modules})")
    for m in values:
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or not 0 <= m < n_modules:
            raise ValueError(f"{name}: module must be an integer in [0, {n_modules}) "
                             f"(the configuration has {n_modules} module(s)), got {m!r}")
    if len(set(values)) != len(values):
        raise ValueError(f"{name}: each module at most once, got {values}")
    return [int(m) for m in values]


def record_modules(modules: GridModules, velocities, dt, cells, *, which=None, t0: float = 0.0
                   ) -> List[ActivityRecord]:
    """Update every module of `modules` with each world velocity and record chosen cells of some.

    velocities: (n, 2) m/s, world ENU; dt: (n,) or scalar, s >= 0; cells: indices within a module's
    sheet, flat iy * nx + ix in [0, nx ny), the same cells of every module recorded; which: the
    modules recorded (an int or a sequence of indices in [0, modules.size); default all); t0: s.
    All modules are advanced together (GridModules.update), as the estimator steps them.
    Returns one :class:`ActivityRecord` per recorded module, in the order of `which`: its
    ``position`` (n, 2) m is that module's own integrated position (its PathIntegrator's, spacing
    gamma = 1/alpha_m), ``activity`` (n, K), ``module`` its index and ``flat_offset`` m nx ny.
    The modules (and their networks) are advanced.
    """
    v, d = _velocities_and_dt(velocities, dt)
    n = len(v)
    chosen = _module_indices(which, int(modules.size), "which")
    integrators = [modules.module(m) for m in chosen]
    networks = [i.network for i in integrators]
    idx = [_cells(cells, net.size) for net in networks]
    origins = [np.array(i.position, dtype=float) for i in integrators]
    phases0 = [np.array(i.phase, dtype=float) for i in integrators]
    positions = [np.empty((n, 2)) for _ in chosen]
    activity = [np.empty((n, len(c))) for c in idx]
    update = modules.update
    for k in range(n):
        update(v[k, 0], v[k, 1], d[k])
        for j, (integrator, net) in enumerate(zip(integrators, networks)):
            positions[j][k] = integrator.position
            activity[j][k] = net.activity[idx[j]]
    t = float(t0) + np.cumsum(d)
    return [_integrator_record(integrators[j], idx[j], t, positions[j], activity[j], d, origins[j], phases0[j], m)
            for j, m in enumerate(chosen)]


def replay_run(run, cells, config=None, *, module: int = 0) -> ActivityRecord:
    """Activity of `cells` at every output of a finished run, from a fresh network.

    run: a :class:`gridnav.pipeline.RunResult`; config: its EstimatorConfig (default run.config).
    A new PathIntegrator is built with ``config.make_integrator()`` (same network parameters and
    seed, same settling) and reset to ``config.initial_position``, as the estimator's grid-cell
    part is, and receives every interval the estimator integrated, as the estimator reports it
    (``run.interval_dt`` and ``run.interval_velocity``: the same velocity and dt that went to its
    network).  The network therefore goes through the estimator's states (the positions agree
    with run.grid_xy to better than 1e-9 m, tests/test_analysis.py).  A run whose grid-cell
    estimate took position fixes has had its bump moved by place cells as well: record it with
    ``EstimatorConfig(record_cells=...)`` instead (``run.cell_activity``), which this function
    then uses directly for the cells it holds.

    Several grid modules (``config.modules``): `cells` are indices within the sheet of module
    `module` (in [0, M)); the run must have recorded them, ``record_cells`` holding their flat
    numbers module * nx * ny + cell, because the estimator moves its modules to their decoded
    consensus (module_feedback) and by fixes, which no replay of velocities reproduces. The
    record's position is then the estimator's output (run.grid_xy, the decoded position), its
    geometry (phase0, alpha_m, beta_m, gamma_m = 1/alpha_m) that of the module
    (``config.make_modules()``), ``module`` and ``flat_offset`` set.

    Returns an :class:`ActivityRecord` (t = run.t; dt the integrated interval, 0 elsewhere).
    Raises ValueError if the run has no configuration or no interval record, or was
    recalibrated by fixes without recording the cells asked for, or (several modules) did not
    record them, or `module` is outside [0, M).
    """
    config = config if config is not None else run.config
    if config is None:
        raise ValueError("config is needed: run.config is None")
    t = np.asarray(run.t, dtype=float)
    n = len(t)
    if n == 0:
        raise ValueError("run has no outputs")
    specs = config.module_specs()
    if len(specs) > 1:
        return _replay_module(run, cells, config, module, len(specs))
    _module_indices(module, 1, "module")
    recorded = [int(c) for c in getattr(config, "record_cells", ())]
    wanted = _cells(cells, int(config.nx) * int(config.ny))
    stats = run.stats or {}
    moved_by_fixes = stats.get("grid_fixes_accepted", 0) + stats.get("grid_recoveries", 0) > 0
    if moved_by_fixes or (run.cell_activity is not None and set(wanted) <= set(recorded)):
        if not (run.cell_activity is not None and set(wanted) <= set(recorded)):
            raise ValueError("the run's grid-cell estimate took position fixes (place cells moved its bump): "
                             "replaying its velocities cannot reproduce it; run it with "
                             "EstimatorConfig(record_cells=[...]) covering the cells asked for")
        columns = [recorded.index(c) for c in wanted]
        integrator = config.make_integrator()
        return _integrator_record(integrator, wanted, t, np.asarray(run.grid_xy, float),
                                  run.cell_activity[:, columns], np.asarray(run.interval_dt, float),
                                  config.initial_position, np.array(integrator.phase, dtype=float))
    if run.interval_dt is None or run.interval_velocity is None:
        raise ValueError("run has no interval record (interval_dt, interval_velocity): it does not come from "
                         "gridnav.pipeline.run_log")
    integrator = config.make_integrator()
    integrator.reset(np.asarray(config.initial_position, dtype=float))
    record = record_integrator(integrator, run.interval_velocity, run.interval_dt, cells)
    record.t = t
    return record


def _replay_module(run, cells, config, module, n_modules: int) -> ActivityRecord:
    """replay_run for a configuration of several grid modules: the run's recorded cells."""
    m = _module_indices(module, n_modules, "module")[0]
    size = int(config.nx) * int(config.ny)
    wanted = _cells(cells, size)
    flat = wanted + m * size
    recorded = [int(c) for c in getattr(config, "record_cells", ())]
    if run.cell_activity is None or not set(flat.tolist()) <= set(recorded):
        raise ValueError(f"with {n_modules} grid modules the estimator re-anchors its modules to their decoded "
                         "position, which a replay of velocities cannot reproduce: run it with "
                         f"EstimatorConfig(record_cells=[...]) holding module {m}'s cells as m * nx * ny + j = "
                         f"{flat.tolist()}")
    columns = [recorded.index(int(c)) for c in flat]
    gm = config.make_modules()
    integrator = gm.module(m)
    return _integrator_record(integrator, wanted, np.asarray(run.t, dtype=float), np.asarray(run.grid_xy, dtype=float),
                              np.asarray(run.cell_activity, dtype=float)[:, columns],
                              np.asarray(run.interval_dt if run.interval_dt is not None
                                         else np.r_[0.0, np.diff(run.t)], dtype=float),
                              config.initial_position, np.array(integrator.phase, dtype=float), m)


def random_walk(duration_s: float, dt: float = 0.1, *, box: Sequence[float] = (0.0, 6.0, 0.0, 6.0),
                speed_range: Sequence[float] = (0.2, 0.5), turn_std: float = 1.0,
                seed: Union[int, None] = 0) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A smooth random walk inside a box, for dense, cheap maps of cells.

    duration_s > 0 s; dt > 0 s the step; box (xmin, xmax, ymin, ymax) metres, world ENU, each
    side > 0; speed_range (lo, hi) m/s, 0 < lo <= hi; turn_std >= 0 rad/sqrt(s), the heading's
    diffusion; seed: numpy seed. The speed wanders inside speed_range (an Ornstein-Uhlenbeck
    process, 5 s time constant); at a wall the heading turns back into the box (reflection).
    Starts at the box centre. Returns (t (n,) s, positions (n, 2) m, velocities (n, 2) m/s), with
    velocities[k] the constant velocity from positions[k-1] to positions[k] (positions[-1] is the
    start for k = 0, so velocities[0] = 0) -- the input to PathIntegrator.update(vx, vy, dt).
    """
    duration_s = float(duration_s)
    dt = float(dt)
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration_s must be finite and > 0 (s), got {duration_s!r}")
    if not (math.isfinite(dt) and 0 < dt <= duration_s):
        raise ValueError(f"dt must be finite, > 0 and <= duration_s (s), got {dt!r}")
    b = np.asarray(box, dtype=float)
    if b.shape != (4,) or not np.all(np.isfinite(b)) or b[1] <= b[0] or b[3] <= b[2]:
        raise ValueError(f"box must be (xmin, xmax, ymin, ymax) metres with xmax > xmin, ymax > ymin, got {box!r}")
    lo, hi = (float(s) for s in speed_range)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise ValueError(f"speed_range must be (lo, hi) m/s with 0 < lo <= hi, got {speed_range!r}")
    if not (math.isfinite(turn_std) and turn_std >= 0):
        raise ValueError(f"turn_std must be finite and >= 0 (rad/sqrt(s)), got {turn_std!r}")
    rng = np.random.default_rng(seed)
    n = int(round(duration_s / dt)) + 1
    pos = np.empty((n, 2))
    pos[0] = (0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]))
    heading = rng.uniform(-math.pi, math.pi)
    speed = 0.5 * (lo + hi)
    tau = 5.0
    turns = rng.normal(0.0, turn_std * math.sqrt(dt), n)
    kicks = rng.normal(0.0, 0.5 * (hi - lo) * math.sqrt(2 * dt / tau), n)
    margin = 1e-6
    for k in range(1, n):
        heading += turns[k]
        speed += (0.5 * (lo + hi) - speed) * dt / tau + kicks[k]
        speed = min(max(speed, lo), hi)
        step = speed * dt * np.array([math.cos(heading), math.sin(heading)])
        nxt = pos[k - 1] + step
        if nxt[0] < b[0] + margin or nxt[0] > b[1] - margin:
            step[0] = -step[0]
            heading = math.pi - heading
        if nxt[1] < b[2] + margin or nxt[1] > b[3] - margin:
            step[1] = -step[1]
            heading = -heading
        pos[k] = np.clip(pos[k - 1] + step, [b[0], b[2]], [b[1], b[3]])
    vel = np.zeros((n, 2))
    vel[1:] = np.diff(pos, axis=0) / dt
    return np.arange(n) * dt, pos, vel


def spread_cells(nx: int, ny: int, n: int) -> np.ndarray:
    """n flat cell indices (iy * nx + ix) spread over an nx x ny sheet, on a coarse regular grid.

    The sheet is divided into ceil(sqrt(n)) columns and ceil(n / columns) rows of blocks; the
    cell at the centre of each block is taken, row by row, the first n of them.
    """
    for name, v, lo in (("nx", nx, 1), ("ny", ny, 1)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= nx * ny:
        raise ValueError(f"n must be an integer in [1, {nx * ny}] (cells), got {n!r}")
    cols = int(math.ceil(math.sqrt(n)))
    rows = int(math.ceil(n / cols))
    out = []
    for r in range(rows):
        for c in range(cols):
            ix = min(nx - 1, int((c + 0.5) * nx / cols))
            iy = min(ny - 1, int((r + 0.5) * ny / rows))
            out.append(iy * nx + ix)
    cells = list(dict.fromkeys(out))[:n]
    k = 0
    while len(cells) < n:  # tiny sheets: fill with the remaining cells in order
        if k not in cells:
            cells.append(k)
        k += 1
    return np.array(cells, dtype=np.int64)


def parse_cells(text: str, size: int) -> np.ndarray:
    """'0,17,230' -> array([0, 17, 230]); each in [0, size). ValueError names the bad entry."""
    out = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            value = int(part)
        except ValueError:
            raise ValueError(f"cells: {part!r} is not an integer cell index (flat iy * nx + ix)") from None
        if not 0 <= value < size:
            raise ValueError(f"cells: {value} is outside [0, {size}) (flat index iy * nx + ix)")
        out.append(value)
    if not out:
        raise ValueError(f"cells: no cell index in {text!r}")
    return np.array(out, dtype=np.int64)


def parse_modules(text: str, n_modules: int, option: str = "--module") -> List[int]:
    """'0,2' -> [0, 2]; each an integer in [0, n_modules), no repeats. ValueError names `option`,
    the bad entry and the accepted range."""
    out = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            value = int(part)
        except ValueError:
            raise ValueError(f"{option}: {part!r} is not an integer module index; accepted: 0 .. {n_modules - 1} "
                             f"(the configuration has {n_modules} module(s))") from None
        if not 0 <= value < n_modules:
            raise ValueError(f"{option}: module {value} is outside [0, {n_modules - 1}] "
                             f"(the configuration has {n_modules} module(s); set more with --param modules=M)")
        if value in out:
            raise ValueError(f"{option}: module {value} is named twice")
        out.append(value)
    if not out:
        raise ValueError(f"{option}: no module index in {text!r}; accepted: 0 .. {n_modules - 1}")
    return out
