"""Frame conventions and the one conversion chain shared by every reader and the ROS node.

Conventions used throughout (and in the docstrings below):

- Quaternions are ``(x, y, z, w)``, Hamilton, unit, as in ROS ``geometry_msgs/Quaternion``
  (and scipy's ``Rotation``, which does the quaternion and matrix algebra here).
  ``R(q)`` maps a vector expressed in the child frame into the parent frame.
- Roll, pitch, yaw: ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (ROS/tf ``setRPY``: rotations about
  the fixed x, then y, then z axis). Note that ``static_transform_publisher`` takes its
  arguments in the order ``yaw pitch roll``; every string and function here takes
  ``roll, pitch, yaw``.
- World frames: ``"enu"`` (REP-103: x east, y north, z up; yaw counter-clockwise from east) or
  ``"ned"`` (x north, y east, z down; yaw clockwise from north).
  ``R_ENU_NED = [[0,1,0],[1,0,0],[0,0,-1]]`` (x_enu = y_ned, y_enu = x_ned, z_enu = -z_ned).
- Body frames: ``"flu"`` (REP-103: x forward, y left, z up) or ``"frd"`` (x forward, y right,
  z down; the Water Linked A50 and ArduSub use FRD with NED). ``R_FLU_FRD = diag(1, -1, -1)``,
  a 180 deg roll, its own inverse.

The chain (``C = R_FLU_FRD`` when the sensor's body convention is ``"frd"``, else identity;
``A = R_ENU_NED`` when the IMU's world convention is ``"ned"``, else identity). Each sensor has
its own conventions: the DVL's body convention is ``frames.dvl_frames`` (``dvl_body``, default
``body``), the IMU's ``frames.imu_frames`` (``imu_world``/``imu_body``, default ``world``/
``body``); positions and odometry use ``world``/``body``:

- DVL velocity, sensor frame to vehicle body FLU::

      v_body = R_body_dvl @ C @ v_sensor            cov_body = M @ cov_sensor @ M.T,  M = R_body_dvl @ C

- IMU orientation ``q`` (the IMU frame in the world frame, both in the source conventions)::

      R_enu_imu  = A @ R(q) @ C                     (re-express both frames in REP-103 axes)
      R_enu_body = R_enu_imu @ R_body_imu.T         (undo the IMU mounting)
      yaw = atan2(R_enu_body[1, 0], R_enu_body[0, 0])

  For a level FRD vehicle in a NED world, ``A = Rz(pi/2) @ C`` so
  ``A @ Rz(psi) @ C = Rz(pi/2) @ Rz(-psi)``: ``yaw_enu = pi/2 - yaw_ned`` (pitch changes sign,
  roll is unchanged).  The x axis is the same in FLU and FRD, so the yaw result does not depend
  on the body convention; roll, pitch and the yaw rate do.

- IMU angular velocity (body rates in the IMU frame)::

      omega_body = R_body_imu @ C @ omega_sensor    r = omega_body[2]   (rad/s about body z, up)

Mountings are ``R_body_sensor`` between the vehicle body frame (``base_link``, FLU) and the sensor
frame *after* its axes were re-expressed in the REP-103 convention by ``C``, i.e. the rotation a
robot_localization user gives as the static TF ``base_link -> dvl_link``. If that static TF
already contains the FRD flip (a 180 deg roll for an A50 whose raw FRD output is published
unchanged), keep ``body="flu"`` so the flip is not applied twice.

Out of scope: lever arms. A DVL mounted at ``r`` from the vehicle's centre of rotation measures
``v + omega x r``; the ``omega x r`` term is not removed here (for a BlueROV2 turning at
0.5 rad/s with the DVL 0.2 m off centre it is 0.1 m/s sideways while turning).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Optional, Tuple, Union

import numpy as np
from scipy.spatial.transform import Rotation

from ..angles import wrap_angle

#: Conservative DVL velocity std (m/s) used where a message carries no usable covariance
#: (TwistStamped, an all-zero or all -1 covariance, an A50 message with a non-positive fom).
DEFAULT_DVL_STD = 0.02

R_ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
R_FLU_FRD = np.diag([1.0, -1.0, -1.0])
_IDENTITY = np.eye(3)

WORLD_FRAMES = ("enu", "ned")
BODY_FRAMES = ("flu", "frd")


# ---------------------------------------------------------------------------------------------
# Quaternions, rotation matrices, roll-pitch-yaw (scipy's Rotation, vectorised over leading axes)
# ---------------------------------------------------------------------------------------------

def _rotations(fn, a: np.ndarray, tail: int, out_tail: Tuple[int, ...]) -> np.ndarray:
    """fn(a flattened to (n, *a.shape[-tail:])) reshaped to a's leading axes + out_tail.

    scipy's Rotation takes one item or a flat stack; this gives the functions below any
    leading shape, the empty stack included.
    """
    lead = a.shape[:a.ndim - tail]
    flat = a.reshape((-1,) + a.shape[a.ndim - tail:])
    out = fn(flat) if flat.shape[0] else np.empty((0,) + out_tail)
    return out.reshape(lead + out_tail)


def rpy_to_matrix(roll, pitch, yaw) -> np.ndarray:
    """Rotation matrices Rz(yaw) @ Ry(pitch) @ Rx(roll). Angles in rad, broadcastable; (..., 3, 3)."""
    rpy = np.stack(np.broadcast_arrays(np.asarray(roll, float), np.asarray(pitch, float),
                                       np.asarray(yaw, float)), axis=-1)
    # scipy's lower-case "xyz" is extrinsic: about fixed x, then y, then z = Rz Ry Rx.
    return _rotations(lambda e: Rotation.from_euler("xyz", e).as_matrix(), rpy, 1, (3, 3))


def matrix_to_rpy(matrix) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`rpy_to_matrix`: (roll, pitch, yaw) in rad for (..., 3, 3) matrices.

    yaw and roll in (-pi, pi], pitch in [-pi/2, pi/2]. At pitch = +-pi/2 yaw and roll are not
    separable (gimbal lock): scipy warns and puts the whole turn into roll (yaw 0); underwater
    vehicles do not operate there.
    """
    m = np.asarray(matrix, dtype=float)
    rpy = _rotations(lambda r: Rotation.from_matrix(r).as_euler("xyz"), m, 2, (3,))
    roll, pitch, yaw = wrap_angle(rpy[..., 0]), rpy[..., 1], wrap_angle(rpy[..., 2])
    if rpy.ndim == 1:  # one matrix: NumPy scalars, as for arrays of one more dimension
        return np.float64(roll), np.float64(pitch), np.float64(yaw)
    return roll, pitch, yaw


