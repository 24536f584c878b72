"""
gridnav C++ core: twisted-torus grid-cell network, bump decoder, path integrator, EKF baseline, streaming estimator
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['DepthSample', 'DvlSample', 'Ekf', 'EkfMeasurementKind', 'EstimateOutput', 'EstimatorCounters', 'EstimatorParams', 'FixDecision', 'GridCellNetwork', 'GridModules', 'ImuSample', 'PathIntegrator', 'PositionFix', 'RtsSmoother', 'StreamingEstimator', 'distance_exact', 'distance_guanella7', 'nearest_image', 'set_simd_backend', 'simd_backend', 'simd_backends']
class GridCellNetwork:
    """
    Twisted-torus continuous attractor network (Guanella et al. 2007), N = nx * ny rate cells.
    
    The sheet is the plane modulo the hexagonal lattice a1 = (1, 0), a2 = (1/2, sqrt(3)/2), in
    sheet units.  Cell (ix, iy) sits at c = ((ix + 0.5)/nx, sqrt(3)/2 (iy + 0.5)/ny) and has flat
    index iy * nx + ix.  Weights w_ij(u) = I exp(-||c_i - c_j + u||_tri^2 / sigma^2) - T; the bump
    moves by +u (sheet units) per step.  The state is kept as (a, log s), A = s a, sum(a) = 1, which
    is exactly the paper's recursion but never overflows; tau only changes the scale s, never the
    bump's motion.
    
    Parameters
    ----------
    nx : int
        Cells along x, even and >= 4.
    ny : int
        Cells along y, >= 4.
    I : float
        Excitation intensity, > 0.
    T : float
        Inhibition shift, 0 <= T < I.
    sigma : float
        Gaussian width, sheet units, 0 < sigma <= 2.
    tau : float
        Stabilization strength, 0 <= tau <= 1 (changes only the scale of A).
    metric : "exact" or "guanella7"
        "exact": nearest-image distance on the torus (translation invariant); "guanella7": the
        paper's 7-shift formula taken literally (method "dense" only).
    method : "fft" or "dense"
        "fft": O(N log N) convolution over the offset group; "dense": explicit N x N weights
        rebuilt each step, the oracle.
    seed : int
        Seed (>= 0) of the initial activity, uniform in [0, 1/sqrt(N)).
    
    Invalid parameters raise ValueError naming the parameter and its accepted range.  Not
    thread-safe: use one network per thread.
    """
    def __init__(self, nx: typing.SupportsInt | typing.SupportsIndex = 30, ny: typing.SupportsInt | typing.SupportsIndex = 30, I: typing.SupportsFloat | typing.SupportsIndex = 0.3, T: typing.SupportsFloat | typing.SupportsIndex = 0.05, sigma: typing.SupportsFloat | typing.SupportsIndex = 0.24, tau: typing.SupportsFloat | typing.SupportsIndex = 0.95, metric: typing.Literal['exact', 'guanella7'] = 'exact', method: typing.Literal['fft', 'dense'] = 'fft', seed: typing.SupportsInt | typing.SupportsIndex = 0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def bump_count(self, threshold: typing.SupportsFloat | typing.SupportsIndex = 0.5) -> int:
        """
        Connected groups (8-neighbourhood, across the twisted edges) of cells above threshold * max(a),
        threshold in (0, 1).
        """
    def bump_phase(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Bump position on the sheet from the population vectors along b1 and b2, shape (2,), sheet units.
        """
    def coherence(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        |population vector| / sum(a) along b1 and b2, shape (2,), in [0, 1]: ~0.59 for the default
        single bump.
        """
    def copy(self) -> GridCellNetwork:
        """
        An independent copy of the network and its state.
        """
    def literal_activity(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The paper's activity A = exp(log_scale) * a, shape (N,); OverflowError where it is not
        representable in double precision.
        """
    def set_activity(self, A: numpy.typing.ArrayLike) -> None:
        """
        Set the literal activity A, shape (N,), flat index iy * nx + ix: non-negative, finite, not all zero.
        """
    def step(self, u: numpy.typing.ArrayLike) -> None:
        """
        One iteration with bump shift u, shape (2,), sheet units, finite with |u| <= 1 (one lattice
        period).  RuntimeError if the activity dies out (every B_j <= 0); the state is then unchanged.
        """
    def step_many(self, U: numpy.typing.ArrayLike) -> None:
        """
        Successive iterations with the rows of U, shape (n, 2), sheet units, as shifts; in C++ with
        the GIL released.  U is checked (finite) before the first step.
        """
    def weights(self, u: numpy.typing.ArrayLike = (0.0, 0.0)) -> numpy.typing.NDArray[numpy.float64]:
        """
        Weight matrix w_ij(u) for the shift u, shape (2,), sheet units, under the configured metric;
        shape (N, N), row i presynaptic, column j postsynaptic.
        """
    @property
    def I(self) -> float:
        """
        Excitation intensity.
        """
    @property
    def T(self) -> float:
        """
        Inhibition shift.
        """
    @property
    def activity(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Normalized activity a, shape (N,), flat index iy * nx + ix, sums to 1 (a copy).
        """
    @property
    def cell_positions(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Cell positions c_l on the sheet, shape (N, 2), row = flat index, sheet units.
        """
    @property
    def log_scale(self) -> float:
        """
        log s, where the literal activity A = s * a.
        """
    @property
    def method(self) -> str:
        """
        'fft' or 'dense'.
        """
    @property
    def metric(self) -> str:
        """
        'exact' or 'guanella7'.
        """
    @property
    def nx(self) -> int:
        """
        Cells along x.
        """
    @property
    def ny(self) -> int:
        """
        Cells along y.
        """
    @property
    def seed(self) -> int:
        """
        Seed of the initial activity.
        """
    @property
    def sigma(self) -> float:
        """
        Gaussian width, sheet units.
        """
    @property
    def size(self) -> int:
        """
        N = nx * ny.
        """
    @property
    def steps(self) -> int:
        """
        Iterations run so far.
        """
    @property
    def tau(self) -> float:
        """
        Stabilization strength.
        """
class PathIntegrator:
    """
    Grid-cell path integrator.  A world-frame (ENU: x east, y north) velocity nu (m/s) held over dt
    (s) becomes the network input u = alpha R_beta nu dt (sheet units; alpha in sheet units per
    metre, so the grid spacing is 1/alpha m).  The decoded bump displacement Delta A (shortest
    lattice-wrapped difference of population-vector phases) integrates as
    x += gamma R_beta^-1 Delta A, so the position x is in metres, world frame.  Inputs with
    |u| > max_shift (sheet units) are split into equal sub-steps so the unwrap never aliases.  On
    construction the network runs at least settle_steps zero-velocity steps, then more until 10
    successive steps each move the bump by less than settle_tolerance sheet units (0: exactly
    settle_steps; RuntimeError beyond max_settle_steps), and must hold a single bump (RuntimeError
    otherwise).  The network is shared: the integrator steps the object you pass.
    
    Parameters
    ----------
    network : GridCellNetwork or None
        The network to drive; None: a new default GridCellNetwork().
    alpha : float
        Gain, sheet units per metre, finite and > 0.
    beta : float
        Bias angle of the velocity input, rad, finite.
    gamma : float or None
        Output scale, metres per sheet unit, finite and >= 0; None or 0 select 1/alpha.
    settle_steps : int
        Zero-velocity iterations before integrating (at least), >= 0.
    settle_tolerance : float
        Sheet units per step, finite and >= 0: settling goes on until the bump stops creeping, so
        that zero input gives zero motion (below 1e-9 sheet units); 0 stops after settle_steps.
    max_settle_steps : int
        Cap on the settling iterations, >= settle_steps.
    max_shift : float
        Largest bump shift per network iteration, sheet units, in (0, 0.25].
    
    Invalid parameters raise ValueError naming the parameter and its accepted range, before the
    network is stepped.  Not thread-safe: use one integrator (and network) per thread.
    """
    def __init__(self, network: GridCellNetwork | None = None, alpha: typing.SupportsFloat | typing.SupportsIndex = 1.0, beta: typing.SupportsFloat | typing.SupportsIndex = 0.0, gamma: float | None = None, settle_steps: typing.SupportsInt | typing.SupportsIndex = 300, max_shift: typing.SupportsFloat | typing.SupportsIndex = 0.1, settle_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-12, max_settle_steps: typing.SupportsInt | typing.SupportsIndex = 50000) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def reset(self, position: numpy.typing.ArrayLike = (0.0, 0.0)) -> None:
        """
        Set the position estimate, shape (2,), metres, world frame, and re-anchor to the bump's
        current phase.
        """
    def run(self, velocities: numpy.typing.ArrayLike, dt: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
        """
        Integrate world-frame velocities, shape (n, 2), m/s, ENU, with dt, shape (n,) or a scalar, s,
        in C++ without the GIL; returns the positions after each row, shape (n, 2), metres.  Every row
        is checked before the first step, so a bad row leaves the state unchanged.
        """
    def update(self, vx: typing.SupportsFloat | typing.SupportsIndex, vy: typing.SupportsFloat | typing.SupportsIndex, dt: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
        """
        World-frame velocity (vx, vy), m/s, ENU, held over dt >= 0 s (dt = 0: no step); returns the
        position, shape (2,), metres, world frame.
        """
    def update_body(self, u: typing.SupportsFloat | typing.SupportsIndex, v: typing.SupportsFloat | typing.SupportsIndex, heading: typing.SupportsFloat | typing.SupportsIndex, dt: typing.SupportsFloat | typing.SupportsIndex) -> numpy.typing.NDArray[numpy.float64]:
        """
        Body-frame velocity (u forward, v left; m/s, FLU) rotated by heading (rad, ENU,
        counter-clockwise from x = east), held over dt >= 0 s; returns the position, shape (2,), metres.
        """
    @property
    def alpha(self) -> float:
        """
        Gain, sheet units per metre.
        """
    @property
    def beta(self) -> float:
        """
        Bias angle of the velocity input, rad.
        """
    @property
    def gamma(self) -> float:
        """
        Output scale in effect, metres per sheet unit (1/alpha unless given).
        """
    @property
    def max_settle_steps(self) -> int:
        """
        Cap on the settling iterations.
        """
    @property
    def max_shift(self) -> float:
        """
        Largest bump shift per network iteration, sheet units.
        """
    @property
    def network(self) -> GridCellNetwork:
        """
        The GridCellNetwork being driven (shared).
        """
    @property
    def phase(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Last decoded bump phase, shape (2,), sheet units.
        """
    @property
    def position(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Position estimate, shape (2,), metres, world frame (ENU).
        """
    @property
    def settle_steps(self) -> int:
        """
        Zero-velocity iterations run on construction, at least.
        """
    @property
    def settle_tolerance(self) -> float:
        """
        Settling ends when the bump moves less than this per step, sheet units (0: fixed settle_steps).
        """
    @property
    def settled_steps(self) -> int:
        """
        Zero-velocity steps the constructor ran (settle_steps, then until converged).
        """
class EkfMeasurementKind:
    """
    The measurement kinds of Ekf.run's kinds argument; int(kind) is its code 0, 1, 2 or 3,
    which run also accepts.  Ekf.accepted_counts and rejected_counts name them 'dvl',
    'yaw', 'yaw_rate' and 'position'.
    
    
    Members:
    
      BODY_VELOCITY : DVL body velocity [vx, vy], m/s, body FLU (Ekf.update_body_velocity)
    
      YAW : IMU heading, rad, world ENU (Ekf.update_yaw)
    
      YAW_RATE : IMU yaw rate, rad/s about body z up (Ekf.update_yaw_rate)
    
      POSITION : position fix [x, y], m, world ENU (Ekf.update_position)
    """
    BODY_VELOCITY: typing.ClassVar[EkfMeasurementKind]
    POSITION: typing.ClassVar[EkfMeasurementKind]
    YAW: typing.ClassVar[EkfMeasurementKind]
    YAW_RATE: typing.ClassVar[EkfMeasurementKind]
    __members__: typing.ClassVar[dict[str, EkfMeasurementKind]]
    @typing.overload
    def __eq__(self, other: EkfMeasurementKind) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: EkfMeasurementKind) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class Ekf:
    """
    Extended Kalman filter baseline: the planar subset of ROS robot_localization's
    omnidirectional model, fusing DVL body velocity and IMU yaw / yaw rate.
    
    State, shape (6,), in this order: [x, y, yaw, vx, vy, vyaw]
        x, y   m      position in the world frame (ENU: x east, y north)
        yaw    rad    heading of body x, counter-clockwise from world x, in (-pi, pi]
        vx, vy m/s    body-frame velocity (FLU: forward, left)
        vyaw   rad/s  yaw rate about body z (up)
    
    Prediction is constant velocity (forward Euler over the time since the last
    call): x += (vx cos yaw - vy sin yaw) dt, y += (vx sin yaw + vy cos yaw) dt,
    yaw += vyaw dt (wrapped); P = F P F^T + Q dt. Every update first predicts to its
    own time t. A t earlier than the filter time raises ValueError; an equal t is
    allowed. Covariance updates use the Joseph form and keep P symmetric.
    
    Parameters (keyword-only)
    -------------------------
    process_noise_covariance : (6, 6) or (6,) diagonal, optional
        Q in state order, as robot_localization's parameter of that name. A rate:
        each prediction adds Q * dt (units of the state squared per second), as
        robot_localization does. Default diag(0.05, 0.05, 0.06, 0.025, 0.025, 0.02),
        robot_localization's ekf_template.yaml values for these entries.
    initial_estimate_covariance : (6, 6) or (6,) diagonal, optional
        P0 in state order. Default diag(1e-9) (robot_localization's template).
    initial_state : (6,), optional
        State used by reset(t) and by the first update of a filter never reset.
        Without it, the first update initialises robot_localization's way: the
        filter time becomes its t, the measured entries take the measured values
        and their covariance block the measurement covariance, the rest stay 0
        with P0 (cross terms zeroed), and no gate applies. With it, the first
        update is reset(t) followed by an ordinary update.
    dvl_rejection_threshold, yaw_rejection_threshold, yaw_rate_rejection_threshold, position_rejection_threshold : float
        Mahalanobis gates in standard deviations, as robot_localization's
        *_rejection_threshold: an update is applied only if y^T S^-1 y < threshold^2.
        Must be > 0; inf (the default) disables the gate.
    
    Covariances must be finite, symmetric and positive semidefinite; variances
    must be finite and >= 0 (ValueError naming the argument otherwise).
    Measurement variances below 1e-9 are raised to 1e-9, as robot_localization
    does. On any error the filter is left unchanged. Not thread-safe: use one
    filter per thread.
    """
    def __copy__(self) -> Ekf:
        """
        An independent filter with the same parameters, state, covariance, time and counters.
        """
    def __deepcopy__(self, memo: dict[typing.Any, typing.Any]) -> Ekf:
        """
        The same as __copy__ (the filter holds no Python objects).
        """
    def __init__(self, *, process_noise_covariance: numpy.typing.ArrayLike | None = None, initial_estimate_covariance: numpy.typing.ArrayLike | None = None, initial_state: numpy.typing.ArrayLike | None = None, dvl_rejection_threshold: typing.SupportsFloat | typing.SupportsIndex = ..., yaw_rejection_threshold: typing.SupportsFloat | typing.SupportsIndex = ..., yaw_rate_rejection_threshold: typing.SupportsFloat | typing.SupportsIndex = ..., position_rejection_threshold: typing.SupportsFloat | typing.SupportsIndex = ...) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def clear(self) -> None:
        """
        Back to uninitialised (state = initial_state or zeros, P = P0); counters zeroed.
        """
    def predict(self, t: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        Propagate to time t (s) >= time. RuntimeError if the filter is not initialised.
        """
    def reset(self, t: typing.SupportsFloat | typing.SupportsIndex, state: numpy.typing.ArrayLike | None = None) -> None:
        """
        Initialise at time t (s) with state, shape (6,), [x, y, yaw, vx, vy, vyaw] (default: the
        constructor's initial_state, else zeros); P = initial_estimate_covariance.  Counters are kept.
        """
    @typing.overload
    def run(self, times: numpy.typing.ArrayLike, kinds: typing.Sequence[EkfMeasurementKind | int] | numpy.typing.ArrayLike, values: numpy.typing.ArrayLike, variances: numpy.typing.ArrayLike, return_covariance: typing.Literal[False] = False) -> numpy.typing.NDArray[numpy.float64]:
        """
        Replay n measurements in time order, in C++ with the GIL released; equal to
        calling the update methods row by row, continuing from the current filter.
        
        Parameters
        ----------
        times : (n,) float, s
            Measurement times, non-decreasing and not earlier than the filter time.
        kinds : (n,) EkfMeasurementKind or integer
            EkfMeasurementKind.BODY_VELOCITY (0, DVL), .YAW (1, IMU heading),
            .YAW_RATE (2, IMU gyro z) or .POSITION (3, a position fix): a sequence of
            members, or of their integer codes (an int8 array avoids a conversion).
        values : (n, 2) float
            BODY_VELOCITY: [vx, vy] m/s, body FLU.   YAW: [yaw rad (world ENU), unused].
            YAW_RATE: [yaw rate rad/s, unused].   POSITION: [x, y] m, world ENU.
        variances : (n, 3) float
            BODY_VELOCITY: [var_vx, cov_vx_vy, var_vy] (m/s)^2, the 2x2 covariance
            [[v0, v1], [v1, v2]].   YAW: [var_yaw rad^2, unused, unused].
            YAW_RATE: [var_yaw_rate (rad/s)^2, unused, unused].
            POSITION: [var_x, cov_x_y, var_y] m^2.
            Unused entries are never read and may be NaN.
        return_covariance : bool
            Also return the covariance after each row.
        
        Returns
        -------
        states : (n, 6) float, the state [x, y, yaw, vx, vy, vyaw] after each row; or,
        if return_covariance, the tuple (states, covariances) with covariances
        (n, 6, 6) float, the covariance after each row.
        
        Raises ValueError naming the argument for wrong shapes, unknown kinds, or a
        bad row (the row index is in the message); the filter is then unchanged.
        """
    @typing.overload
    def run(self, times: numpy.typing.ArrayLike, kinds: typing.Sequence[EkfMeasurementKind | int] | numpy.typing.ArrayLike, values: numpy.typing.ArrayLike, variances: numpy.typing.ArrayLike, return_covariance: typing.Literal[True]) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        """
        The same, returning the tuple (states (n, 6), covariances (n, 6, 6)).
        """
    @typing.overload
    def run(self, times: numpy.typing.ArrayLike, kinds: typing.Sequence[EkfMeasurementKind | int] | numpy.typing.ArrayLike, values: numpy.typing.ArrayLike, variances: numpy.typing.ArrayLike, return_covariance: bool) -> numpy.typing.NDArray[numpy.float64] | tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        """
        The same: states alone if return_covariance is false, else (states, covariances).
        """
    def update_body_velocity(self, t: typing.SupportsFloat | typing.SupportsIndex, v_body: numpy.typing.ArrayLike, cov: numpy.typing.ArrayLike) -> bool:
        """
        DVL update at time t (s): v_body, shape (2,), [vx, vy] m/s in the body frame (FLU), with
        its covariance cov, shape (2, 2), (m/s)^2. Returns False if the Mahalanobis gate rejected it
        (the filter is still predicted to t).
        """
    def update_position(self, t: typing.SupportsFloat | typing.SupportsIndex, xy: numpy.typing.ArrayLike, cov: numpy.typing.ArrayLike) -> bool:
        """
        Absolute position fix at time t (s): xy, shape (2,), m, world ENU, with its covariance cov,
        shape (2, 2), m^2 (robot_localization's pose input on x, y). Returns False if the
        position_rejection_threshold gate rejected it.
        """
    def update_yaw(self, t: typing.SupportsFloat | typing.SupportsIndex, yaw: typing.SupportsFloat | typing.SupportsIndex, var: typing.SupportsFloat | typing.SupportsIndex) -> bool:
        """
        IMU heading update at time t (s): yaw rad (world ENU, counter-clockwise from east;
        any value, it is wrapped), var rad^2. Returns False if gated out.
        """
    def update_yaw_rate(self, t: typing.SupportsFloat | typing.SupportsIndex, rate: typing.SupportsFloat | typing.SupportsIndex, var: typing.SupportsFloat | typing.SupportsIndex) -> bool:
        """
        IMU yaw-rate update at time t (s): rate rad/s about body z (up), var (rad/s)^2.
        Returns False if gated out.
        """
    @property
    def accepted_counts(self) -> dict[str, int]:
        """
        {'dvl': n, 'yaw': n, 'yaw_rate': n, 'position': n}: updates applied since construction or clear().
        """
    @property
    def covariance(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        State covariance, shape (6, 6), state order (a copy).
        """
    @property
    def dvl_rejection_threshold(self) -> float:
        """
        Mahalanobis gate of update_body_velocity, standard deviations (inf: no gate).
        """
    @property
    def initial_estimate_covariance(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        P0, shape (6, 6), state order (a copy).
        """
    @property
    def initial_state(self) -> numpy.typing.NDArray[numpy.float64] | None:
        """
        Initial state, shape (6,), or None.
        """
    @property
    def initialized(self) -> bool:
        """
        Whether reset() or a first measurement has set the filter time.
        """
    @property
    def position(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        [x, y], shape (2,), m, world ENU.
        """
    @property
    def position_rejection_threshold(self) -> float:
        """
        Mahalanobis gate of update_position, standard deviations (inf: no gate).
        """
    @property
    def process_noise_covariance(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Q, shape (6, 6), state order, per second (a copy).
        """
    @property
    def rejected_counts(self) -> dict[str, int]:
        """
        {'dvl': n, 'yaw': n, 'yaw_rate': n, 'position': n}: updates rejected by the gates.
        """
    @property
    def state(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        [x m, y m, yaw rad, vx m/s, vy m/s, vyaw rad/s], shape (6,): position world ENU, velocity
        body FLU (a copy).
        """
    @property
    def time(self) -> float | None:
        """
        Filter time in s, or None before initialisation.
        """
    @property
    def yaw(self) -> float:
        """
        Heading in rad, counter-clockwise from world x (east), in (-pi, pi].
        """
    @property
    def yaw_rate_rejection_threshold(self) -> float:
        """
        Mahalanobis gate of update_yaw_rate, standard deviations (inf: no gate).
        """
    @property
    def yaw_rejection_threshold(self) -> float:
        """
        Mahalanobis gate of update_yaw, standard deviations (inf: no gate).
        """
class DvlSample:
    """
    One DVL bottom-track velocity: t (s); v_body (3,) m/s in the body frame (FLU: forward, left, up);
    valid (False: flagged by the DVL, never integrated); cov (3, 3) (m/s)^2 body FLU, or None
    (unknown: the estimator uses default_dvl_std).
    """
    def __init__(self, t: typing.SupportsFloat | typing.SupportsIndex, v_body: typing.Any, valid: bool = True, cov: typing.Any = None) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def cov(self) -> typing.Any:
        """
        (3, 3) (m/s)^2 body FLU, or None if unknown.
        """
    @cov.setter
    def cov(self, arg1: typing.Any) -> None:
        ...
    @property
    def t(self) -> float:
        """
        Stamp, s.
        """
    @t.setter
    def t(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def v_body(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        (3,) m/s, body FLU.
        """
    @v_body.setter
    def v_body(self, arg1: typing.Any) -> None:
        ...
    @property
    def valid(self) -> bool:
        """
        False for a sample the DVL flagged.
        """
    @valid.setter
    def valid(self, arg0: bool) -> None:
        ...
class ImuSample:
    """
    One attitude sample: t (s); yaw (rad, world ENU, counter-clockwise from east; any value, wrapped
    when used); yaw_rate (rad/s about body z up, NaN if not provided); yaw_var (rad^2) and
    yaw_rate_var ((rad/s)^2), NaN where unknown (the estimator then uses its defaults); roll and
    pitch (rad, NaN if not provided): with yaw the ZYX Euler angles of body FLU in world ENU.
    """
    def __init__(self, t: typing.SupportsFloat | typing.SupportsIndex, yaw: typing.SupportsFloat | typing.SupportsIndex, yaw_rate: typing.SupportsFloat | typing.SupportsIndex = ..., yaw_var: typing.SupportsFloat | typing.SupportsIndex = ..., yaw_rate_var: typing.SupportsFloat | typing.SupportsIndex = ..., roll: typing.SupportsFloat | typing.SupportsIndex = ..., pitch: typing.SupportsFloat | typing.SupportsIndex = ...) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def pitch(self) -> float:
        """
        rad about body y (FLU: positive nose down); NaN if not provided.
        """
    @pitch.setter
    def pitch(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def roll(self) -> float:
        """
        rad about body x; NaN if not provided.
        """
    @roll.setter
    def roll(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def t(self) -> float:
        """
        Stamp, s.
        """
    @t.setter
    def t(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw(self) -> float:
        """
        rad, world ENU.
        """
    @yaw.setter
    def yaw(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw_rate(self) -> float:
        """
        rad/s about body z (up); NaN if not provided.
        """
    @yaw_rate.setter
    def yaw_rate(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw_rate_var(self) -> float:
        """
        (rad/s)^2; NaN if unknown.
        """
    @yaw_rate_var.setter
    def yaw_rate_var(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def yaw_var(self) -> float:
        """
        rad^2; NaN if unknown.
        """
    @yaw_var.setter
    def yaw_var(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class PositionFix:
    """
    An absolute position fix, stamped at the time it was measured: t (s); position (3,) m world ENU
    [x, y, z] (z NaN where the fix has none; give (2,) for none); cov (3, 3) m^2 (or (2, 2)); source
    (a topic or file name, for reports).
    """
    source: str
    def __init__(self, t: typing.SupportsFloat | typing.SupportsIndex, position: typing.Any, cov: typing.Any, source: str = '') -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def cov(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        """
        (3, 3) m^2.
        """
    @property
    def position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        (3,) m, world ENU; z NaN if none.
        """
    @property
    def t(self) -> float:
        """
        Measurement time, s.
        """
    @t.setter
    def t(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class DepthSample:
    """
    A depth measurement, positive down (z = -depth, world ENU): t (s); depth (m); var (m^2, NaN if
    unknown: the estimator's default).
    """
    def __init__(self, t: typing.SupportsFloat | typing.SupportsIndex, depth: typing.SupportsFloat | typing.SupportsIndex, var: typing.SupportsFloat | typing.SupportsIndex = ...) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def depth(self) -> float:
        """
        m below the surface.
        """
    @depth.setter
    def depth(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def t(self) -> float:
        """
        Stamp, s.
        """
    @t.setter
    def t(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def var(self) -> float:
        """
        m^2; NaN if unknown.
        """
    @var.setter
    def var(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class EstimatorParams:
    """
    Parameters of a StreamingEstimator with the flat names of gridnav.pipeline.EstimatorConfig (which
    builds one and documents every field).  Validated when the estimator is built.
    """
    align: bool
    align_scale: bool
    attitude: str
    ekf: bool
    fusion: bool
    method: str
    metric: str
    module_feedback: bool
    use_yaw_rate: bool
    def __init__(self) -> None:
        ...
    def validate(self) -> None:
        """
        Raise ValueError naming the first invalid parameter.
        """
    @property
    def I(self) -> float:
        ...
    @I.setter
    def I(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def T(self) -> float:
        ...
    @T.setter
    def T(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def align_heading_std(self) -> float:
        ...
    @align_heading_std.setter
    def align_heading_std(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def alpha(self) -> float:
        ...
    @alpha.setter
    def alpha(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def beta(self) -> float:
        ...
    @beta.setter
    def beta(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def decode_range_m(self) -> float:
        ...
    @decode_range_m.setter
    def decode_range_m(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def default_depth_std(self) -> float:
        ...
    @default_depth_std.setter
    def default_depth_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def default_dvl_std(self) -> float:
        ...
    @default_dvl_std.setter
    def default_dvl_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def default_yaw_rate_std(self) -> float:
        ...
    @default_yaw_rate_std.setter
    def default_yaw_rate_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def default_yaw_std(self) -> float:
        ...
    @default_yaw_std.setter
    def default_yaw_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def depth_recovery_count(self) -> int:
        ...
    @depth_recovery_count.setter
    def depth_recovery_count(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def depth_rejection_threshold(self) -> float:
        ...
    @depth_rejection_threshold.setter
    def depth_rejection_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dvl_scale_random_walk(self) -> float:
        ...
    @dvl_scale_random_walk.setter
    def dvl_scale_random_walk(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def dvl_scale_std(self) -> float:
        ...
    @dvl_scale_std.setter
    def dvl_scale_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fix_delay_window_s(self) -> float:
        ...
    @fix_delay_window_s.setter
    def fix_delay_window_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def fix_recovery_count(self) -> int:
        ...
    @fix_recovery_count.setter
    def fix_recovery_count(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def fix_rejection_threshold(self) -> float:
        ...
    @fix_rejection_threshold.setter
    def fix_rejection_threshold(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def gamma(self) -> float:
        """
        m per sheet unit; None or 0: 1/alpha.
        """
    @gamma.setter
    def gamma(self, arg1: typing.Any) -> None:
        ...
    @property
    def gap_speed_std(self) -> float:
        ...
    @gap_speed_std.setter
    def gap_speed_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def grid_process_noise(self) -> float:
        ...
    @grid_process_noise.setter
    def grid_process_noise(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_bias_std(self) -> float:
        ...
    @heading_bias_std.setter
    def heading_bias_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_offset(self) -> float:
        ...
    @heading_offset.setter
    def heading_offset(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_offset_random_walk(self) -> float:
        ...
    @heading_offset_random_walk.setter
    def heading_offset_random_walk(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_offset_random_walk_max(self) -> float:
        ...
    @heading_offset_random_walk_max.setter
    def heading_offset_random_walk_max(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def heading_offset_std(self) -> float:
        ...
    @heading_offset_std.setter
    def heading_offset_std(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_estimate_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, 6]"]:
        ...
    @initial_estimate_covariance.setter
    def initial_estimate_covariance(self, arg1: typing.Any) -> None:
        ...
    @property
    def initial_position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @initial_position.setter
    def initial_position(self, arg1: typing.Any) -> None:
        ...
    @property
    def initial_position_std(self) -> float:
        ...
    @initial_position_std.setter
    def initial_position_std(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def initial_z(self) -> float:
        ...
    @initial_z.setter
    def initial_z(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_gap_s(self) -> float:
        ...
    @max_gap_s.setter
    def max_gap_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_imu_gap_s(self) -> float:
        ...
    @max_imu_gap_s.setter
    def max_imu_gap_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_latency_s(self) -> float:
        ...
    @max_latency_s.setter
    def max_latency_s(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_settle_steps(self) -> int:
        ...
    @max_settle_steps.setter
    def max_settle_steps(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def max_shift(self) -> float:
        ...
    @max_shift.setter
    def max_shift(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def max_speed_mps(self) -> float:
        ...
    @max_speed_mps.setter
    def max_speed_mps(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def modules(self) -> list[tuple[float, float, int, int]]:
        """
        [(alpha, beta, nx, ny), ...] per module; empty: one module from alpha, beta, nx, ny.
        """
    @modules.setter
    def modules(self, arg1: collections.abc.Sequence[tuple[typing.SupportsFloat | typing.SupportsIndex, typing.SupportsFloat | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex, typing.SupportsInt | typing.SupportsIndex]]) -> None:
        ...
    @property
    def noise_std(self) -> float:
        ...
    @noise_std.setter
    def noise_std(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def nx(self) -> int:
        ...
    @nx.setter
    def nx(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def ny(self) -> int:
        ...
    @ny.setter
    def ny(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def phase_tolerance(self) -> float:
        ...
    @phase_tolerance.setter
    def phase_tolerance(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def process_noise_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[6, 6]"]:
        ...
    @process_noise_covariance.setter
    def process_noise_covariance(self, arg1: typing.Any) -> None:
        ...
    @property
    def record_cells(self) -> list[int]:
        ...
    @record_cells.setter
    def record_cells(self, arg0: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex]) -> None:
        ...
    @property
    def seed(self) -> int:
        ...
    @seed.setter
    def seed(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def settle_steps(self) -> int:
        ...
    @settle_steps.setter
    def settle_steps(self, arg1: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def settle_tolerance(self) -> float:
        ...
    @settle_tolerance.setter
    def settle_tolerance(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def sigma(self) -> float:
        ...
    @sigma.setter
    def sigma(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tau(self) -> float:
        ...
    @tau.setter
    def tau(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class EstimateOutput:
    """
    The estimates after one processed DVL sample.  Positions in m, world ENU.
    t (s); valid (the DVL velocity was valid and used); heading (rad, ENU, interpolated at t);
    heading_var (rad^2, the variance used); in_gap (inside a DVL gap: every position held, every
    covariance growing by (gap_speed_std tau)^2); v_body (3,) m/s FLU and dvl_cov (3, 3) (m/s)^2 as
    received (NaN: unknown); grid_xy, dr_xy (2,); grid_cov (2, 2) m^2: the dead-reckoning covariance
    of these inputs, published with the grid estimate (the network has no uncertainty of its own);
    ekf_state (6,) [x, y, yaw, vx, vy, vyaw] and ekf_cov (6, 6), or None when the EKF is off.
    """
    def __init__(self, *, t: typing.SupportsFloat | typing.SupportsIndex, valid: bool, heading: typing.SupportsFloat | typing.SupportsIndex, v_body: typing.Any, grid_xy: typing.Any, dr_xy: typing.Any, grid_cov: typing.Any, ekf_state: typing.Any = None, ekf_cov: typing.Any = None, heading_var: typing.SupportsFloat | typing.SupportsIndex = ..., dvl_cov: typing.Any = None, in_gap: bool = False, z: typing.SupportsFloat | typing.SupportsIndex = 0.0, z_var: typing.SupportsFloat | typing.SupportsIndex = 0.0, fusion_xy: typing.Any = None, fusion_cov: typing.Any = None, heading_offset: typing.SupportsFloat | typing.SupportsIndex = 0.0, heading_offset_var: typing.SupportsFloat | typing.SupportsIndex = 0.0, dvl_scale: typing.SupportsFloat | typing.SupportsIndex = 0.0, dvl_scale_var: typing.SupportsFloat | typing.SupportsIndex = 0.0, phase_residual: typing.SupportsFloat | typing.SupportsIndex = 0.0) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def cell_activity(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
        """
        (K,) activity of EstimatorConfig.record_cells after this sample.
        """
    @property
    def dr_cov(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 2]"]:
        ...
    @property
    def dr_xy(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def dvl_cov(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        ...
    @property
    def dvl_scale(self) -> float:
        """
        The fusion's relative DVL scale error.
        """
    @property
    def dvl_scale_var(self) -> float:
        ...
    @property
    def ekf_cov(self) -> typing.Any:
        ...
    @property
    def ekf_state(self) -> typing.Any:
        ...
    @property
    def fusion_cov(self) -> typing.Any:
        ...
    @property
    def fusion_xy(self) -> typing.Any:
        ...
    @property
    def grid_cov(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 2]"]:
        ...
    @property
    def grid_xy(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        ...
    @property
    def heading(self) -> float:
        ...
    @property
    def heading_offset(self) -> float:
        """
        rad: the fusion's true heading - IMU yaw.
        """
    @property
    def heading_offset_var(self) -> float:
        ...
    @property
    def heading_var(self) -> float:
        ...
    @property
    def in_gap(self) -> bool:
        """
        Inside a DVL gap (beyond max_gap_s of hold): positions held, covariances growing.
        """
    @property
    def interval_dt(self) -> float:
        """
        s: the interval this sample closed, as integrated (0: none, e.g. in a gap).
        """
    @property
    def interval_velocity(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        """
        (2,) m/s, world ENU: the interval's integrated velocity.
        """
    @property
    def phase_residual(self) -> float:
        """
        With several grid modules: the decode's largest phase residual, sheet units (0 otherwise).
        """
    @property
    def revision(self) -> int:
        """
        0; n > 0: produced again by the n-th re-run for a late fix or depth sample.
        """
    @property
    def t(self) -> float:
        ...
    @property
    def v_body(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        ...
    @property
    def valid(self) -> bool:
        ...
    @property
    def z(self) -> float:
        """
        m, up: from depth and the vertical velocity (every estimator).
        """
    @property
    def z_var(self) -> float:
        ...
class FixDecision:
    """
    What an estimator did with a position fix (codes in fixes.csv).
    
    Members:
    
      NOT_SEEN : 0: the estimator does not take fixes, or had not started
    
      ACCEPTED : 1: passed the Mahalanobis gate and was applied
    
      REJECTED : 2: failed the gate
    
      RECOVERED : 3: ended a run that a rigid motion of the track explains: re-aligned to it
    """
    ACCEPTED: typing.ClassVar[FixDecision]
    NOT_SEEN: typing.ClassVar[FixDecision]
    RECOVERED: typing.ClassVar[FixDecision]
    REJECTED: typing.ClassVar[FixDecision]
    __members__: typing.ClassVar[dict[str, FixDecision]]
    @typing.overload
    def __eq__(self, other: FixDecision) -> bool:
        ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool:
        ...
    def __getstate__(self) -> int:
        ...
    def __hash__(self) -> int:
        ...
    def __index__(self) -> int:
        ...
    def __init__(self, value: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __int__(self) -> int:
        ...
    @typing.overload
    def __ne__(self, other: FixDecision) -> bool:
        ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool:
        ...
    def __repr__(self) -> str:
        ...
    def __setstate__(self, state: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    def __str__(self) -> str:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def value(self) -> int:
        ...
class EstimatorCounters:
    """
    Counters of a StreamingEstimator (see as_dict for the names).
    """
    def as_dict(self) -> dict[str, int]:
        """
        {name: count} of every counter.
        """
    @property
    def dvl_before_heading(self) -> int:
        ...
    @property
    def dvl_gaps(self) -> int:
        ...
    @property
    def dvl_implausible(self) -> int:
        ...
    @property
    def dvl_integrated(self) -> int:
        ...
    @property
    def dvl_invalid(self) -> int:
        ...
    @property
    def dvl_no_heading(self) -> int:
        ...
    @property
    def dvl_out_of_order(self) -> int:
        ...
    @property
    def dvl_processed(self) -> int:
        ...
    @property
    def dvl_received(self) -> int:
        ...
    @property
    def dvl_reordered(self) -> int:
        ...
    @property
    def ekf_rejected(self) -> int:
        ...
    @property
    def fixes_received(self) -> int:
        ...
    @property
    def imu_out_of_order(self) -> int:
        ...
    @property
    def imu_received(self) -> int:
        ...
    @property
    def imu_reordered(self) -> int:
        ...
    @property
    def module_reanchors(self) -> int:
        ...
    @property
    def nonfinite_rejected(self) -> int:
        ...
    @property
    def phase_decode_failures(self) -> int:
        ...
    @property
    def reruns(self) -> int:
        ...
class StreamingEstimator:
    """
    Streaming estimator: grid cells, the EKF baseline and dead reckoning on identical DVL + heading
    inputs, for offline replay (run) and live use (add_imu / add_dvl, then poll).  Frames: world
    ENU, body FLU; headings in rad counter-clockwise from east; stamps in s.
    
    A DVL sample stamped t is processed once a heading stamped at or after t has arrived, with the
    heading interpolated on the circle between the samples around t (not across an IMU gap longer
    than max_imu_gap_s).  Late samples are put back in stamp order while the samples around them
    still wait, and counted and dropped once a newer one was processed.  A DVL sample still waiting
    when one max_latency_s newer arrives is dropped (counted).  Grid cells and dead reckoning
    integrate the trapezoidal world velocity between processed DVL samples, holding the last valid
    velocity over invalid pings for at most max_gap_s.  Every processed DVL sample gives exactly one
    EstimateOutput.  Not thread-safe; the C++ loops of run() release the GIL.
    """
    def __init__(self, params: EstimatorParams) -> None:
        ...
    def activity_grid(self, module: typing.SupportsInt | typing.SupportsIndex = 0) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
        """
        Current normalized activity of one grid module (in the order of the modules: 0 is the finest for
        modules = M, the only one by default) as an (ny, nx) array (row iy, column ix).
        """
    @typing.overload
    def add_depth(self, sample: DepthSample) -> None:
        """
        A depth sample (DepthSample).
        """
    @typing.overload
    def add_depth(self, t: typing.SupportsFloat | typing.SupportsIndex, depth: typing.SupportsFloat | typing.SupportsIndex, var: typing.SupportsFloat | typing.SupportsIndex = ...) -> None:
        """
        Depth: t (s), depth (m, positive down), var (m^2).
        """
    @typing.overload
    def add_dvl(self, sample: DvlSample) -> None:
        """
        A DVL sample (DvlSample).
        """
    @typing.overload
    def add_dvl(self, t: typing.SupportsFloat | typing.SupportsIndex, v_body: numpy.typing.ArrayLike, valid: bool = True, cov: numpy.typing.ArrayLike | None = None) -> None:
        """
        Bottom velocity: t (s), v_body (3,) m/s FLU, valid flag, cov (3, 3) (m/s)^2 or None.
        Wrong shapes raise ValueError before anything is counted.
        """
    @typing.overload
    def add_fix(self, fix: PositionFix) -> None:
        """
        A position fix (PositionFix), stamped at its measurement time; late ones re-run the history.
        """
    @typing.overload
    def add_fix(self, t: typing.SupportsFloat | typing.SupportsIndex, position: numpy.typing.ArrayLike, cov: numpy.typing.ArrayLike, source: str = '') -> None:
        """
        Position fix: t (s, measurement time), position (2,) or (3,) m ENU, cov (2, 2) or (3, 3) m^2.
        """
    @typing.overload
    def add_imu(self, sample: ImuSample) -> None:
        """
        A heading sample (ImuSample).  Non-finite t or yaw: counted and ignored.
        """
    @typing.overload
    def add_imu(self, t: typing.SupportsFloat | typing.SupportsIndex, yaw: typing.SupportsFloat | typing.SupportsIndex, yaw_rate: typing.SupportsFloat | typing.SupportsIndex = ..., yaw_var: typing.SupportsFloat | typing.SupportsIndex = ..., yaw_rate_var: typing.SupportsFloat | typing.SupportsIndex = ..., roll: typing.SupportsFloat | typing.SupportsIndex = ..., pitch: typing.SupportsFloat | typing.SupportsIndex = ...) -> None:
        """
        Heading sample: t (s), yaw (rad, ENU), yaw_rate (rad/s, body z up), variances (NaN: unknown).
        """
    def flush(self) -> list[EstimateOutput]:
        """
        End of input: drop samples that can never get a heading (counted), return the outputs.
        """
    def fusion_history(self) -> typing.Any:
        """
        The fusion's recorded history (record_fusion_history) as a dict of arrays over its m steps, or
        None when the fusion is off: t (m,) s (the fix or DVL sample that made the step), kind (m,) 0 a
        prediction (an interval, or a gap's unknown motion), 1 an update (a fix taken), 2 a reset (a
        re-alignment or recovery, the alignment, a position-only update before it); x (m, 4) the
        total state after the step [x (m), y (m), heading offset (rad), DVL scale]; P (m, 4, 4) its
        covariance; F, Q (m, 4, 4): the error state's transition and process noise (an update: I, 0).
        """
    def poll(self) -> list[EstimateOutput]:
        """
        Outputs produced since the last poll, oldest first.
        """
    def poll_fixes(self) -> dict[str, typing.Any]:
        """
        Fix records produced since the last call, as a dict of arrays: t, x, y, z, source, grid, ekf,
        fusion (FixDecision codes), grid_mahalanobis, ekf_mahalanobis, fusion_mahalanobis, late, revision.
        """
    def position_covariance(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 2]"]:
        """
        (2, 2) m^2 covariance of the grid / dead-reckoning position now (world ENU).
        """
    def record_fusion_history(self, on: bool) -> None:
        """
        Turns the fusion's history recorder on or off (off by default; for the offline smoother:
        switch it on before the first input).  No effect when the fusion is off.
        """
    def run(self, imu_t: numpy.typing.ArrayLike, imu_yaw: numpy.typing.ArrayLike, imu_yaw_rate: numpy.typing.ArrayLike, imu_yaw_var: numpy.typing.ArrayLike, imu_yaw_rate_var: numpy.typing.ArrayLike, dvl_t: numpy.typing.ArrayLike, dvl_v_body: numpy.typing.ArrayLike, dvl_valid: numpy.typing.ArrayLike, dvl_cov: numpy.typing.ArrayLike, snapshot_times: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex] = [], flush: bool = True, *, imu_roll: numpy.typing.ArrayLike | None = None, imu_pitch: numpy.typing.ArrayLike | None = None, fix_t: numpy.typing.ArrayLike | None = None, fix_xyz: numpy.typing.ArrayLike | None = None, fix_cov: numpy.typing.ArrayLike | None = None, fix_source: list[str] | None = None, depth_t: numpy.typing.ArrayLike | None = None, depth: numpy.typing.ArrayLike | None = None, depth_var: numpy.typing.ArrayLike | None = None) -> dict[str, typing.Any]:
        """
        Batch replay in C++ without the GIL: the attitude series (m,), DVL series (n,) and optional fix
        (k,) and depth series merged by stamp (attitude, depth, fixes, DVL on equal stamps), fed exactly
        as the add_* calls one by one would be.  dvl_v_body (n, 3) m/s FLU; dvl_valid (n,) bool; dvl_cov
        (n, 3, 3) (m/s)^2 (NaN: unknown); imu_roll, imu_pitch (m,) rad or None; fix_t (k,) s
        (measurement time), fix_xyz (k, 3) m ENU (z NaN: none), fix_cov (k, 3, 3) m^2, fix_source [str];
        depth_t, depth (m, positive down), depth_var (m^2, or None).
        snapshot_times (s, ascending): after the first output at or after each, the activity is recorded.
        flush: end of input after these samples (call with False for all but the last chunk).
        Returns a dict of arrays over the outputs produced: t, valid, in_gap, revision, heading,
        heading_var, v_body, dvl_cov (n, 3, 3), grid_xy, dr_xy (n, 2), grid_cov, dr_cov (n, 2, 2), z,
        z_var, ekf_state (n, 6) and ekf_cov (n, 6, 6) (None when the EKF is off), fusion_xy (n, 2),
        fusion_cov (n, 2, 2), heading_offset, heading_offset_var, dvl_scale, dvl_scale_var (None when the
        fusion is off); snapshots: [(t, (ny, nx) activity), ...]; fixes: the fix records (see poll_fixes).
        """
    @property
    def counters(self) -> EstimatorCounters:
        """
        EstimatorCounters (a copy).
        """
    @property
    def dead_reckoning_position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        """
        (2,) m, world ENU: dead reckoning of the same velocities now.
        """
    @property
    def ekf(self) -> typing.Any:
        """
        A copy of the EKF baseline now, or None when it is off.
        """
    @property
    def gaps(self) -> list[tuple[float, float]]:
        """
        [(t_last_valid, t), ...] s: DVL gaps longer than max_gap_s that were not bridged.
        """
    @property
    def grid_position(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[2, 1]"]:
        """
        (2,) m, world ENU: the grid-cell estimate now.
        """
    @property
    def integrator(self) -> PathIntegrator:
        """
        The PathIntegrator driving the grid cells (shared).
        """
    @property
    def module_count(self) -> int:
        """
        Grid modules of the grid estimate.
        """
    @property
    def pending_count(self) -> int:
        """
        DVL samples waiting for a heading at or after their stamp.
        """
class GridModules:
    """
    Several grid modules (networks of different spacings and orientations) driven by one velocity,
    and the position their phases encode together (Fiete et al. 2008; Mathis et al. 2012).
    
    spacings (m, one per module; the grid spacing of module m is 1 / alpha_m) with orientations
    beta + m * orientation_step (rad), each on an nx x ny sheet; network parameters (I, T, sigma,
    tau, noise_std, seed: module m gets seed + m) and settling as GridCellNetwork / PathIntegrator;
    phase_tolerance (sheet units) and decode_range_m (m, the side of the square searched around the
    anchor, or around the hint by decode_near) for the decoder.  The modules are anchored at
    `position` (m, ENU).  Not thread-safe; update_many releases the GIL and runs module by module
    (each through all rows while its network is in cache; the same result as row by row).
    """
    @staticmethod
    def default_spacings(M: typing.SupportsInt | typing.SupportsIndex, finest: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> list[float]:
        """
        M spacings (m) from `finest`, each sqrt(2) larger.
        """
    @staticmethod
    def theoretical_range(spacings: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], beta: typing.SupportsFloat | typing.SupportsIndex = 0.0, orientation_step: typing.SupportsFloat | typing.SupportsIndex = 0.12217304763960307, tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.05) -> float:
        """
        The expected unambiguous range (m) for incommensurate lattices, comparable with unambiguous_range:
        half the side of the square expected to hold one accidental match.
        """
    @staticmethod
    def unambiguous_range(spacings: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], beta: typing.SupportsFloat | typing.SupportsIndex = 0.0, orientation_step: typing.SupportsFloat | typing.SupportsIndex = 0.12217304763960307, tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.05, search_limit: typing.SupportsFloat | typing.SupportsIndex = 5000.0) -> float:
        """
        Side (m) of the largest square decoded unambiguously: the Chebyshev distance of the nearest
        displacement at which every module's phase repeats within tolerance (inf beyond search_limit).
        """
    def __init__(self, spacings: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex] = [1.0, 1.4142135623730951, 2.0, 2.8284271247461903, 4.0], beta: typing.SupportsFloat | typing.SupportsIndex = 0.0, orientation_step: typing.SupportsFloat | typing.SupportsIndex = 0.12217304763960307, nx: typing.SupportsInt | typing.SupportsIndex = 30, ny: typing.SupportsInt | typing.SupportsIndex = 30, I: typing.SupportsFloat | typing.SupportsIndex = 0.3, T: typing.SupportsFloat | typing.SupportsIndex = 0.05, sigma: typing.SupportsFloat | typing.SupportsIndex = 0.24, tau: typing.SupportsFloat | typing.SupportsIndex = 0.95, noise_std: typing.SupportsFloat | typing.SupportsIndex = 0.0, seed: typing.SupportsInt | typing.SupportsIndex = 0, settle_steps: typing.SupportsInt | typing.SupportsIndex = 300, settle_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-12, max_shift: typing.SupportsFloat | typing.SupportsIndex = 0.1, phase_tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.05, decode_range_m: typing.SupportsFloat | typing.SupportsIndex = 500.0, position: numpy.typing.ArrayLike = (0.0, 0.0)) -> None:
        ...
    def __repr__(self) -> str:
        ...
    def decode(self) -> dict[str, typing.Any]:
        """
        The position (2,) m the phases encode, by a global search: a dict with position, max_residual
        (sheet units), sum_squares, runner_up (the best elsewhere), candidates, ambiguous (another position
        in the square is consistent too: the square is larger than the unambiguous range), confident
        (consistent within the tolerance and not ambiguous).
        """
    def decode_near(self, hint: numpy.typing.ArrayLike) -> dict[str, typing.Any]:
        """
        As decode, from a hint (2,) m (the search only when the hint does not check out).
        """
    def module(self, k: typing.SupportsInt | typing.SupportsIndex) -> PathIntegrator:
        """
        Module k's PathIntegrator (and its network).
        """
    def phase_deltas(self) -> list[numpy.typing.NDArray[numpy.float64]]:
        """
        Each module's phase change (2,) since the anchor, sheet units.
        """
    def reanchor(self, position: numpy.typing.ArrayLike) -> None:
        """
        Place-cell feedback: every module's bump moved so its phase encodes position (2,) m.
        """
    def shift(self, dx: numpy.typing.ArrayLike) -> None:
        """
        Every module's bump moved by dx (2,) m: a place-cell correction.
        """
    def update(self, vx: typing.SupportsFloat | typing.SupportsIndex, vy: typing.SupportsFloat | typing.SupportsIndex, dt: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        World velocity (m/s, ENU) over dt (s) into every module.
        """
    def update_many(self, velocities: numpy.typing.ArrayLike, dt: numpy.typing.ArrayLike) -> None:
        """
        Rows of world velocities (n, 2) m/s with dt (n,) or scalar s into every module, in C++ without the GIL.
        """
    @property
    def anchor(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        Where the modules were anchored (2,) m.
        """
    @property
    def orientations(self) -> list[float]:
        """
        Orientations beta (rad), one per module.
        """
    @property
    def size(self) -> int:
        """
        Number of modules.
        """
    @property
    def spacings(self) -> list[float]:
        """
        Grid spacings (m), one per module.
        """
class RtsSmoother:
    """
    Fixed-interval Rauch-Tung-Striebel smoother (Rauch, Tung, Striebel 1965; Saerkkae 2013): the
    backward pass over a Kalman filter's recorded history, for a state of any dimension n
    (docs/model.md, eqs. 110-112).  The states may be an error-state filter's total states.
    """
    def __init__(self, dim: typing.SupportsInt | typing.SupportsIndex, angles: collections.abc.Sequence[typing.SupportsInt | typing.SupportsIndex] = []) -> None:
        """
        dim: the state dimension n (>= 1); angles: indices of the components that are angles (rad),
        whose smoothing differences are wrapped to [-pi, pi].
        """
    def smooth(self, F: numpy.typing.ArrayLike, x_pred: numpy.typing.ArrayLike, P_pred: numpy.typing.ArrayLike, x_filt: numpy.typing.ArrayLike, P_filt: numpy.typing.ArrayLike) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        """
        The backward pass over N time points (in C++ without the GIL).  x_filt (N, n), P_filt (N, n, n):
        the filter's state and covariance at each point (after its measurement, if any); F (N, n, n),
        x_pred (N, n), P_pred (N, n, n): row k >= 1 the transition from point k - 1 and the prediction of
        point k from it (row 0 is not used).  Returns (x_smoothed (N, n), P_smoothed (N, n, n)).
        ValueError on a wrong shape or a non-finite value; RuntimeError when a predicted covariance
        is not positive semi-definite.
        """
    @property
    def angles(self) -> list[int]:
        ...
    @property
    def dim(self) -> int:
        ...
def distance_exact(d: numpy.typing.ArrayLike) -> float:
    """
    ||d||_tri: distance from the sheet vector d, shape (2,), to the nearest lattice point (sheet units).
    """
def distance_guanella7(d: numpy.typing.ArrayLike) -> float:
    """
    Guanella 2007's 7-shift distance min_k ||d + s_k|| of the sheet vector d, shape (2,), with s_k in
    {(0, 0), (+-1/2, +-sqrt(3)/2), (+-1, 0)} (sheet units); equals distance_exact for small d.
    """
def nearest_image(d: numpy.typing.ArrayLike) -> numpy.typing.NDArray[numpy.float64]:
    """
    Shortest representative of the sheet vector d, shape (2,), on the twisted torus: d minus its
    nearest lattice point.  Sheet units; returns shape (2,).
    """
def set_simd_backend(name: typing.Literal['auto', 'avx2', 'generic']) -> None:
    """
    Select 'auto', 'avx2' or 'generic' for the whole process (e.g. for bit-identical results on
    different CPUs; the sets differ by rounding only).  Raises ValueError for an unknown name or
    one this CPU cannot run.  Call it while no network is stepping.
    """
def simd_backend() -> str:
    """
    The kernel set in use (chosen at first use from $GRIDNAV_SIMD, default 'auto' = the fastest).
    """
def simd_backends() -> list[str]:
    """
    Kernel sets this build can run on this CPU, fastest first: ['avx2', 'generic'] or ['generic'].
    """
__version__: str = '0.1.0'
