"""gridnav C++ core: twisted-torus grid-cell network, bump decoder, path integrator, EKF baseline.

Type stub of the pybind11 module built from bindings/*.cpp.  Arrays are float64; array-like inputs
(lists, tuples, other dtypes) are converted.  Wrong shapes or invalid values raise ValueError.
"""
from __future__ import annotations

from typing import Dict, Literal, Optional, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike

__version__: str

def nearest_image(d: ArrayLike) -> FloatArray:
    """Shortest representative (2,) of the sheet vector d (2,) on the twisted torus (sheet units)."""

def distance_exact(d: ArrayLike) -> float:
    """||d||_tri: distance from d (2,) to the nearest lattice point (sheet units)."""

def distance_guanella7(d: ArrayLike) -> float:
    """Guanella 2007's 7-shift distance min_k ||d + s_k|| for d (2,) (sheet units)."""

def simd_backends() -> list[str]:
    """Kernel sets this build can run on this CPU, fastest first: ['avx2', 'generic'] or ['generic']."""

def simd_backend() -> str:
    """The kernel set in use (chosen at first use from $GRIDNAV_SIMD; default 'auto' = the fastest)."""

def set_simd_backend(name: Literal["auto", "avx2", "generic"]) -> None:
    """Select the kernel set for the whole process (the sets differ by rounding only, ~1e-16).

    Raises ValueError for an unknown name or one this CPU cannot run.  Call it while no network is stepping.
    """

class GridCellNetwork:
    """Twisted-torus continuous attractor network (Guanella et al. 2007), N = nx * ny rate cells.

    Cell (ix, iy) sits at ((ix + 0.5)/nx, sqrt(3)/2 (iy + 0.5)/ny), flat index iy * nx + ix.
    w_ij(u) = I exp(-||c_i - c_j + u||^2 / sigma^2) - T; the bump moves by +u per step.
    State is (a, log s) with the literal activity A = s a, sum(a) = 1.
    """

    def __init__(
        self,
        nx: int = 30,
        ny: int = 30,
        I: float = 0.3,
        T: float = 0.05,
        sigma: float = 0.24,
        tau: float = 0.95,
        metric: Literal["exact", "guanella7"] = "exact",
        method: Literal["fft", "dense"] = "fft",
        seed: int = 0,
    ) -> None:
        """nx even >= 4, ny >= 4, I > 0, 0 <= T < I, 0 < sigma <= 2, 0 <= tau <= 1, seed >= 0;
        guanella7 needs method="dense"."""
    def step(self, u: ArrayLike) -> None:
        """One iteration with bump shift u (2,), sheet units."""
    def step_many(self, U: ArrayLike) -> None:
        """Successive iterations with the rows of U (n, 2) as shifts; releases the GIL."""
    @property
    def activity(self) -> FloatArray:
        """Normalized activity a, shape (N,), flat index iy * nx + ix, sums to 1."""
    @property
    def log_scale(self) -> float:
        """log s, where the literal A = s * a."""
    def literal_activity(self) -> FloatArray:
        """The paper's activity A = exp(log_scale) * a, shape (N,); OverflowError if not representable."""
    def set_activity(self, A: ArrayLike) -> None:
        """Set the literal activity A (N,): non-negative, finite, not all zero."""
    def bump_phase(self) -> FloatArray:
        """Bump position (2,) on the sheet from population vectors (sheet units)."""
    def bump_count(self, threshold: float = 0.5) -> int:
        """Connected groups of cells above threshold * max activity, threshold in (0, 1)."""
    def coherence(self) -> FloatArray:
        """|population vector| / sum(a) along b1 and b2, shape (2,)."""
    def weights(self, u: ArrayLike = (0.0, 0.0)) -> FloatArray:
        """Weight matrix w_ij(u), shape (N, N), row i presynaptic."""
    @property
    def cell_positions(self) -> FloatArray:
        """Cell positions c_l, shape (N, 2), sheet units."""
    @property
    def nx(self) -> int: ...
    @property
    def ny(self) -> int: ...
    @property
    def size(self) -> int:
        """N = nx * ny."""
    @property
    def steps(self) -> int:
        """Iterations run so far."""
    @property
    def I(self) -> float: ...
    @property
    def T(self) -> float: ...
    @property
    def sigma(self) -> float: ...
    @property
    def tau(self) -> float: ...
    @property
    def metric(self) -> str: ...
    @property
    def method(self) -> str: ...
    @property
    def seed(self) -> int: ...
    def copy(self) -> GridCellNetwork:
        """An independent copy of the network and its state."""
    def __repr__(self) -> str: ...