def quat_normalize(q) -> np.ndarray:
    """Unit quaternions (..., 4) (x, y, z, w). Raises ValueError for a zero or non-finite quaternion."""
    q = np.asarray(q, dtype=float)
    if q.shape[-1:] != (4,):
        raise ValueError(f"q must have shape (..., 4) (x, y, z, w), got {q.shape}")
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm)) or np.any(norm == 0.0):
        raise ValueError("q must be a finite, non-zero quaternion (x, y, z, w)")
    return q / norm


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) (x, y, z, w); normalised first."""
    return _rotations(lambda f: Rotation.from_quat(f).as_matrix(), quat_normalize(q), 1, (3, 3))


def matrix_to_quat(matrix) -> np.ndarray:
    """Unit quaternions (..., 4) (x, y, z, w), w >= 0, of rotation matrices (..., 3, 3)."""
    q = _rotations(lambda r: Rotation.from_matrix(r).as_quat(), np.asarray(matrix, dtype=float),
                   2, (4,))
    return np.where(q[..., 3:] < 0.0, -q, q)


def quat_from_rpy(roll, pitch, yaw) -> np.ndarray:
    """Quaternions (..., 4) (x, y, z, w) of Rz(yaw) @ Ry(pitch) @ Rx(roll); angles in rad.

    The product of the three axis quaternions, the sign not normalised (w < 0 is possible).
    """
    rpy = np.stack(np.broadcast_arrays(np.asarray(roll, float), np.asarray(pitch, float),
                                       np.asarray(yaw, float)), axis=-1)
    return _rotations(lambda e: Rotation.from_euler("xyz", e).as_quat(), rpy, 1, (4,))


def rpy_from_quat(q) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(roll, pitch, yaw) in rad of quaternions (..., 4) (x, y, z, w)."""
    return matrix_to_rpy(quat_to_matrix(q))


