"""The node's parameters: names, defaults, units, validation.  Pure Python (no ROS needed).

The private parameters of the node (``~name`` on the parameter server) are:

- node level (:data:`NODE_PARAMETERS`): topics (DVL, IMU, position fixes, depth, initial
  pose), message type, time source, fix and depth conversion (fix_std, datum, water density,
  atmospheric pressure), frame ids, TF, image / diagnostics rates, sensor timeout, publisher
  queue size;
- ``~frames/...``: :class:`gridnav.io.frames.FrameConfig` settings (world, body, dvl_mounting,
  imu_mounting, and the per-sensor dvl_frames = "frd"|"flu", imu_frames = "WORLD/BODY");
- ``~estimator/...``: :class:`gridnav.pipeline.EstimatorConfig` fields (network, integrator,
  EKF, sensor noise defaults, timing).  An absent field takes the EstimatorConfig default, so
  the node and ``gridnav replay`` agree on every default.

``config/gridnav.yaml`` documents each one; :meth:`NodeSettings.from_params` rejects unknown
names and bad values with a ValueError naming the parameter and what it accepts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Dict, Mapping

from gridnav.io import rosmsg
from gridnav.io.bag import DEFAULT_FIX_STD, check_datum, check_depth_parameters, check_fix_std
from gridnav.io.frames import FrameConfig
from gridnav.io.pressure import ATMOSPHERIC_PA, WATER_DENSITY_KG_M3
from gridnav.pipeline import EstimatorConfig

DVL_TYPE_AUTO = "auto"
DVL_TYPES = (DVL_TYPE_AUTO,) + tuple(rosmsg.DVL_TYPES)
TF_SOURCES = ("grid", "ekf", "fusion")


class StrList(tuple):
    """Parameter kind: a list of strings (stored as a tuple)."""


class NumberList(tuple):
    """Parameter kind: a list of finite numbers (stored as a tuple of floats)."""

IMAGE_ENCODINGS = ("mono8", "32FC1")
SECTIONS = ("frames", "estimator")

#: name -> (default, type).  Units and meaning: config/gridnav.yaml and NodeSettings.
NODE_PARAMETERS: Dict[str, tuple] = {
    "dvl_topic": ("/dvl/twist", str),
    "dvl_type": (DVL_TYPE_AUTO, str),
    "imu_topic": ("/imu/data", str),
    "fix_topics": ((), StrList),
    "fix_std": (DEFAULT_FIX_STD, float),
    "datum": ((), NumberList),
    "depth_topic": ("", str),
    "water_density": (WATER_DENSITY_KG_M3, float),
    "atmospheric_pressure": (ATMOSPHERIC_PA, float),
    "initial_pose_topic": ("/initialpose", str),
    "use_receive_time": (False, bool),
    "odom_frame": ("odom", str),
    "base_link_frame": ("base_link", str),
    "publish_tf": (False, bool),
    "tf_source": ("grid", str),
    "activity_image_rate": (2.0, float),
    "activity_image_encoding": ("mono8", str),
    "diagnostics_rate": (1.0, float),
    "sensor_timeout": (1.0, float),
    "publisher_queue_size": (100, int),
}

_FRAME_FIELDS = ("world", "body", "dvl_mounting", "imu_mounting", "dvl_frames", "imu_frames")
_ESTIMATOR_FIELDS = {f.name: f for f in fields(EstimatorConfig)}
_ESTIMATOR_DEFAULTS = EstimatorConfig()


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_type(name: str, value: Any, kind: type) -> Any:
    """value converted to kind (int -> float allowed), or ValueError naming ~name."""
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"parameter ~{name} must be true or false, got {value!r}")
        return value
    if kind is int:
        if not (isinstance(value, int) and not isinstance(value, bool)):
            raise ValueError(f"parameter ~{name} must be an integer, got {value!r}")
        return value
    if kind is float:
        if not _is_number(value) or not math.isfinite(float(value)):
            raise ValueError(f"parameter ~{name} must be a finite number, got {value!r}")
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise ValueError(f"parameter ~{name} must be a string, got {value!r}")
        return value
    if kind is StrList:
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise ValueError(f"parameter ~{name} must be a list of strings (YAML, e.g. "
                             f"_{name}:=\"[/usbl/pose, /gps/fix]\"), got {value!r}")
        return tuple(value)
    if kind is NumberList:
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"parameter ~{name} must be a list of numbers (YAML, e.g. "
                             f"_{name}:=\"[47.6062, -122.349]\"), got {value!r}")
        return tuple(_number_list(name, value))
    raise TypeError(kind)


def _number_list(name: str, value: Any) -> list:
    if not isinstance(value, (list, tuple)) or not all(_is_number(v) for v in value):
        raise ValueError(f"parameter ~{name} must be a list of numbers, got {value!r}")
    return [float(v) for v in value]


def _covariance(name: str, value: Any):
    """6 diagonal entries, 36 row-major entries (robot_localization style) or a 6x6 nested list."""
    if isinstance(value, (list, tuple)) and value and all(isinstance(r, (list, tuple)) for r in value):
        rows = [_number_list(f"{name}[{i}]", r) for i, r in enumerate(value)]
        if len(rows) != 6 or any(len(r) != 6 for r in rows):
            raise ValueError(f"parameter ~{name} as a nested list must be 6x6, got "
                             f"{len(rows)} rows")
        return [tuple(r) for r in rows]
    flat = _number_list(name, value)
    if len(flat) == 6:
        return tuple(flat)
    if len(flat) == 36:
        return [tuple(flat[6 * i:6 * i + 6]) for i in range(6)]
    raise ValueError(f"parameter ~{name} must have 6 entries (the diagonal, state order x, y, "
                     f"yaw, vx, vy, vyaw) or 36 (6x6 row-major), got {len(flat)}")


def _estimator_value(key: str, value: Any) -> Any:
    name = f"estimator/{key}"
    if key in ("process_noise_covariance", "initial_estimate_covariance"):
        return _covariance(name, value)
    if key == "initial_position":
        xy = _number_list(name, value)
        if len(xy) != 2:
            raise ValueError(f"parameter ~{name} must be [x, y] in metres (ENU), got {value!r}")
        return tuple(xy)
    if key == "gamma":
        return _check_type(name, value, float)
    if key == "record_cells":
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, int) and not isinstance(v, bool)
                                                           for v in value):
            raise ValueError(f"parameter ~{name} must be a list of cell indices (integers), got {value!r}")
        return tuple(value)
    if key == "modules":
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, (list, tuple)) and value:
            return tuple(_number_list(name, value))
        raise ValueError(f"parameter ~{name} must be an integer in [1, 12] (how many modules) or a list of "
                         f"grid spacings in metres such as [1.0, 1.41, 2.0], got {value!r}")
    default = getattr(_ESTIMATOR_DEFAULTS, key)
    return _check_type(name, value, type(default))


def _mounting_text(name: str, value: Any) -> str:
    """A mounting as Mounting.parse text: a string, or a list of 3 (rpy, rad) or 4 (quat) numbers."""
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)):
        numbers = _number_list(name, value)
        if len(numbers) not in (3, 4):
            raise ValueError(f"parameter ~{name} as a list must be [roll, pitch, yaw] (rad) or "
                             f"[x, y, z, w] (quaternion), got {value!r}")
        return ",".join(repr(v) for v in numbers)
    raise ValueError(f"parameter ~{name} must be a mounting string such as 'identity', "
                     f"'0,0,180deg' or 'quat:0,0,1,0', got {value!r}")


def _frame_id(name: str, value: str) -> str:
    if not value or value.startswith("/") or any(c.isspace() for c in value):
        raise ValueError(f"parameter ~{name} must be a non-empty tf2 frame id without a leading "
                         f"'/' or spaces, got {value!r}")
    return value


def _topic(name: str, value: str) -> str:
    if not value or any(c.isspace() for c in value):
        raise ValueError(f"parameter ~{name} must be a non-empty topic name, got {value!r}")
    return value


@dataclass(frozen=True)
class NodeSettings:
    """Every setting of a gridnav node.

    dvl_topic / imu_topic: input topics. fix_topics: position-fix topics (any of
    ``gridnav.io.rosmsg.FIX_TYPES``, the type taken from the publisher; each fix's source is its
    topic), fix_std (m): the std of a fix without a usable covariance, datum: () or (lat deg,
    lon deg[, alt m]), the ENU origin of NavSatFix fixes (() = the first NavSatFix received).
    depth_topic ("" = none; any of ``rosmsg.DEPTH_TYPES``) with water_density (kg/m^3) and
    atmospheric_pressure (Pa) for FluidPressure. initial_pose_topic ("" = none):
    geometry_msgs/PoseWithCovarianceStamped in odom_frame (rviz's 2D Pose Estimate) that
    restarts the estimator at that position. dvl_type: one of :data:`DVL_TYPES` ("auto" takes the
    type from the publisher's connection header). use_receive_time: stamp samples with the ROS
    time of reception instead of the header stamp (a zero header stamp always falls back to
    it). odom_frame / base_link_frame: frame ids of the outputs. publish_tf: broadcast
    odom_frame -> base_link_frame from tf_source ("grid" | "ekf"). activity_image_rate (Hz,
    wall clock, 0 = off) and activity_image_encoding ("mono8" | "32FC1"). diagnostics_rate
    (Hz, wall clock). sensor_timeout (s of ROS time without a message before a sensor is
    reported stalled / absent; of wall-clock time while ROS time stands still).
    publisher_queue_size: rospy queue of each output publisher.
    frames: the sensors' conventions and mountings. estimator: the estimator's parameters.
    """

    dvl_topic: str = "/dvl/twist"
    dvl_type: str = DVL_TYPE_AUTO
    imu_topic: str = "/imu/data"
    fix_topics: tuple = ()
    fix_std: float = DEFAULT_FIX_STD
    datum: tuple = ()
    depth_topic: str = ""
    water_density: float = WATER_DENSITY_KG_M3
    atmospheric_pressure: float = ATMOSPHERIC_PA
    initial_pose_topic: str = "/initialpose"
    use_receive_time: bool = False
    odom_frame: str = "odom"
    base_link_frame: str = "base_link"
    publish_tf: bool = False
    tf_source: str = "grid"
    activity_image_rate: float = 2.0
    activity_image_encoding: str = "mono8"
    diagnostics_rate: float = 1.0
    sensor_timeout: float = 1.0
    publisher_queue_size: int = 100
    frames: FrameConfig = field(default_factory=FrameConfig)
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)

    def __post_init__(self) -> None:
        for name, (_, kind) in NODE_PARAMETERS.items():
            object.__setattr__(self, name, _check_type(name, getattr(self, name), kind))
        _topic("dvl_topic", self.dvl_topic)
        _topic("imu_topic", self.imu_topic)
        for i, topic in enumerate(self.fix_topics):
            _topic(f"fix_topics[{i}]", topic)
        if self.depth_topic:
            _topic("depth_topic", self.depth_topic)
        if self.initial_pose_topic:
            _topic("initial_pose_topic", self.initial_pose_topic)
        inputs = [("dvl_topic", self.dvl_topic), ("imu_topic", self.imu_topic)]
        inputs += [(f"fix_topics[{i}]", t) for i, t in enumerate(self.fix_topics)]
        inputs += [("depth_topic", self.depth_topic), ("initial_pose_topic", self.initial_pose_topic)]
        seen: Dict[str, str] = {}
        for name, topic in inputs:
            if topic and topic in seen:
                raise ValueError(f"parameters ~{seen[topic]} and ~{name} name the same topic {topic!r}; "
                                 "each input needs its own")
            seen.setdefault(topic, name)
        try:
            check_fix_std(self.fix_std)
        except ValueError:
            raise ValueError(f"parameter ~fix_std must be a finite number of metres > 0, "
                             f"got {self.fix_std!r}") from None
        if self.datum:
            try:
                object.__setattr__(self, "datum", check_datum(self.datum))
            except ValueError as err:
                raise ValueError(f"parameter ~datum: {err} (or [] for the first NavSatFix received)") from None
        try:
            check_depth_parameters(self.water_density, self.atmospheric_pressure)
        except ValueError as err:
            text = str(err).replace("--water-density", "~water_density").replace(
                "--atmospheric-pressure", "~atmospheric_pressure")
            raise ValueError(f"parameter {text}") from None
        if self.dvl_type not in DVL_TYPES:
            raise ValueError(f"parameter ~dvl_type must be one of {', '.join(DVL_TYPES)}; got "
                             f"{self.dvl_type!r}")
        _frame_id("odom_frame", self.odom_frame)
        _frame_id("base_link_frame", self.base_link_frame)
        if self.odom_frame == self.base_link_frame:
            raise ValueError(f"parameters ~odom_frame and ~base_link_frame must differ, both are "
                             f"{self.odom_frame!r}")
        if self.tf_source not in TF_SOURCES:
            raise ValueError(f"parameter ~tf_source must be one of {TF_SOURCES}, got "
                             f"{self.tf_source!r}")
        if self.publish_tf and self.tf_source == "ekf" and not self.estimator.ekf:
            raise ValueError("parameter ~tf_source is 'ekf' but ~estimator/ekf is false; "
                             "enable the EKF or use tf_source 'grid'")
        if self.publish_tf and self.tf_source == "fusion" and not self.estimator.fusion:
            raise ValueError("parameter ~tf_source is 'fusion' but ~estimator/fusion is false; "
                             "enable the fusion or use tf_source 'grid'")
        if self.activity_image_encoding not in IMAGE_ENCODINGS:
            raise ValueError(f"parameter ~activity_image_encoding must be one of "
                             f"{IMAGE_ENCODINGS}, got {self.activity_image_encoding!r}")
        if not self.activity_image_rate >= 0.0:
            raise ValueError(f"parameter ~activity_image_rate must be >= 0 Hz (0 = off), got "
                             f"{self.activity_image_rate}")
        if not self.diagnostics_rate > 0.0:
            raise ValueError(f"parameter ~diagnostics_rate must be > 0 Hz, got "
                             f"{self.diagnostics_rate}")
        if not self.sensor_timeout > 0.0:
            raise ValueError(f"parameter ~sensor_timeout must be > 0 s, got {self.sensor_timeout}")
        if self.publisher_queue_size < 1:
            raise ValueError(f"parameter ~publisher_queue_size must be >= 1, got "
                             f"{self.publisher_queue_size}")
        if not isinstance(self.frames, FrameConfig):
            raise ValueError("frames must be a gridnav.io.frames.FrameConfig")
        if not isinstance(self.estimator, EstimatorConfig):
            raise ValueError("estimator must be a gridnav.pipeline.EstimatorConfig")

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> "NodeSettings":
        """From the node's private parameters (``rospy.get_param("~")``, nested dicts).

        Raises ValueError for an unknown name (listing the accepted ones) or a bad value.
        """
        if params is None:
            params = {}
        if not isinstance(params, Mapping):
            raise ValueError(f"the node's private parameters must be a mapping, got {params!r}")
        accepted = sorted(NODE_PARAMETERS) + [f"{s}/..." for s in SECTIONS]
        unknown = sorted(set(params) - set(NODE_PARAMETERS) - set(SECTIONS))
        if unknown:
            from gridnav.config_types import suggest_names
            hints = [f" (~{u}: did you mean {', '.join('~' + c for c in close)}?)"
                     for u in unknown for close in [suggest_names(u, accepted)] if close]
            raise ValueError(f"unknown parameter(s) {['~' + u for u in unknown]}{''.join(hints)}; accepted: "
                             f"{', '.join('~' + a for a in accepted)}")
        values = {name: _check_type(name, params[name], kind)
                  for name, (_, kind) in NODE_PARAMETERS.items() if name in params}
        values["frames"] = cls._frames_from(params.get("frames", {}))
        values["estimator"] = cls._estimator_from(params.get("estimator", {}))
        return cls(**values)

    @staticmethod
    def _frames_from(section: Any) -> FrameConfig:
        if not isinstance(section, Mapping):
            raise ValueError(f"parameter ~frames must be a mapping with keys {_FRAME_FIELDS}, "
                             f"got {section!r}")
        unknown = sorted(set(section) - set(_FRAME_FIELDS))
        if unknown:
            raise ValueError(f"unknown parameter(s) {['~frames/' + u for u in unknown]}; "
                             f"accepted: {', '.join('~frames/' + f for f in _FRAME_FIELDS)}")
        values = {}
        for key in ("world", "body"):
            if key in section:
                values[key] = _check_type(f"frames/{key}", section[key], str)
        for key in ("dvl_mounting", "imu_mounting"):
            if key in section:
                values[key] = _mounting_text(f"frames/{key}", section[key])
        # per-sensor conventions (an empty string: the shared world/body)
        from gridnav.io.frames import parse_dvl_frames, parse_imu_frames
        if section.get("dvl_frames", ""):
            values["dvl_body"] = parse_dvl_frames(
                _check_type("frames/dvl_frames", section["dvl_frames"], str), "parameter ~frames/dvl_frames")
        if section.get("imu_frames", ""):
            values["imu_world"], values["imu_body"] = parse_imu_frames(
                _check_type("frames/imu_frames", section["imu_frames"], str), "parameter ~frames/imu_frames")
        try:
            return FrameConfig(**values)
        except ValueError as err:
            raise ValueError(f"parameter ~frames: {err}") from None

    @staticmethod
    def _estimator_from(section: Any) -> EstimatorConfig:
        if not isinstance(section, Mapping):
            raise ValueError(f"parameter ~estimator must be a mapping of EstimatorConfig fields, "
                             f"got {section!r}")
        unknown = sorted(set(section) - set(_ESTIMATOR_FIELDS))
        if unknown:
            from gridnav.config_types import FIELD_DOCS, suggest_names
            docs = {k: v[0] for k, v in FIELD_DOCS.items()}
            hints = [f" (~estimator/{u}: did you mean {', '.join(close)}?)"
                     for u in unknown for close in [suggest_names(u, _ESTIMATOR_FIELDS, docs)] if close]
            raise ValueError(f"unknown parameter(s) {['~estimator/' + u for u in unknown]}{''.join(hints)}; "
                             f"accepted: {', '.join('~estimator/' + f for f in _ESTIMATOR_FIELDS)} "
                             "(gridnav params describes them)")
        values = {key: _estimator_value(key, value) for key, value in section.items()}
        try:
            return EstimatorConfig.from_dict(values)
        except ValueError as err:
            raise ValueError(f"parameter ~estimator: {err}") from None

    def as_dict(self) -> dict:
        """Plain nested dict (lists, not tuples) of every setting, for logs and comparisons."""
        def plain(value):
            if isinstance(value, (list, tuple)):
                return [plain(v) for v in value]
            return value
        out = {name: plain(getattr(self, name)) for name in NODE_PARAMETERS}
        out["frames"] = {"world": self.frames.world, "body": self.frames.body,
                         "dvl_frames": self.frames.dvl_frames, "imu_frames": "/".join(self.frames.imu_frames),
                         "dvl_mounting": list(self.frames.dvl_mounting.rotation),
                         "imu_mounting": list(self.frames.imu_mounting.rotation)}
        out["estimator"] = {k: plain(v) for k, v in self.estimator.to_dict().items()}
        return out

    def __repr__(self) -> str:
        extra = "".join([f", fixes={list(self.fix_topics)}" if self.fix_topics else "",
                         f", datum={list(self.datum)}" if self.datum else "",
                         f", depth={self.depth_topic}" if self.depth_topic else "",
                         f", modules={self.estimator.modules!r}" if self.estimator.modules != 1 else ""])
        return (f"NodeSettings(dvl={self.dvl_topic} [{self.dvl_type}], imu={self.imu_topic}{extra}, "
                f"frames=({self.frames.describe()}), ekf={self.estimator.ekf}, fusion={self.estimator.fusion}, "
                f"tf={'off' if not self.publish_tf else self.tf_source})")
