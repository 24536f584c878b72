"""Run grid cells, the EKF and dead reckoning on identical DVL + heading inputs.

The estimator lives in the C++ core (``gridnav::StreamingEstimator``, cpp/include/gridnav/estimator/);
this module configures it and replays logs through it.  One :class:`StreamingEstimator` serves
offline replay (:func:`run_log`, batch, in C++ without the GIL) and the live ROS node (per
message), so both give the same positions for the same messages whatever their interleaving:

* IMU samples are buffered; a DVL sample stamped t is processed once a heading sample stamped
  at or after t has arrived, with the heading interpolated on the circle between the two
  samples that bracket t.  Bounded latency: a DVL sample still waiting when a DVL sample
  ``max_latency_s`` newer arrives (the IMU stalled or lags) is dropped and counted, never
  integrated with an extrapolated heading.
* The EKF receives every IMU sample stamped at or before t (yaw, and yaw rate when present)
  before the DVL update at t, in stamp order.
* Between successive DVL samples the world velocity is integrated with the trapezoidal rule,
  dt/2 (R(psi_prev) v_prev + R(psi) v), headings interpolated at the two stamps.  An invalid
  sample's velocity is never used: the last valid velocity is held in its place for at most
  ``max_gap_s`` (default 5 s) after the last valid sample, as the EKF's constant-velocity
  prediction does; longer gaps are reported and not bridged.  Every processed DVL sample,
  valid or not, produces an output (``valid`` tells which).

Frames: world ENU, body FLU; headings in rad counter-clockwise from east.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from typing import Callable, List, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import DvlSample, Ekf, EstimateOutput, GridCellNetwork, ImuSample, PathIntegrator
from .data import SensorLog

__all__ = ["DvlSample", "EstimatorConfig", "EstimateOutput", "ImuSample", "StreamingEstimator", "RunResult",
           "run_log"]

#: run_log feeds the C++ estimator in about this many pieces when it reports progress.
_PROGRESS_CHUNKS = 20


@dataclass
class EstimatorConfig:
    """Every parameter of a run, with units.  Defaults follow the paper and robot_localization.

    Network (see gridnav.GridCellNetwork): nx, ny (cells), I, T, sigma (sheet units), tau,
    metric ("exact"|"guanella7"), method ("fft"|"dense"), seed.
    Integrator (see gridnav.PathIntegrator): alpha (sheet units per metre), beta (rad),
    gamma (m per sheet unit, None = 1/alpha), settle_steps (at least), settle_tolerance (sheet
    units per step: settling goes on until the bump stops creeping; 0 = exactly settle_steps),
    max_settle_steps, max_shift (sheet units).
    EKF: ekf (run it), process_noise_covariance / initial_estimate_covariance (6 diagonal
    entries or 6x6, state order x, y, yaw, vx, vy, vyaw; None = robot_localization template).
    Sensors: default_dvl_std (m/s, used when a sample has no usable covariance),
    default_yaw_std (rad, when the IMU reports no variance), default_yaw_rate_std (rad/s),
    use_yaw_rate (feed gyro to the EKF), max_speed_mps (m/s; faster DVL samples are implausible
    and treated as invalid).
    Uncertainty of the grid / dead-reckoning estimate: heading_bias_std (rad, a constant heading
    error: AHRS bias, DVL mounting yaw) and dvl_scale_std (relative DVL scale-factor error), on
    top of the white noise reported by the sensors.
    Timing: max_gap_s (s, the last valid DVL velocity is held for at most this long, over
    invalid pings and missing samples alike; beyond it the motion is unknown: a gap, over which
    every estimator holds its position and grows its covariance by (gap_speed_std tau)^2 per
    axis), gap_speed_std (m/s), max_imu_gap_s (s, no heading is
    interpolated across a longer IMU gap), max_latency_s (s of DVL stamps a sample may wait
    for heading; >= max_imu_gap_s).  initial_position (m, ENU).
    Grid modules (docs/model.md section 20): modules (1: the paper's single module, whose
    position is integrated; an integer M > 1: M modules of spacings (1/alpha) module_ratio^m and
    orientations beta + m module_orientation_step, m = 0 ... M-1; or a list of spacings in
    metres), each an nx x ny sheet; with several, the grid position is decoded from their phases
    alone (phase_tolerance: the largest phase residual in sheet units a decode may leave;
    decode_range_m: the side in metres of the square around initial_position searched when the
    track is lost) and, with module_feedback, every module is re-anchored to it when they
    disagree.  noise_std: neural noise on every module's activity, as a fraction of the mean
    activity per iteration (0: none), seeded by seed.  record_cells: flat cell indices whose
    activity every output carries (module m's cell j is m nx ny + j).
    """

    nx: int = 30
    ny: int = 30
    I: float = 0.3
    T: float = 0.05
    sigma: float = 0.24
    tau: float = 0.95
    metric: str = "exact"
    method: str = "fft"
    seed: int = 0
    alpha: float = 1.0
    beta: float = 0.0
    gamma: Optional[float] = None
    settle_steps: int = 300
    settle_tolerance: float = 1e-12
    max_settle_steps: int = 50000
    max_shift: float = 0.1
    ekf: bool = True
    process_noise_covariance: Optional[Sequence[float]] = None
    initial_estimate_covariance: Optional[Sequence[float]] = None
    default_dvl_std: float = 0.02
    default_yaw_std: float = math.radians(1.0)
    default_yaw_rate_std: float = math.radians(0.5)
    use_yaw_rate: bool = True
    heading_bias_std: float = math.radians(2.0)
    dvl_scale_std: float = 0.01
    max_speed_mps: float = 5.0
    max_gap_s: float = 5.0
    gap_speed_std: float = 0.5
    max_imu_gap_s: float = 0.5
    max_latency_s: float = 0.5
    initial_position: Sequence[float] = (0.0, 0.0)
    initial_position_std: float = 0.0
    initial_z: float = 0.0
    attitude: str = "auto"
    heading_offset: float = 0.0
    fix_rejection_threshold: float = 3.717
    fix_recovery_count: int = 5
    grid_process_noise: float = 0.05
    fix_delay_window_s: float = 3.0
    default_depth_std: float = 0.02
    depth_rejection_threshold: float = 5.0
    depth_recovery_count: int = 5
    fusion: bool = True
    heading_offset_std: float = math.radians(30.0)
    heading_offset_random_walk: float = math.radians(0.1)
    heading_offset_random_walk_max: float = math.radians(3.0)
    align: bool = True
    align_heading_std: float = math.radians(5.0)
    align_scale: bool = False
    dvl_scale_random_walk: float = 0.0
    record_cells: Sequence[int] = ()
    modules: Union[int, Sequence[float]] = 1
    module_ratio: float = math.sqrt(2.0)
    module_orientation_step: float = math.radians(7.0)
    phase_tolerance: float = 0.05
    decode_range_m: float = 500.0
    module_feedback: bool = True
    noise_std: float = 0.0

    def __post_init__(self) -> None:
        # Types first, every field (a str from a command line, a float where an int belongs,
        # 1 for a bool: gridnav.config_types), then the ranges, by the C++ core's own checks.
        from .config_types import check_field_type
        for f in fields(self):
            check_field_type(f.name, getattr(self, f.name))
        for name in ("default_dvl_std", "default_yaw_std", "default_yaw_rate_std", "max_gap_s", "gap_speed_std",
                     "max_imu_gap_s", "max_latency_s", "max_speed_mps", "fix_rejection_threshold",
                     "default_depth_std", "depth_rejection_threshold", "heading_offset_std"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("heading_bias_std", "dvl_scale_std", "initial_position_std", "fix_delay_window_s",
                     "grid_process_noise",
                     "heading_offset_random_walk", "dvl_scale_random_walk"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        if self.attitude not in ("auto", "yaw"):
            raise ValueError(f"attitude must be 'auto' (roll and pitch where the AHRS gives them) or 'yaw', "
                             f"got {self.attitude!r}")
        if self.max_latency_s < self.max_imu_gap_s:
            raise ValueError(f"max_latency_s ({self.max_latency_s} s) must be >= max_imu_gap_s "
                             f"({self.max_imu_gap_s} s): a DVL sample inside an accepted IMU gap must be "
                             "allowed to wait for the heading after it")
        if not (math.isfinite(self.module_ratio) and self.module_ratio > 1.0):
            raise ValueError(f"module_ratio must be a finite number > 1 (the spacing ratio of successive "
                             f"modules; Stensola et al. 2012: about 1.42), got {self.module_ratio!r}")
        if not math.isfinite(self.module_orientation_step):
            raise ValueError(f"module_orientation_step must be a finite number (rad), got "
                             f"{self.module_orientation_step!r}")
        pos = np.asarray(self.initial_position, dtype=float)
        if pos.shape != (2,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"initial_position must be 2 finite numbers (m), got {self.initial_position!r}")
        self.to_params().validate()  # every range, named as the core names it (ValueError)

    @classmethod
    def from_dict(cls, values: dict) -> "EstimatorConfig":
        """Build from a mapping (e.g. a YAML/TOML section); unknown keys are an error, and so is a
        value of the wrong type (see :data:`gridnav.config_types.FIELD_TYPES`) or outside its range."""
        from collections.abc import Mapping
        if not isinstance(values, Mapping):
            raise ValueError(f"estimator parameters must be a mapping of names to values, got {values!r}")
        allowed = {f.name for f in fields(cls)}
        unknown = sorted(str(k) for k in set(values) - allowed)
        if unknown:
            raise ValueError(f"unknown estimator parameter(s) {unknown}; allowed: {sorted(allowed)}")
        return cls(**values)

    def to_dict(self) -> dict:
        return asdict(self)

    def to_params(self) -> _core.EstimatorParams:
        """The C++ core's parameter object (same names); validated when an estimator is built."""
        params = _core.EstimatorParams()
        skip = {"modules", "module_ratio", "module_orientation_step", "noise_std"}
        for f in fields(self):
            if f.name in skip:
                continue
            value = getattr(self, f.name)
            setattr(params, f.name, [int(c) for c in value] if f.name == "record_cells" else value)
        params.noise_std = self.noise_std
        params.modules = self.module_specs()
        return params

    def module_specs(self) -> List[tuple]:
        """[(alpha, beta, nx, ny), ...] of the grid modules; [] for the single module."""
        if isinstance(self.modules, (int, np.integer)) and not isinstance(self.modules, bool):
            if self.modules == 1:
                return []
            spacings = [1.0 / self.alpha * self.module_ratio ** m for m in range(int(self.modules))]
        else:
            spacings = [float(s) for s in self.modules]
        return [(1.0 / s, self.beta + m * self.module_orientation_step, self.nx, self.ny)
                for m, s in enumerate(spacings)]

    def first_module_gain(self) -> tuple:
        """(alpha, beta) of module 0, the only one for modules == 1 or a one-spacing list (where
        alpha = 1 / that spacing, not the alpha field)."""
        specs = self.module_specs()
        return (specs[0][0], specs[0][1]) if specs else (self.alpha, self.beta)

    def make_integrator(self) -> PathIntegrator:
        """The integrator of module 0 as the estimator builds it (its gain: first_module_gain)."""
        network = GridCellNetwork(nx=self.nx, ny=self.ny, I=self.I, T=self.T, sigma=self.sigma, tau=self.tau,
                                  metric=self.metric, method=self.method, seed=self.seed)
        alpha, beta = self.first_module_gain()
        return PathIntegrator(network, alpha=alpha, beta=beta, gamma=self.gamma,
                              settle_steps=self.settle_steps, max_shift=self.max_shift,
                              settle_tolerance=self.settle_tolerance, max_settle_steps=self.max_settle_steps)

    def make_modules(self) -> "_core.GridModules":
        """A :class:`gridnav.GridModules` of this configuration's grid modules (module_specs; the single
        module when modules == 1), anchored at initial_position: the estimator's modules as they
        are before the first sample (same spacings, orientations, sheets, seeds seed + m, settling,
        noise).  GridModules has no metric, method or max_settle_steps: those are the defaults."""
        specs = self.module_specs() or [(self.alpha, self.beta, self.nx, self.ny)]
        return _core.GridModules(spacings=[1.0 / s[0] for s in specs], beta=self.beta,
                                 orientation_step=self.module_orientation_step, nx=self.nx, ny=self.ny, I=self.I,
                                 T=self.T, sigma=self.sigma, tau=self.tau, noise_std=self.noise_std, seed=self.seed,
                                 settle_steps=self.settle_steps, settle_tolerance=self.settle_tolerance,
                                 max_shift=self.max_shift, phase_tolerance=self.phase_tolerance,
                                 decode_range_m=self.decode_range_m,
                                 position=np.asarray(self.initial_position, dtype=float))

    def make_ekf(self) -> Ekf:
        return Ekf(process_noise_covariance=self.process_noise_covariance,
                   initial_estimate_covariance=self.initial_estimate_covariance)


class StreamingEstimator(_core.StreamingEstimator):
    """Feed IMU and DVL samples in any interleaving; poll outputs (one per processed DVL sample).

    The C++ ``gridnav::StreamingEstimator`` configured from an :class:`EstimatorConfig`.  Each
    sensor's samples should come in stamp order; a late one is sorted back in while the samples
    around it are still waiting, and dropped (counted) once a newer one was processed.

    Per message: ``add_imu(t, yaw, yaw_rate, yaw_var, yaw_rate_var)`` or ``add_imu(ImuSample)``,
    ``add_dvl(t, v_body (3,), valid, cov (3, 3) or None)`` or ``add_dvl(DvlSample)``, then
    ``poll()`` -> [EstimateOutput]; ``flush()`` at the end.  Batch: ``run(...)`` (see
    :func:`run_log`).  ``stats`` is a dict of the counters plus ``gaps``.

    >>> est = StreamingEstimator(EstimatorConfig())
    >>> est.add_imu(0.0, yaw=0.0); est.add_dvl(0.05, [0.2, 0.0, 0.0], True)
    >>> est.add_imu(0.1, yaw=0.0); outputs = est.poll()
    """

    def __init__(self, config: Optional[EstimatorConfig] = None,
                 on_output: Optional[Callable[[EstimateOutput], None]] = None) -> None:
        self.config = config or EstimatorConfig()
        super().__init__(self.config.to_params())
        if on_output is not None:
            self._delivered: List[EstimateOutput] = []
            self._on_output = on_output
            # Only an estimator with a callback pays for the extra Python call per message.
            self.add_imu = self._add_imu_and_deliver
            self.add_dvl = self._add_dvl_and_deliver
            self.poll = self._poll_delivered
            self.flush = self._flush_delivered

    def __repr__(self) -> str:
        x, y = self.grid_position
        c = self.counters
        return (f"StreamingEstimator(dvl processed={c.dvl_processed}, pending={self.pending_count}, "
                f"grid=({x:.3f}, {y:.3f}) m, ekf={'on' if self.config.ekf else 'off'})")

    @property
    def stats(self) -> dict:
        """Counters by name (see gridnav._core.EstimatorCounters) plus ``gaps``: [(t_last_valid, t)]."""
        stats = self.counters.as_dict()
        stats["gaps"] = self.gaps
        return stats

    # With an on_output callback: outputs are handed over as they are produced.
    def _deliver(self, new: List[EstimateOutput]) -> None:
        for out in new:
            self._delivered.append(out)
            self._on_output(out)

    def _add_imu_and_deliver(self, *args, **kwargs) -> None:
        _core.StreamingEstimator.add_imu(self, *args, **kwargs)
        self._deliver(_core.StreamingEstimator.poll(self))

    def _add_dvl_and_deliver(self, *args, **kwargs) -> None:
        _core.StreamingEstimator.add_dvl(self, *args, **kwargs)
        self._deliver(_core.StreamingEstimator.poll(self))

    def _poll_delivered(self) -> List[EstimateOutput]:
        out, self._delivered = self._delivered, []
        return out

    def _flush_delivered(self) -> List[EstimateOutput]:
        self._deliver(_core.StreamingEstimator.flush(self))
        return self._poll_delivered()


@dataclass
class RunResult:
    """Arrays over the DVL samples that produced an output (n of them).

    t (n,) s; valid (n,) bool; heading (n,) rad; grid_xy, ekf_xy, dr_xy (n, 2) m (ekf_xy NaN
    when the EKF is off); grid_cov (n, 2, 2) m^2, the covariance published with the grid
    estimate; ekf_yaw (n,); snapshots: list of (t, (ny, nx) activity); stats: the
    estimator's counters plus the reader's report.  ekf_state (n, 6) and ekf_cov (n, 6, 6)
    (None when the EKF is off), heading_var (n,) rad^2, v_body (n, 3) m/s and dvl_cov
    (n, 3, 3) (m/s)^2: everything the node publishes for the same samples; in_gap (n,) bool:
    the rows inside a DVL gap (positions held, covariances growing).  dr_cov (n, 2, 2) m^2
    (dead reckoning's; grid_cov is the grid estimate's, reduced by the fixes it took); z, z_var
    (n,) m, m^2 (up); fusion_xy (n, 2), fusion_cov (n, 2, 2), heading_offset, heading_offset_var
    (rad, rad^2), dvl_scale, dvl_scale_var: the grid-Kalman fusion (None when it is off);
    revision (n,); fixes: a dict of arrays over the fixes fed (t, x, y, z, source, grid, ekf,
    fusion: gridnav.FixDecision codes; *_mahalanobis; late; revision); interval_dt (n,) s and
    interval_velocity (n, 2) m/s: the interval each sample closed, as integrated (0 where
    nothing was); cell_activity (n, K): the activity of config.record_cells after each sample;
    phase_residual (n,) sheet units: with several grid modules, how consistent their phases were.
    smoothed_xy (n, 2) m, smoothed_cov (n, 2, 2) m^2, smoothed_heading_offset (n,) rad: the
    fixed-interval RTS smoother over the fusion's history (run_log(smooth=True); None otherwise;
    gridnav.smoother).
    """

    name: str
    t: np.ndarray
    valid: np.ndarray
    heading: np.ndarray
    grid_xy: np.ndarray
    ekf_xy: np.ndarray
    dr_xy: np.ndarray
    ekf_yaw: np.ndarray
    grid_cov: np.ndarray
    snapshots: list = field(default_factory=list)
    stats: dict = field(default_factory=dict)
    config: Optional[EstimatorConfig] = None
    ekf_state: Optional[np.ndarray] = None
    ekf_cov: Optional[np.ndarray] = None
    heading_var: Optional[np.ndarray] = None
    v_body: Optional[np.ndarray] = None
    dvl_cov: Optional[np.ndarray] = None
    in_gap: Optional[np.ndarray] = None
    dr_cov: Optional[np.ndarray] = None
    z: Optional[np.ndarray] = None
    z_var: Optional[np.ndarray] = None
    fusion_xy: Optional[np.ndarray] = None
    fusion_cov: Optional[np.ndarray] = None
    heading_offset: Optional[np.ndarray] = None
    heading_offset_var: Optional[np.ndarray] = None
    dvl_scale: Optional[np.ndarray] = None
    dvl_scale_var: Optional[np.ndarray] = None
    revision: Optional[np.ndarray] = None
    fixes: Optional[dict] = None
    interval_dt: Optional[np.ndarray] = None
    interval_velocity: Optional[np.ndarray] = None
    cell_activity: Optional[np.ndarray] = None
    phase_residual: Optional[np.ndarray] = None
    smoothed_xy: Optional[np.ndarray] = None
    smoothed_cov: Optional[np.ndarray] = None
    smoothed_heading_offset: Optional[np.ndarray] = None

    def __repr__(self) -> str:
        stats = {k: v for k, v in self.stats.items() if k != "gaps"}
        return f"RunResult({self.name!r}, {len(self.t)} outputs, stats={stats})"


def _chunk_bounds(series: Sequence[np.ndarray], reference: np.ndarray, pieces: int) -> List[List[tuple]]:
    """Index ranges [(lo, hi) per series] splitting sorted series at common stamps (quantiles of
    the reference), so that feeding the pieces in turn is the same merge as feeding all at once."""
    edges = (np.unique(np.quantile(reference, np.linspace(0.0, 1.0, pieces + 1)[1:-1]))
             if len(reference) else np.array([]))
    cuts = [np.r_[0, np.searchsorted(t, edges, side="left"), len(t)] for t in series]
    return [[(int(c[k]), int(c[k + 1])) for c in cuts] for k in range(len(edges) + 1)]


def _is_sorted(t: np.ndarray) -> bool:
    return bool(np.all(np.isfinite(t))) and (len(t) < 2 or bool(np.all(np.diff(t) >= 0)))


def run_log(log: SensorLog, config: Optional[EstimatorConfig] = None, n_snapshots: int = 6,
            progress: Optional[Callable[[float], None]] = None, smooth: bool = False) -> RunResult:
    """Replay a SensorLog through the streaming estimator in stamp order (attitude, depth, fixes,
    DVL on equal stamps): the C++ batch entry point, without the GIL; equal to feeding every
    sample through add_imu / add_depth / add_fix / add_dvl in that order (fixes at their
    measurement time: what a live run with delayed fixes gives once it has re-run them).
    n_snapshots activity snapshots are taken at evenly spaced DVL stamps.  progress(fraction) is
    called between pieces of the replay.  smooth: also run the fixed-interval RTS smoother over
    the fusion's recorded history (smoothed_xy, smoothed_cov; gridnav.smoother); needs the
    fusion (ValueError when config.fusion is off).  ValueError where more than half of the valid
    DVL samples exceed ``max_speed_mps`` (:func:`gridnav.io.velocity_units.speed_limit_findings`)."""
    if smooth and config is not None and not config.fusion:
        raise ValueError("smooth=True needs the grid-Kalman fusion (config.fusion = True): the smoother runs "
                         "over its history")
    est = StreamingEstimator(config)
    if smooth:
        est.record_fusion_history(True)
    imu, dvl, fixes, depth = log.imu, log.dvl, log.fixes, log.depth
    if len(dvl) == 0:
        raise ValueError(f"log {log.name!r} has no DVL samples")
    from .io.velocity_units import speed_limit_findings  # (gridnav.io imports rosbags)
    error, _ = speed_limit_findings(dvl.v_body, dvl.valid, est.config.max_speed_mps, log.name)
    if error is not None:  # most samples over the limit: a (nearly) still track, never silently
        raise ValueError(error)
    if len(imu) == 0:
        raise ValueError(f"log {log.name!r} has no heading samples")
    fix_t = fixes.t if fixes is not None else np.zeros(0)
    depth_t = depth.t if depth is not None else np.zeros(0)
    snap_times = list(np.linspace(dvl.t[0], dvl.t[-1], n_snapshots)) if n_snapshots > 0 else []
    series = [imu.t, dvl.t, fix_t, depth_t]
    if progress is not None and all(_is_sorted(t) for t in series):
        pieces = _chunk_bounds(series, dvl.t, _PROGRESS_CHUNKS)
    else:
        pieces = [[(0, len(t)) for t in series]]
    columns: List[dict] = []
    records: List[dict] = []
    snapshots = []
    for k, ((i0, i1), (d0, d1), (f0, f1), (z0, z1)) in enumerate(pieces):
        extra = {}
        if fixes is not None and f1 > f0:
            extra.update(fix_t=fixes.t[f0:f1], fix_xyz=fixes.xyz[f0:f1], fix_cov=fixes.cov[f0:f1],
                         fix_source=fixes.source[f0:f1])
        if depth is not None and z1 > z0:
            extra.update(depth_t=depth.t[z0:z1], depth=depth.depth[z0:z1], depth_var=depth.var[z0:z1])
        out = est.run(imu.t[i0:i1], imu.yaw[i0:i1], imu.yaw_rate[i0:i1], imu.yaw_var[i0:i1],
                      imu.yaw_rate_var[i0:i1], dvl.t[d0:d1], dvl.v_body[d0:d1], dvl.valid[d0:d1],
                      dvl.cov[d0:d1], snapshot_times=snap_times, flush=k == len(pieces) - 1,
                      imu_roll=imu.roll[i0:i1], imu_pitch=imu.pitch[i0:i1], **extra)
        taken = out.pop("snapshots")
        snapshots += taken
        del snap_times[:len(taken)]  # each snapshot answers the earliest time still open
        records.append(out.pop("fixes"))
        columns.append(out)
        if progress is not None:
            progress((k + 1) / len(pieces))
    t = np.concatenate([c["t"] for c in columns])
    if len(t) == 0:
        raise ValueError(f"log {log.name!r}: no DVL sample could be processed (stats: {est.stats})")

    def cat(key, parts=columns):
        return None if parts[0][key] is None else np.concatenate([c[key] for c in parts])

    fix_records = {key: (sum((r[key] for r in records), []) if key == "source" else cat(key, records))
                   for key in records[0]}
    ekf_state, ekf_cov = cat("ekf_state"), cat("ekf_cov")
    n = len(t)
    stats = est.stats
    stats["reader"] = dict(log.report)
    fusion_xy, fusion_cov = cat("fusion_xy"), cat("fusion_cov")
    heading_offset = cat("heading_offset")
    smoothed_xy = smoothed_cov = smoothed_offset = None
    if smooth:
        from .smoother import smooth_fusion_history, smoothed_at
        history = est.fusion_history()
        if len(history["kind"]):
            smoothed_xy, smoothed_cov, smoothed_offset = smoothed_at(
                history, smooth_fusion_history(history), t, fusion_xy, fusion_cov, heading_offset)
        else:  # no interval reached the fusion: nothing to smooth
            smoothed_xy, smoothed_cov, smoothed_offset = fusion_xy.copy(), fusion_cov.copy(), heading_offset.copy()
    return RunResult(
        name=log.name, t=t, valid=cat("valid"), heading=cat("heading"), grid_xy=cat("grid_xy"),
        ekf_xy=np.full((n, 2), np.nan) if ekf_state is None else ekf_state[:, :2].copy(),
        dr_xy=cat("dr_xy"), ekf_yaw=np.full(n, np.nan) if ekf_state is None else ekf_state[:, 2].copy(),
        grid_cov=cat("grid_cov"), snapshots=snapshots, stats=stats, config=est.config,
        ekf_state=ekf_state, ekf_cov=ekf_cov, heading_var=cat("heading_var"), v_body=cat("v_body"),
        dvl_cov=cat("dvl_cov"), in_gap=cat("in_gap"), dr_cov=cat("dr_cov"), z=cat("z"), z_var=cat("z_var"),
        fusion_xy=fusion_xy, fusion_cov=fusion_cov, heading_offset=heading_offset,
        heading_offset_var=cat("heading_offset_var"), dvl_scale=cat("dvl_scale"),
        dvl_scale_var=cat("dvl_scale_var"), revision=cat("revision"), fixes=fix_records,
        interval_dt=cat("interval_dt"), interval_velocity=cat("interval_velocity"),
        cell_activity=cat("cell_activity"), phase_residual=cat("phase_residual"), smoothed_xy=smoothed_xy,
        smoothed_cov=smoothed_cov, smoothed_heading_offset=smoothed_offset)