def yaw_from_quaternion(q_xyzw):
    """Yaw (rad, (-pi, pi]) of the frame's x axis about the parent z axis: atan2(R[1,0], R[0,0]).

    q_xyzw: (4,) or (n, 4), normalised first. No convention change is applied (see
    :func:`imu_orientation_to_yaw` for that). Returns a float for one quaternion.
    """
    m = quat_to_matrix(q_xyzw)
    yaw = wrap_angle(np.arctan2(m[..., 1, 0], m[..., 0, 0]))
    return float(yaw) if np.ndim(yaw) == 0 else yaw


def ned_to_enu_yaw(yaw):
    """ENU yaw (rad) of a NED yaw (rad): pi/2 - yaw, wrapped to (-pi, pi]. Its own inverse.

    NED yaw 0 (facing north) -> pi/2; NED pi/2 (east) -> 0; NED pi/4 (north-east) -> pi/4.
    """
    return wrap_angle(np.pi / 2.0 - np.asarray(yaw, dtype=float))


enu_to_ned_yaw = ned_to_enu_yaw


def frd_to_flu(v) -> np.ndarray:
    """FLU vectors of FRD vectors (..., 3): (x, -y, -z). Its own inverse."""
    return np.asarray(v, dtype=float) * np.array([1.0, -1.0, -1.0])


flu_to_frd = frd_to_flu


def ned_to_enu(p) -> np.ndarray:
    """ENU vectors of NED vectors (..., 3): (y, x, -z). Its own inverse."""
    p = np.asarray(p, dtype=float)
    return np.stack([p[..., 1], p[..., 0], -p[..., 2]], axis=-1)


enu_to_ned = ned_to_enu


# ---------------------------------------------------------------------------------------------
# Sensor mountings and the frame configuration
# ---------------------------------------------------------------------------------------------

_NUMBER_WITH_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(deg|rad)?\s*$")


def _check_rotation(m: np.ndarray, what: str) -> None:
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise ValueError(f"{what} must be a finite 3x3 rotation matrix")
    if np.max(np.abs(m.T @ m - _IDENTITY)) > 1e-6 or np.linalg.det(m) < 0:
        raise ValueError(f"{what} must be orthonormal with determinant +1")


def _is_quarter_turns(angle: float, degrees: bool) -> bool:
    """True if angle (deg or rad) is an exact float multiple of 90 deg (pi/2 rad)."""
    if degrees:
        return angle % 90.0 == 0.0
    k = round(angle / (math.pi / 2.0))
    return angle == k * (math.pi / 2.0) or angle == k * math.pi / 2.0


