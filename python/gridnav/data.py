"""Sensor and trajectory containers shared by the simulator, the log readers and the estimators.

Frames follow ROS REP-103 unless stated: world ENU (x east, y north, yaw counter-clockwise
from x), body FLU (x forward, y left, z up). Readers convert NED/FRD logs into these frames
before filling the containers, so every estimator sees one convention.

All arrays are NumPy float64 (bool for masks); times are seconds on one clock (header
stamps by default), strictly increasing after a reader has cleaned them.

One sample, wherever it comes from (a log, the simulator, a live ROS message), is the C++ core's
``gridnav.DvlSample`` / ``gridnav.ImuSample``; the containers here are batches of them
(``DvlSamples.sample(i)``, iteration), and the streaming estimator takes either form.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, Optional

import numpy as np

from ._core import DepthSample, DvlSample, ImuSample, PositionFix


@dataclass
class DvlSamples:
    """Bottom-track velocity of the vehicle, in the vehicle body frame (FLU).

    t: (n,) s. v_body: (n, 3) m/s, already rotated from the DVL's mounting into the body
    frame. valid: (n,) bool, False for samples the DVL flagged (never integrated).
    cov: (n, 3, 3) (m/s)^2 in the body frame. fom: (n,) m/s figure of merit where the
    source has one (A50), else NaN. altitude: (n,) m where known, else NaN.
    """

    t: np.ndarray
    v_body: np.ndarray
    valid: np.ndarray
    cov: np.ndarray
    fom: Optional[np.ndarray] = None
    altitude: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        n = len(self.t)
        self.t = np.asarray(self.t, dtype=float).reshape(n)
        self.v_body = np.asarray(self.v_body, dtype=float).reshape(n, 3)
        self.valid = np.asarray(self.valid, dtype=bool).reshape(n)
        self.cov = np.asarray(self.cov, dtype=float).reshape(n, 3, 3)
        self.fom = np.full(n, np.nan) if self.fom is None else np.asarray(self.fom, float).reshape(n)
        self.altitude = (np.full(n, np.nan) if self.altitude is None
                         else np.asarray(self.altitude, float).reshape(n))

    def __len__(self) -> int:
        return len(self.t)

    def sample(self, i: int) -> DvlSample:
        """Row i as a DvlSample (the estimator's type)."""
        return DvlSample(float(self.t[i]), self.v_body[i], bool(self.valid[i]), self.cov[i])

    def __iter__(self) -> Iterator[DvlSample]:
        return (self.sample(i) for i in range(len(self)))


@dataclass
class ImuSamples:
    """Attitude and yaw rate of the vehicle body in the world frame (ENU / FLU).

    t: (m,) s. yaw: (m,) rad, heading of body x counter-clockwise from world x (east),
    in (-pi, pi]. yaw_rate: (m,) rad/s about body z (up); NaN where the source has none.
    yaw_var: (m,) rad^2 and yaw_rate_var: (m,) (rad/s)^2, the reported variances (NaN if
    unknown; the estimators then use their configured defaults).
    roll, pitch: (m,) rad where known, else NaN: with yaw the ZYX Euler angles of body FLU in
    world ENU (R = Rz(yaw) Ry(pitch) Rx(roll)); the estimators rotate the DVL velocity with the
    full attitude where they are given.
    """

    t: np.ndarray
    yaw: np.ndarray
    yaw_rate: Optional[np.ndarray] = None
    yaw_var: Optional[np.ndarray] = None
    yaw_rate_var: Optional[np.ndarray] = None
    roll: Optional[np.ndarray] = None
    pitch: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        m = len(self.t)
        self.t = np.asarray(self.t, dtype=float).reshape(m)
        self.yaw = np.asarray(self.yaw, dtype=float).reshape(m)
        for name in ("yaw_rate", "yaw_var", "yaw_rate_var", "roll", "pitch"):
            value = getattr(self, name)
            setattr(self, name, np.full(m, np.nan) if value is None
                    else np.asarray(value, dtype=float).reshape(m))

    def __len__(self) -> int:
        return len(self.t)

    def sample(self, i: int) -> ImuSample:
        """Row i as an ImuSample (the estimator's type)."""
        return ImuSample(float(self.t[i]), float(self.yaw[i]), float(self.yaw_rate[i]), float(self.yaw_var[i]),
                         float(self.yaw_rate_var[i]), float(self.roll[i]), float(self.pitch[i]))

    def __iter__(self) -> Iterator[ImuSample]:
        return (self.sample(i) for i in range(len(self)))


@dataclass
class PositionFixes:
    """Absolute position fixes (USBL, GPS in local ENU, markers), world ENU, stamped at the time
    of measurement.

    t: (k,) s. xyz: (k, 3) m (z NaN where the fix has none). cov: (k, 3, 3) m^2 (the z row and
    column NaN where there is no z). source: (k,) names (topic or file) as a list of str.
    arrival: (k,) s, when each fix became available (NaN = at its measurement time): lets a
    replay feed delayed fixes as a live system would get them.
    """

    t: np.ndarray
    xyz: np.ndarray
    cov: np.ndarray
    source: Optional[list] = None
    arrival: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        k = len(self.t)
        self.t = np.asarray(self.t, dtype=float).reshape(k)
        self.xyz = np.asarray(self.xyz, dtype=float).reshape(k, 3)
        self.cov = np.asarray(self.cov, dtype=float).reshape(k, 3, 3)
        self.source = [""] * k if self.source is None else [str(s) for s in self.source]
        if len(self.source) != k:
            raise ValueError(f"PositionFixes: source has {len(self.source)} entries, t has {k}")
        self.arrival = np.full(k, np.nan) if self.arrival is None else np.asarray(self.arrival, float).reshape(k)

    def __len__(self) -> int:
        return len(self.t)

    def sample(self, i: int) -> PositionFix:
        """Row i as a PositionFix (the estimator's type)."""
        return PositionFix(float(self.t[i]), self.xyz[i], self.cov[i], self.source[i])

    def __iter__(self) -> Iterator[PositionFix]:
        return (self.sample(i) for i in range(len(self)))


@dataclass
class DepthSamples:
    """Depth below the surface (pressure sensor), positive down (z = -depth in world ENU).

    t: (k,) s. depth: (k,) m. var: (k,) m^2, NaN where unknown (the estimator's default then).
    """

    t: np.ndarray
    depth: np.ndarray
    var: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        k = len(self.t)
        self.t = np.asarray(self.t, dtype=float).reshape(k)
        self.depth = np.asarray(self.depth, dtype=float).reshape(k)
        self.var = np.full(k, np.nan) if self.var is None else np.asarray(self.var, float).reshape(k)

    def __len__(self) -> int:
        return len(self.t)

    def sample(self, i: int) -> DepthSample:
        """Row i as a DepthSample (the estimator's type)."""
        return DepthSample(float(self.t[i]), float(self.depth[i]), float(self.var[i]))

    def __iter__(self) -> Iterator[DepthSample]:
        return (self.sample(i) for i in range(len(self)))


@dataclass
class Trajectory:
    """A reference trajectory (simulator truth or a logged reference), world ENU.

    t: (k,) s. xy: (k, 2) m. yaw: (k,) rad (NaN where unknown).
    v_body: (k, 2) m/s surge/sway where known (NaN otherwise). z: (k,) m, up (NaN where unknown).
    """

    t: np.ndarray
    xy: np.ndarray
    yaw: Optional[np.ndarray] = None
    v_body: Optional[np.ndarray] = None
    z: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        k = len(self.t)
        self.t = np.asarray(self.t, dtype=float).reshape(k)
        self.xy = np.asarray(self.xy, dtype=float).reshape(k, 2)
        self.yaw = np.full(k, np.nan) if self.yaw is None else np.asarray(self.yaw, float).reshape(k)
        self.v_body = (np.full((k, 2), np.nan) if self.v_body is None
                       else np.asarray(self.v_body, float).reshape(k, 2))
        self.z = np.full(k, np.nan) if self.z is None else np.asarray(self.z, float).reshape(k)

    def __len__(self) -> int:
        return len(self.t)

    def distance(self) -> float:
        """Path length in metres (sum of straight segments between samples)."""
        if len(self.t) < 2:
            return 0.0
        return float(np.sum(np.hypot(*np.diff(self.xy, axis=0).T)))


@dataclass
class SensorLog:
    """Everything an estimator run needs: DVL, IMU, optional fixes and depth, optional
    reference, and what was read.

    report: counters and notes from the reader or simulator (messages per topic, skipped
    invalid samples, gaps, reordered stamps ...), printed in replay summaries.
    """

    dvl: DvlSamples
    imu: ImuSamples
    truth: Optional[Trajectory] = None
    name: str = "log"
    report: dict = field(default_factory=dict)
    fixes: Optional[PositionFixes] = None
    depth: Optional[DepthSamples] = None

    def shifted(self, dt: float) -> "SensorLog":
        """A copy with every time (samples, fix arrivals, reference) moved by dt seconds."""
        import copy
        out = copy.deepcopy(self)
        for samples in (out.dvl, out.imu, out.truth, out.fixes, out.depth):
            if samples is not None:
                samples.t = samples.t + dt
        if out.fixes is not None:
            out.fixes.arrival = out.fixes.arrival + dt
        return out