class PathIntegrator:
    """Grid-cell path integrator: world (ENU) velocity m/s -> bump shift u = alpha R_beta v dt;
    decoded bump displacement -> position x += gamma R_beta^-1 dA (metres).

    Settles the network on construction (RuntimeError unless a single bump forms).  The network
    is shared: the integrator steps the object passed in.
    """

    def __init__(
        self,
        network: Optional[GridCellNetwork] = None,
        alpha: float = 1.0,
        beta: float = 0.0,
        gamma: Optional[float] = None,
        settle_steps: int = 300,
        max_shift: float = 0.1,
    ) -> None:
        """alpha > 0 sheet units per metre, beta rad, gamma > 0 m per sheet unit (None: 1/alpha),
        settle_steps >= 0, max_shift in (0, 0.25] sheet units."""
    def update(self, vx: float, vy: float, dt: float) -> FloatArray:
        """World-frame velocity (m/s, ENU) over dt >= 0 s; returns the position (2,) in metres."""
    def update_body(self, u: float, v: float, heading: float, dt: float) -> FloatArray:
        """Body velocity (u forward, v left; m/s, FLU) rotated by heading (rad, ENU); position (2,) m."""
    def run(self, velocities: ArrayLike, dt: Union[float, ArrayLike]) -> FloatArray:
        """World velocities (n, 2) m/s with dt (n,) or scalar s; positions (n, 2) m; releases the GIL."""
    def reset(self, position: ArrayLike = (0.0, 0.0)) -> None:
        """Set the position estimate (2,) m and re-anchor to the bump's current phase."""
    @property
    def position(self) -> FloatArray:
        """Position estimate (2,), metres, world frame."""
    @property
    def phase(self) -> FloatArray:
        """Last decoded bump phase (2,), sheet units."""
    @property
    def network(self) -> GridCellNetwork:
        """The GridCellNetwork being driven (shared)."""
    @property
    def alpha(self) -> float: ...
    @property
    def beta(self) -> float: ...
    @property
    def gamma(self) -> float:
        """Effective output scale, metres per sheet unit."""
    @property
    def settle_steps(self) -> int: ...
    @property
    def max_shift(self) -> float: ...
    def __repr__(self) -> str: ...

class Ekf:
    """EKF baseline (robot_localization's planar omnidirectional model) fusing DVL and IMU yaw.

    State (6,): [x m, y m, yaw rad, vx m/s, vy m/s, vyaw rad/s]; position world ENU, velocity body FLU.
    """

    def __init__(
        self,
        *,
        process_noise_covariance: Optional[ArrayLike] = None,
        initial_estimate_covariance: Optional[ArrayLike] = None,
        initial_state: Optional[ArrayLike] = None,
        dvl_rejection_threshold: float = ...,
        yaw_rejection_threshold: float = ...,
        yaw_rate_rejection_threshold: float = ...,
    ) -> None:
        """Q (rate) and P0 as (6, 6) or (6,) diagonal; initial_state (6,); gates in std devs (default inf)."""
    def reset(self, t: float, state: Optional[ArrayLike] = None) -> None:
        """Initialise at time t (s) with state (6,) (default initial_state, else zeros); P = P0."""
    def clear(self) -> None:
        """Back to uninitialised; counters zeroed."""
    def predict(self, t: float) -> None:
        """Propagate to time t (s) >= time; RuntimeError if not initialised."""
    def update_body_velocity(self, t: float, v_body: ArrayLike, cov: ArrayLike) -> bool:
        """DVL update: v_body (2,) m/s body FLU, cov (2, 2) (m/s)^2; False if gated out."""
    def update_yaw(self, t: float, yaw: float, var: float) -> bool:
        """IMU heading update: yaw rad (world ENU), var rad^2; False if gated out."""
    def update_yaw_rate(self, t: float, rate: float, var: float) -> bool:
        """IMU yaw-rate update: rate rad/s about body z, var (rad/s)^2; False if gated out."""
    @overload
    def run(
        self,
        times: ArrayLike,
        kinds: ArrayLike,
        values: ArrayLike,
        variances: ArrayLike,
        return_covariance: Literal[False] = False,
    ) -> FloatArray:
        """Replay n measurements (times (n,), kinds (n,) 0 dvl/1 yaw/2 yaw_rate, values (n, 2),
        variances (n, 3)) without the GIL; states (n, 6), and covariances (n, 6, 6) if requested."""
    @overload
    def run(
        self,
        times: ArrayLike,
        kinds: ArrayLike,
        values: ArrayLike,
        variances: ArrayLike,
        return_covariance: Literal[True],
    ) -> Tuple[FloatArray, FloatArray]: ...
    @property
    def state(self) -> FloatArray:
        """(6,) [x, y, yaw, vx, vy, vyaw] (a copy)."""
    @property
    def covariance(self) -> FloatArray:
        """(6, 6) state covariance (a copy)."""
    @property
    def time(self) -> Optional[float]:
        """Filter time in s, or None before initialisation."""
    @property
    def initialized(self) -> bool: ...
    @property
    def position(self) -> FloatArray:
        """(2,) [x, y] m, world ENU."""
    @property
    def yaw(self) -> float:
        """Heading in rad, CCW from world x (east), in (-pi, pi]."""
    @property
    def accepted_counts(self) -> Dict[str, int]:
        """{'dvl', 'yaw', 'yaw_rate'} -> updates applied."""
    @property
    def rejected_counts(self) -> Dict[str, int]:
        """{'dvl', 'yaw', 'yaw_rate'} -> updates rejected by the gates."""
    @property
    def process_noise_covariance(self) -> FloatArray:
        """(6, 6) Q, per second (a copy)."""
    @property
    def initial_estimate_covariance(self) -> FloatArray:
        """(6, 6) P0 (a copy)."""
    @property
    def initial_state(self) -> Optional[FloatArray]:
        """(6,) initial state, or None."""
    @property
    def dvl_rejection_threshold(self) -> float: ...
    @property
    def yaw_rejection_threshold(self) -> float: ...
    @property
    def yaw_rate_rejection_threshold(self) -> float: ...
    def __copy__(self) -> Ekf: ...
    def __deepcopy__(self, memo: dict) -> Ekf: ...
    def __repr__(self) -> str: ...