@dataclass(frozen=True)
class Mounting:
    """Static rotation R_body_sensor of a sensor in the vehicle body frame (both REP-103 axes).

    ``v_body = mounting.matrix @ v_sensor``. Build with :meth:`from_rpy`, :meth:`from_quaternion`,
    :meth:`from_matrix` or :meth:`parse`. An A50 mounted facing backwards is
    ``Mounting.from_rpy(0, 0, 180, degrees=True)`` (sensor x = body -x); upside down is a 180 deg
    roll. ``rotation`` holds the matrix row-major; ``text`` is how it was given (for reports).
    """

    rotation: Tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    text: str = field(default="identity", compare=False)

    def __post_init__(self) -> None:
        m = np.asarray(self.rotation, dtype=float).reshape(3, 3)
        _check_rotation(m, "mounting rotation")
        object.__setattr__(self, "rotation", tuple(float(v) for v in m.ravel()))

    @classmethod
    def identity(cls) -> "Mounting":
        """The sensor is aligned with the body frame."""
        return cls()

    @classmethod
    def from_matrix(cls, matrix, text: Optional[str] = None) -> "Mounting":
        """From R_body_sensor (3, 3), orthonormal with determinant +1."""
        m = np.asarray(matrix, dtype=float)
        _check_rotation(m, "matrix")
        return cls(tuple(m.ravel()), text or "matrix")

    @classmethod
    def from_rpy(cls, roll: float, pitch: float, yaw: float, degrees: bool = False) -> "Mounting":
        """From roll, pitch, yaw (rad, or deg with ``degrees=True``): R = Rz(yaw) Ry(pitch) Rx(roll).

        When every angle is a whole number of quarter turns (exact multiples of 90 deg, or of
        pi/2 in rad) the matrix is the exact signed permutation, entries exactly 0 and +-1.
        """
        angles = [float(roll), float(pitch), float(yaw)]
        if not all(math.isfinite(a) for a in angles):
            raise ValueError("roll, pitch and yaw must be finite")
        m = Rotation.from_euler("xyz", angles, degrees=degrees).as_matrix()
        if all(_is_quarter_turns(a, degrees) for a in angles):
            m = np.rint(m) + 0.0  # scipy leaves ~1e-16 where the exact entry is 0 (+ 0.0: no -0.0)
        unit = "deg" if degrees else "rad"
        text = f"rpy:{angles[0]:g},{angles[1]:g},{angles[2]:g}{unit}"
        return cls(tuple(m.ravel()), text)

    @classmethod
    def from_quaternion(cls, x: float, y: float, z: float, w: float) -> "Mounting":
        """From a quaternion (x, y, z, w) of R_body_sensor; normalised, must be non-zero."""
        q = [float(x), float(y), float(z), float(w)]
        try:
            m = quat_to_matrix(q)
        except ValueError:
            raise ValueError(f"mounting quaternion must be finite and non-zero, got {q}") from None
        return cls(tuple(m.ravel()), f"quat:{q[0]:g},{q[1]:g},{q[2]:g},{q[3]:g}")

    @classmethod
    def parse(cls, text: Union[str, "Mounting", None]) -> "Mounting":
        """Parse a command-line mounting string.

        Accepted forms (spaces allowed):

        - ``""``, ``"identity"``, ``"none"``: no rotation.
        - ``"roll,pitch,yaw"`` or ``"rpy:roll,pitch,yaw"``: radians unless a number carries a
          ``deg`` (or ``rad``) suffix; numbers without a suffix take the unit of those with one,
          so ``"0,0,180deg"`` is a 180 deg yaw. Mixing ``deg`` and ``rad`` is an error.
        - ``"x,y,z,w"`` or ``"quat:x,y,z,w"``: a quaternion, e.g. ``"quat:0,0,1,0"`` (180 deg yaw).
        """
        if isinstance(text, Mounting):
            return text
        if text is None:
            return cls()
        raw = str(text).strip()
        lowered = raw.lower()
        if lowered in ("", "identity", "none"):
            return cls()
        kind = None
        for prefix in ("rpy:", "quat:"):
            if lowered.startswith(prefix):
                kind, lowered = prefix[:-1], lowered[len(prefix):]
        parts = lowered.split(",")
        values, units = [], []
        for part in parts:
            match = _NUMBER_WITH_UNIT.match(part)
            if not match:
                raise ValueError(
                    f"mounting {raw!r}: {part.strip()!r} is not a number; accepted forms: "
                    "'roll,pitch,yaw' (rad, or with a deg suffix, e.g. '0,0,180deg'), "
                    "'rpy:r,p,y', 'quat:x,y,z,w', 'identity'")
            values.append(float(match.group(1)))
            units.append(match.group(2))
        if kind is None:
            kind = {3: "rpy", 4: "quat"}.get(len(values))
        if kind == "rpy" and len(values) == 3:
            given = {u for u in units if u}
            if len(given) > 1:
                raise ValueError(f"mounting {raw!r}: mixes deg and rad; use one unit")
            m = cls.from_rpy(*values, degrees=given == {"deg"})
            return cls(m.rotation, raw)
        if kind == "quat" and len(values) == 4:
            if any(units):
                raise ValueError(f"mounting {raw!r}: a quaternion takes no units")
            m = cls.from_quaternion(*values)
            return cls(m.rotation, raw)
        raise ValueError(f"mounting {raw!r}: expected 3 numbers (roll,pitch,yaw) or 4 "
                         f"(quat x,y,z,w), got {len(values)}")

    @property
    def matrix(self) -> np.ndarray:
        """R_body_sensor, (3, 3), a fresh array."""
        return np.array(self.rotation, dtype=float).reshape(3, 3)

    @property
    def quaternion(self) -> np.ndarray:
        """R_body_sensor as a unit quaternion (4,) (x, y, z, w), w >= 0."""
        return matrix_to_quat(self.matrix)

    @property
    def rpy(self) -> Tuple[float, float, float]:
        """(roll, pitch, yaw) in rad."""
        r, p, y = matrix_to_rpy(self.matrix)
        return float(r), float(p), float(y)

    @property
    def is_identity(self) -> bool:
        return self.rotation == Mounting().rotation

    def __str__(self) -> str:
        return self.text


def _as_mounting(value, name: str) -> Mounting:
    if isinstance(value, Mounting):
        return value
    if value is None or isinstance(value, str):
        try:
            return Mounting.parse(value)
        except ValueError as err:
            raise ValueError(f"{name}: {err}") from None
    raise ValueError(f"{name} must be a Mounting or a mounting string, got {type(value).__name__}")


@dataclass(frozen=True)
class FrameConfig:
    """Conventions of a log's sensors, applied when converting into world ENU / body FLU.

    world: "enu" | "ned", the world frame of position fixes, reference poses and (unless
    ``imu_world`` says otherwise) IMU orientations.
    body: "flu" | "frd", the axis convention of the sensors' own frames (odometry twist and,
    unless ``dvl_body`` / ``imu_body`` say otherwise, DVL velocity and IMU angular velocity and
    orientation).
    dvl_mounting, imu_mounting: :class:`Mounting` (or a string for :meth:`Mounting.parse`),
    R_body_sensor after the body-convention flip; see the module docstring for the chain.
    dvl_body: "flu" | "frd" | None, the DVL's own axis convention (a Water Linked A50: "frd");
    None: ``body``.
    imu_world, imu_body: the IMU's world ("enu" | "ned") and body ("flu" | "frd") conventions
    (an ArduSub autopilot's raw IMU: "ned", "frd"; its REP-103 bridge: "enu", "flu"); None:
    ``world`` / ``body``. These are what ``--dvl-frames`` and ``--imu-frames`` set: a vehicle
    whose DVL and IMU publish in different conventions.
    """

    world: str = "enu"
    body: str = "flu"
    dvl_mounting: Mounting = field(default_factory=Mounting)
    imu_mounting: Mounting = field(default_factory=Mounting)
    dvl_body: Optional[str] = None
    imu_world: Optional[str] = None
    imu_body: Optional[str] = None

    def __post_init__(self) -> None:
        world = str(self.world).lower()
        body = str(self.body).lower()
        if world not in WORLD_FRAMES:
            raise ValueError(f"world must be one of {WORLD_FRAMES}, got {self.world!r}")
        if body not in BODY_FRAMES:
            raise ValueError(f"body must be one of {BODY_FRAMES}, got {self.body!r}")
        object.__setattr__(self, "world", world)
        object.__setattr__(self, "body", body)
        for name, allowed in (("dvl_body", BODY_FRAMES), ("imu_world", WORLD_FRAMES),
                              ("imu_body", BODY_FRAMES)):
            value = getattr(self, name)
            if value is None:
                continue
            if str(value).lower() not in allowed:
                raise ValueError(f"{name} must be one of {allowed} (or None: the shared "
                                 f"setting), got {value!r}")
            object.__setattr__(self, name, str(value).lower())
        object.__setattr__(self, "dvl_mounting", _as_mounting(self.dvl_mounting, "dvl_mounting"))
        object.__setattr__(self, "imu_mounting", _as_mounting(self.imu_mounting, "imu_mounting"))

    @property
    def world_matrix(self) -> np.ndarray:
        """A: world-convention vectors -> ENU (3, 3)."""
        return R_ENU_NED.copy() if self.world == "ned" else _IDENTITY.copy()

    @property
    def body_matrix(self) -> np.ndarray:
        """C: sensor-convention vectors -> REP-103 (FLU) axes (3, 3)."""
        return R_FLU_FRD.copy() if self.body == "frd" else _IDENTITY.copy()

    @property
    def dvl_frames(self) -> str:
        """The DVL's axis convention in effect: ``dvl_body`` or ``body``."""
        return self.dvl_body or self.body

    @property
    def imu_frames(self) -> Tuple[str, str]:
        """The IMU's (world, body) conventions in effect."""
        return (self.imu_world or self.world, self.imu_body or self.body)

    @property
    def dvl_body_matrix(self) -> np.ndarray:
        """C_dvl: DVL-convention vectors -> REP-103 (FLU) axes (3, 3)."""
        return R_FLU_FRD.copy() if self.dvl_frames == "frd" else _IDENTITY.copy()

    @property
    def imu_world_matrix(self) -> np.ndarray:
        """A_imu: the IMU's world-convention vectors -> ENU (3, 3)."""
        return R_ENU_NED.copy() if self.imu_frames[0] == "ned" else _IDENTITY.copy()

    @property
    def imu_body_matrix(self) -> np.ndarray:
        """C_imu: IMU-convention vectors -> REP-103 (FLU) axes (3, 3)."""
        return R_FLU_FRD.copy() if self.imu_frames[1] == "frd" else _IDENTITY.copy()

    @property
    def dvl_matrix(self) -> np.ndarray:
        """M_dvl = R_body_dvl @ C_dvl: DVL sensor vectors -> body FLU (3, 3)."""
        return self.dvl_mounting.matrix @ self.dvl_body_matrix

    @property
    def imu_matrix(self) -> np.ndarray:
        """M_imu = R_body_imu @ C_imu: IMU-frame vectors (angular velocity) -> body FLU (3, 3)."""
        return self.imu_mounting.matrix @ self.imu_body_matrix

    @property
    def per_sensor(self) -> bool:
        """True when a per-sensor convention is set (dvl_body, imu_world or imu_body)."""
        return any(v is not None for v in (self.dvl_body, self.imu_world, self.imu_body))

    def describe(self) -> str:
        """One line for reports, e.g. ``world=ned body=frd dvl_mounting=0,0,180deg imu_mounting=identity``
        (with ``dvl_frames=frd imu_frames=enu/flu`` appended when per-sensor conventions are set)."""
        text = (f"world={self.world} body={self.body} dvl_mounting={self.dvl_mounting} "
                f"imu_mounting={self.imu_mounting}")
        if self.per_sensor:
            text += f" dvl_frames={self.dvl_frames} imu_frames={'/'.join(self.imu_frames)}"
        return text


def parse_dvl_frames(text: str, name: str = "--dvl-frames") -> str:
    """The DVL's axis convention from ``"frd"`` or ``"flu"`` (a DVL velocity has no world frame)."""
    value = str(text).strip().lower()
    if value not in BODY_FRAMES:
        raise ValueError(f"{name} must be one of {', '.join(BODY_FRAMES)} (the DVL's own axes; "
                         f"a Water Linked A50 is frd), got {text!r}")
    return value


def parse_imu_frames(text: str, name: str = "--imu-frames") -> Tuple[str, str]:
    """The IMU's (world, body) conventions from ``"WORLD/BODY"``: ``"ned/frd"``, ``"enu/flu"``
    (also ``"ned/flu"``, ``"enu/frd"``; a comma works as the separator too)."""
    parts = [p.strip().lower() for p in re.split(r"[/,]", str(text))]
    if len(parts) != 2 or parts[0] not in WORLD_FRAMES or parts[1] not in BODY_FRAMES:
        raise ValueError(f"{name} must be WORLD/BODY with WORLD one of {', '.join(WORLD_FRAMES)} "
                         f"and BODY one of {', '.join(BODY_FRAMES)} (e.g. ned/frd for an ArduSub "
                         f"IMU, enu/flu for REP-103), got {text!r}")
    return parts[0], parts[1]


# ---------------------------------------------------------------------------------------------
# Per-message (and vectorised) conversions used by the bag reader, the CSV reader and the node
# ---------------------------------------------------------------------------------------------

def _apply(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """m @ v over (..., 3); exact copy for the identity (keeps NaN in one axis from spreading)."""
    if np.array_equal(m, _IDENTITY):
        return v.copy()
    # Written out per component (not v @ m.T) so a row gives bit-identical results whether it
    # is converted alone (the ROS node) or in a batch (read_bag): BLAS may sum in another order.
    return np.stack([v[..., 0] * m[i, 0] + v[..., 1] * m[i, 1] + v[..., 2] * m[i, 2] for i in range(3)], axis=-1)


def _congruence(m: np.ndarray, cov: np.ndarray) -> np.ndarray:
    if np.array_equal(m, _IDENTITY):
        return cov.copy()
    return m @ cov @ m.T


def is_unknown_covariance(cov) -> Union[bool, np.ndarray]:
    """True where a 3x3 covariance (..., 3, 3) carries no information.

    Unknown means: all zero (the ROS "covariance unknown" convention), any negative diagonal
    entry (-1 is the ROS "not provided" flag), or any non-finite entry.
    """
    c = np.asarray(cov, dtype=float)
    diag = np.diagonal(c, axis1=-2, axis2=-1)
    unknown = (np.all(c == 0.0, axis=(-2, -1)) | np.any(diag < 0.0, axis=-1)
               | ~np.all(np.isfinite(c), axis=(-2, -1)))
    return bool(unknown) if np.ndim(unknown) == 0 else unknown


def dvl_velocity_to_body(v_sensor, cov_sensor, frames: FrameConfig,
                         default_std: float = DEFAULT_DVL_STD) -> Tuple[np.ndarray, np.ndarray]:
    """Rotate a DVL velocity and its covariance from the sensor frame into body FLU.

    v_sensor: (3,) or (n, 3) m/s in the DVL frame (the ``frames.dvl_frames`` convention).
    cov_sensor: (3, 3) or (n, 3, 3) (m/s)^2, or None. Unknown covariances (see
    :func:`is_unknown_covariance`) become ``default_std**2 * I``.
    Returns (v_body (same shape as v_sensor), cov_body ((3, 3) or (n, 3, 3))).
    """
    if not (default_std > 0 and math.isfinite(default_std)):
        raise ValueError(f"default_std must be a finite value > 0 m/s, got {default_std}")
    v = np.asarray(v_sensor, dtype=float)
    if v.shape[-1:] != (3,):
        raise ValueError(f"v_sensor must have shape (3,) or (n, 3), got {v.shape}")
    default = default_std ** 2 * _IDENTITY
    if cov_sensor is None:
        cov = np.broadcast_to(default, v.shape[:-1] + (3, 3)).copy()
    else:
        cov = np.array(cov_sensor, dtype=float)
        if cov.shape != v.shape[:-1] + (3, 3):
            raise ValueError(f"cov_sensor must have shape {v.shape[:-1] + (3, 3)}, got {cov.shape}")
        unknown = is_unknown_covariance(cov)
        if np.ndim(unknown) == 0:
            if unknown:
                cov = default.copy()
        else:
            cov[unknown] = default
    m = frames.dvl_matrix
    return _apply(m, v), _congruence(m, cov)


def body_velocity_to_dvl(v_body, cov_body, frames: FrameConfig) -> Tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`dvl_velocity_to_body` (for writers): body FLU -> DVL sensor frame."""
    m = frames.dvl_matrix.T
    return _apply(m, np.asarray(v_body, float)), _congruence(m, np.asarray(cov_body, float))


def _enu_body_matrices(q_xyzw, frames: FrameConfig, mounting: Mounting, imu: bool = True) -> np.ndarray:
    """A @ R(q) @ C @ mounting.T; A and C the IMU's conventions (imu=True) or the shared ones."""
    r_world_sensor = quat_to_matrix(q_xyzw)
    if imu:
        a, c = frames.imu_world_matrix, frames.imu_body_matrix
    else:
        a, c = frames.world_matrix, frames.body_matrix
    return a @ r_world_sensor @ c @ mounting.matrix.T


def imu_orientation_to_body_rpy(q_xyzw, frames: FrameConfig):
    """(roll, pitch, yaw) in rad of the vehicle body (FLU) in ENU from an IMU orientation.

    q_xyzw: (4,) or (n, 4), the IMU frame in the world frame (the ``frames.imu_frames``
    conventions: world / body). Floats for one quaternion, (n,) arrays otherwise.
    """
    r, p, y = matrix_to_rpy(_enu_body_matrices(q_xyzw, frames, frames.imu_mounting))
    if np.ndim(y) == 0:
        return float(r), float(p), float(y)
    return r, p, y


def euler_to_body_rpy(roll, pitch, yaw, frames: FrameConfig):
    """(roll, pitch, yaw) in rad, body FLU in ENU, of AHRS Euler angles (rad, source conventions).

    The same chain as :func:`imu_orientation_to_body_rpy` for R = Rz(yaw) Ry(pitch) Rx(roll).
    With no IMU mounting the yaw is computed in closed form, exactly: yaw (ENU) or
    wrap(pi/2 - yaw) (NED), whatever the body convention (the x axis is shared by FLU and FRD).
    Arrays (n,) in, arrays (n,) out.
    """
    roll, pitch, yaw = (np.asarray(a, dtype=float) for a in (roll, pitch, yaw))
    r, p, y = matrix_to_rpy(_enu_body_matrices(quat_from_rpy(roll, pitch, yaw), frames,
                                                frames.imu_mounting))
    if frames.imu_mounting.is_identity:
        y = wrap_angle(yaw) if frames.imu_frames[0] == "enu" else ned_to_enu_yaw(yaw)
    return r, p, np.asarray(y, dtype=float)


def imu_orientation_to_yaw(q_xyzw, frames: FrameConfig):
    """Yaw (rad, (-pi, pi], ENU, counter-clockwise from east) of the vehicle body from an IMU quaternion."""
    return imu_orientation_to_body_rpy(q_xyzw, frames)[2]


def pose_orientation_to_yaw(q_xyzw, frames: FrameConfig):
    """Yaw (rad, ENU) of a pose whose orientation is the body itself (odometry), no mounting."""
    m = _enu_body_matrices(q_xyzw, frames, Mounting(), imu=False)
    yaw = np.arctan2(m[..., 1, 0], m[..., 0, 0])
    return float(yaw) if np.ndim(yaw) == 0 else yaw


def imu_yaw_rate_to_body(omega_sensor, frames: FrameConfig):
    """Body yaw rate r (rad/s about body z, up) from an IMU angular velocity (3,) or (n, 3)."""
    w = np.asarray(omega_sensor, dtype=float)
    if w.shape[-1:] != (3,):
        raise ValueError(f"omega_sensor must have shape (3,) or (n, 3), got {w.shape}")
    r = _apply(frames.imu_matrix, w)[..., 2]
    return float(r) if np.ndim(r) == 0 else r


def imu_yaw_rate_variance_to_body(cov_sensor, frames: FrameConfig):
    """Variance of r ((rad/s)^2) from an angular-velocity covariance (3, 3) or (n, 3, 3); NaN if unknown."""
    c = np.asarray(cov_sensor, dtype=float)
    var = _congruence(frames.imu_matrix, c)[..., 2, 2]
    var = np.where(is_unknown_covariance(c), np.nan, var)
    return float(var) if np.ndim(var) == 0 else var


def body_attitude_to_imu_orientation(roll, pitch, yaw, frames: FrameConfig) -> np.ndarray:
    """Inverse chain (for writers): body roll, pitch, yaw (rad, ENU/FLU) -> IMU quaternion(s) (..., 4).

    R(q) = A.T @ R_enu_body @ R_body_imu @ C (A and C are their own inverses' transposes).
    """
    r_enu_body = rpy_to_matrix(roll, pitch, yaw)
    a, c = frames.imu_world_matrix, frames.imu_body_matrix
    return matrix_to_quat(a.T @ r_enu_body @ frames.imu_mounting.matrix @ c)


def body_yaw_to_pose_orientation(yaw, frames: FrameConfig) -> np.ndarray:
    """Inverse of :func:`pose_orientation_to_yaw` for a level body: quaternion(s) (..., 4)."""
    r_enu_body = rpy_to_matrix(0.0, 0.0, yaw)
    a, c = frames.world_matrix, frames.body_matrix
    return matrix_to_quat(a.T @ r_enu_body @ c)


def body_yaw_rate_to_imu(r, frames: FrameConfig) -> np.ndarray:
    """IMU angular velocity (..., 3) for a body rotating at r rad/s about body z (roll/pitch rates 0)."""
    r = np.asarray(r, dtype=float)
    omega_body = np.stack([np.zeros_like(r), np.zeros_like(r), r], axis=-1)
    return _apply(frames.imu_matrix.T, omega_body)


def body_yaw_rate_variance_to_imu(var, frames: FrameConfig) -> np.ndarray:
    """IMU angular-velocity covariance (..., 3, 3) holding only var on body z (0 = unknown elsewhere)."""
    var = np.asarray(var, dtype=float)
    cov = np.zeros(var.shape + (3, 3))
    cov[..., 2, 2] = var
    return _congruence(frames.imu_matrix.T, cov)


def world_to_enu_position(p, frames: FrameConfig) -> np.ndarray:
    """ENU positions (..., 3) of positions in ``frames.world``."""
    return _apply(frames.world_matrix, np.asarray(p, dtype=float))


def enu_to_world_position(p, frames: FrameConfig) -> np.ndarray:
    """Positions in ``frames.world`` (..., 3) of ENU positions."""
    return _apply(frames.world_matrix.T, np.asarray(p, dtype=float))


def sensor_to_body_flu(v, frames: FrameConfig) -> np.ndarray:
    """Body-convention vectors (..., 3) of the vehicle itself (odometry twist) -> FLU, no mounting."""
    return _apply(frames.body_matrix, np.asarray(v, dtype=float))
