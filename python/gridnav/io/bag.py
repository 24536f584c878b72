"""ROS 1 and ROS 2 bags (read with ``rosbags``, no ROS installation) -> SensorLog, and back.

ROS 2 bags (a rosbag2 folder with ``metadata.yaml`` and ``.db3`` / ``.mcap`` storage, or one
``.db3`` / ``.mcap`` file; see :mod:`gridnav.io.rosbag2`) are read through the same path as
ROS 1 bags and differ only in the container (:func:`open_bag`): same topics, same types (ROS 2
names ``pkg/msg/Type`` are compared as ``pkg/Type``), same field extraction and conversion.

Topics (``None`` = auto-detect by message type):

- DVL: ``geometry_msgs/TwistWithCovarianceStamped``, ``geometry_msgs/TwistStamped`` (no
  covariance: the default std is used), ``waterlinked_a50_ros_driver/DVL`` (cov = fom^2 I,
  ``velocity_valid``), ``nav_msgs/Odometry`` (twist part; auto-detected only when no other DVL
  type is present). With several candidates the default names win in the order
  ``/dvl/twist``, ``/dvl/data``; otherwise it is an error that lists the candidates.
- IMU: ``sensor_msgs/Imu`` (``/imu/data`` preferred).
- Reference (optional): ``nav_msgs/Odometry``, ``geometry_msgs/PoseStamped``,
  ``geometry_msgs/PoseWithCovarianceStamped``, ``sensor_msgs/NavSatFix`` (projected to a local
  ENU tangent plane at the first fix). Auto-detection only takes ``/ground_truth/odom``: any
  other pose topic may be an estimate, not a reference, so it must be named (the report lists
  the candidates). ``truth_topic=""`` reads no reference.
- Position fixes (optional, only the topics named in ``fix_topics``; several at once, each
  fix's ``source`` is its topic): ``sensor_msgs/NavSatFix`` (local ENU about ``datum``, default
  the first fix; fixes with status NO_FIX are skipped and counted; covariance by
  ``position_covariance_type``, else ``fix_std``), ``geometry_msgs/PoseWithCovarianceStamped``
  and ``nav_msgs/Odometry`` (position and the position block of the pose covariance),
  ``geometry_msgs/PoseStamped`` and ``PointStamped`` (covariance ``fix_std**2 I``). Stamped with
  the header stamp (the measurement time); ``arrival`` is the bag's receive time.
- Depth (optional, only ``depth_topic``): ``sensor_msgs/FluidPressure`` (absolute Pa ->
  depth with ``water_density`` and ``atmospheric_pressure``, :mod:`gridnav.io.pressure`),
  ``std_msgs/Float64`` (depth in m, positive down; it has no header: stamped with the receive
  time), or the z of a pose message (PoseWithCovarianceStamped, PoseStamped, PointStamped,
  Odometry) in the world frame: ENU z up, so depth = -z (NED: depth = z).
  Fix and depth topics are never auto-detected: a pose topic may be an estimate, and a
  BlueROV2 has a FluidPressure barometer inside its enclosure as well as the Bar30 outside;
  :func:`bag_info` (``gridnav info``) lists the candidates and suggests them.

Times: header stamps by default (a zero header stamp falls back to the receive time, counted
in the notes), or the bag receive time with ``use_receive_time=True``.  Where a topic's header
clock jumps (its stamps step back, or forward while the receive time did not; see
:func:`gridnav.io.assemble.check_clocks`) the whole bag is read on receive time instead, with
a warning in the report and ``time_source = "receive"``: sorting by stamp would interleave two
time spans, and switching every topic keeps them on one clock.
See :mod:`gridnav.io.assemble` for the report keys; this reader adds ``source``, ``format``,
``time_source``, ``frames``, ``dvl_topic``/``imu_topic``/``truth_topic``, ``messages``
({topic: messages read}), ``imu_dropped_no_orientation``, ``truth_dropped_no_fix``; with
fixes ``fix_topics``, ``fixes_per_topic`` ({topic: fixes kept}), ``fixes_no_fix_skipped``
and ``fixes_nonfinite_skipped`` ({topic: messages skipped}), ``fixes_invalid_skipped``
({topic: {"latitude" | "longitude" | "altitude": invalid NavSatFix messages skipped}, see
:func:`navsat_problem`}), ``fixes_default_cov``
({topic: fixes given fix_std}), ``fix_std_m`` and ``datum`` ({"lat_deg", "lon_deg",
"alt_m", "from": "--datum" | "first fix"}, where a NavSatFix was read); with depth
``depth_topic``, ``depth_source`` (what the depth was computed from),
``depth_implausible_skipped`` (depths beyond DEPTH_MAX_M or DEPTH_MAX_ABOVE_SURFACE_M above
the surface, skipped with a warning) and, for FluidPressure,
``water_density_kg_m3`` and ``atmospheric_pressure_pa``.

Two sensors on one topic (:mod:`gridnav.io.sources`): a DVL or IMU topic whose messages carry
several ``header.frame_id`` is refused listing them, unless ``dvl_frame_id`` / ``imu_frame_id``
picks one (the report then has ``dvl_frame_id`` and ``dvl_other_frame_ids_skipped``, likewise
for the IMU); samples alternating between two disagreeing values are refused too.

All topics of one bag are taken to share the conventions of ``frames`` (reference poses use
``frames.world`` for position and ``frames.body`` for their twist, without mounting).
"""
from __future__ import annotations

import math
import shlex
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
from rosbags.rosbag1 import Reader
from rosbags.typesys import TypesysError

from ..data import SensorLog
from . import frames as fr
from . import rosmsg
from .assemble import assemble_log
from .bag_salvage import scan_bag
from .bag_types import make_typestore, register_connection_types, rosbags_type_name
from .bag_writer import write_bag, write_rosbag2  # noqa: F401  (part of this module's API)
from .errors import LogReadError
from .geodesy import ecef_to_enu_matrix, geodetic_to_ecef, geodetic_to_local_enu
from .pressure import (ATMOSPHERIC_PA, DEPTH_MAX_ABOVE_SURFACE_M, DEPTH_MAX_M, WATER_DENSITY_KG_M3,
                       pressure_to_depth, pressure_variance_to_depth)
from .rosbag2 import Ros2Bag, is_rosbag2, unread_type_hints
from .sources import pick_frame_id

DEFAULT_DVL_TOPICS = ("/dvl/twist", "/dvl/data")
DEFAULT_IMU_TOPIC = "/imu/data"
DEFAULT_TRUTH_TOPIC = "/ground_truth/odom"
#: Standard deviation (m, per axis) of a fix whose message carries no usable covariance
#: (PoseStamped, PointStamped, a NavSatFix of covariance type UNKNOWN, an all-zero pose
#: covariance): ``--fix-std``.
DEFAULT_FIX_STD = 2.0
#: A fix's vertical variance at or above this (m^2, a 100 m std) means "z not measured"
#: (write_bag writes 1e6 there; drivers use 1e6 or 99999): the fix then has no z (NaN).
UNMEASURED_Z_VARIANCE = 1e4
#: m: a NavSatFix altitude beyond this magnitude (ellipsoidal; real ones lie within about
#: -500 m and 10 km, aircraft 20 km) is refused as corrupt (1e300 would round every fix to the datum).
NAVSAT_MAX_ABS_ALTITUDE_M = 1e5

ProgressCallback = Callable[[int, int], None]


def _format_counts(counts: Dict[str, int]) -> str:
    if not counts:
        return "no messages"
    return ", ".join(f"{topic}: {n}" for topic, n in sorted(counts.items()))


def _topic_listing(types: Dict[str, str]) -> str:
    if not types:
        return "(no topics)"
    return ", ".join(f"{t} [{ty}]" for t, ty in sorted(types.items()))


_ROS2_HINT = ("gridnav reads a ROS 2 bag as its folder (with metadata.yaml) or as a .db3 / .mcap "
              "file: name it by its storage (rename it to .db3 or .mcap)")


def _not_a_bag(path: Path, magic: bytes, size: int) -> str:
    if size == 0:
        return f"{path}: cannot open the bag: the file is empty (0 bytes)"
    if magic.startswith(b"#ROSBAG V"):
        version = magic.strip().decode("latin-1")
        return (f"{path}: cannot open the bag: it is a ROS 1 bag of the old format "
                f"{version!r}; gridnav reads '#ROSBAG V2.0' bags (`rosbag fix` in ROS converts it)")
    if magic.startswith(b"SQLite format 3"):
        return f"{path}: cannot open the bag: it is an SQLite file (a ROS 2 .db3 bag?); {_ROS2_HINT}"
    if magic.startswith(b"\x89MCAP"):
        return f"{path}: cannot open the bag: it is an MCAP file (a ROS 2 bag?); {_ROS2_HINT}"
    return (f"{path}: cannot open the bag: it is not a ROS 1 bag (a bag's first line is "
            f"'#ROSBAG V2.0'; this file's first bytes are {magic!r})")


def _open_error(path: Path, err: Exception) -> LogReadError:
    scan = scan_bag(path)  # raises only LogReadError
    if "magic" in scan:
        return LogReadError(_not_a_bag(path, scan["magic"], scan["file_size"]))
    found = _format_counts(scan["messages"])
    detail = scan["problem"] or "the records parse but the index is missing or damaged"
    return LogReadError(
        f"{path}: cannot open the bag ({err}). It looks truncated or corrupt: {detail}; "
        f"intact records end at byte {scan['bytes_scanned']} of {scan['file_size']}. Complete messages "
        f"before the damage: {found}. Nothing was read; `rosbag reindex` (ROS) may recover it.")


def _check_bag_path(path) -> Path:
    path = Path(path)
    if not path.exists():
        raise LogReadError(f"{path}: no such file")
    if path.is_dir() and not is_rosbag2(path):
        raise LogReadError(f"{path} is a directory but not a ROS 2 bag (a rosbag2 folder holds "
                           "metadata.yaml and .db3 or .mcap storage files; this one has none)")
    return path


# ---------------------------------------------------------------------------------------------
# Containers: what read_bag and bag_info need of a bag, ROS 1 here, ROS 2 in .rosbag2
# ---------------------------------------------------------------------------------------------

class _Ros1Bag:
    """An open ROS 1 bag: ``reader`` (rosbags rosbag1 Reader), typestore(), deserialize()."""

    format = "rosbag1"
    storage = None

    def __init__(self, path: Path) -> None:
        self.path = path
        self.notes: List[str] = []
        try:
            self.reader = Reader(path)
            self.reader.open()
        except Exception as err:  # rosbags raises ReaderError, UnicodeDecodeError, struct.error ...
            raise _open_error(path, err) from err

    def typestore(self, connections):
        return _typestore_for(connections, self.path)

    @staticmethod
    def deserialize(store, data, msgtype: str):
        return store.deserialize_ros1(data, msgtype)

    def close(self) -> None:
        self.reader.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def open_bag(path):
    """Open a ROS 1 bag or a ROS 2 bag (folder or .db3 / .mcap file), after the path checks of
    read_bag; the result has ``reader``, ``format``, ``storage``, ``notes``, ``typestore()``,
    ``deserialize()``, ``close()``. Raises LogReadError naming the bag and the problem."""
    path = _check_bag_path(path)
    return Ros2Bag(path) if is_rosbag2(path) else _Ros1Bag(path)


def _match_topic(requested: str, types: Dict[str, str]) -> Optional[str]:
    for candidate in (requested, "/" + requested.lstrip("/"), requested.lstrip("/")):
        if candidate in types:
            return candidate
    return None


def resolve_topics(types: Dict[str, str], dvl_topic: Optional[str] = None,
                   imu_topic: Optional[str] = None, truth_topic: Optional[str] = None,
                   source: str = "bag", *, fix_topics: Sequence[str] = (),
                   depth_topic: Optional[str] = None) -> dict:
    """Choose the DVL, IMU, reference, fix and depth topics of a bag.

    types: {topic: ROS 1 message type}. Returns {"dvl": topic, "imu": topic, "truth": topic or
    None, "fixes": [topics], "depth": topic or None, "fix_candidates": [...],
    "depth_candidates": [...], "notes": [...], "candidate_notes": [...] (fix and depth
    candidates not read, for the reader's report)}. Fix and depth topics are only those named (the
    candidates, by type, are listed for ``gridnav info``). Raises LogReadError for a named topic
    that is missing or of a type the role does not accept, for a topic named for two roles (a
    fix topic may also be the depth topic: a USBL pose's z), and for a role with no or several
    (undecidable) candidates.
    """
    notes: List[str] = []
    chosen: Dict[str, Optional[str]] = {}
    accepted = {"dvl": rosmsg.DVL_TYPES, "imu": rosmsg.IMU_TYPES, "truth": rosmsg.TRUTH_TYPES,
                "fix": rosmsg.FIX_TYPES, "depth": rosmsg.DEPTH_TYPES}

    def match_named(role: str, topic: str) -> str:
        match = _match_topic(topic, types)
        if match is None:
            raise LogReadError(f"{source}: no topic {topic!r} ({role}); the bag has: "
                               f"{_topic_listing(types)}")
        if types[match] not in accepted[role]:
            raise LogReadError(f"{source}: topic {match} has type {types[match]}, which is not "
                               f"a {role} type; accepted: {', '.join(accepted[role])}")
        return match

    requested = {"dvl": dvl_topic, "imu": imu_topic, "truth": truth_topic}
    for role, topic in requested.items():
        if topic is None or (role == "truth" and topic == ""):
            continue
        match = match_named(role, topic)
        if match in chosen.values():
            raise LogReadError(f"{source}: topic {match} was given for two roles")
        chosen[role] = match
    fixes: List[str] = []
    for topic in fix_topics or ():
        match = match_named("fix", str(topic))
        if match in chosen.values():
            raise LogReadError(f"{source}: topic {match} was given for two roles (fix and "
                               f"{[r for r, t in chosen.items() if t == match][0]})")
        if match in fixes:
            raise LogReadError(f"{source}: fix topic {match} was given twice")
        fixes.append(match)
    depth = None
    if depth_topic:
        depth = match_named("depth", str(depth_topic))
        if depth in chosen.values():
            raise LogReadError(f"{source}: topic {depth} was given for two roles (depth and "
                               f"{[r for r, t in chosen.items() if t == depth][0]})")
    taken = {t for t in chosen.values() if t} | set(fixes) | ({depth} if depth else set())

    if "dvl" not in chosen:
        cands = [t for t, ty in types.items() if ty in rosmsg.DVL_TYPES and t not in taken]
        if any(types[t] != rosmsg.ODOMETRY for t in cands):
            cands = [t for t in cands if types[t] != rosmsg.ODOMETRY]
        cands = [t for t in cands if t != DEFAULT_TRUTH_TOPIC] or cands
        preferred = [t for t in DEFAULT_DVL_TOPICS if t in cands]
        if preferred:
            chosen["dvl"] = preferred[0]
            others = [t for t in cands if t != preferred[0]]
            if others:
                notes.append(f"DVL topic {preferred[0]} chosen by name; also present: "
                             f"{', '.join(sorted(others))}")
        elif len(cands) == 1:
            chosen["dvl"] = cands[0]
        elif not cands:
            hints = "".join(f"; {h}" for h in unread_type_hints(types.values()))
            raise LogReadError(f"{source}: no DVL topic (accepted types: "
                               f"{', '.join(rosmsg.DVL_TYPES)}); the bag has: "
                               f"{_topic_listing(types)}{hints}")
        else:
            raise LogReadError(f"{source}: several DVL topics, pass dvl_topic: "
                               f"{_topic_listing({t: types[t] for t in cands})}")
        taken.add(chosen["dvl"])

    if "imu" not in chosen:
        cands = [t for t, ty in types.items() if ty in rosmsg.IMU_TYPES and t not in taken]
        if DEFAULT_IMU_TOPIC in cands:
            chosen["imu"] = DEFAULT_IMU_TOPIC
        elif len(cands) == 1:
            chosen["imu"] = cands[0]
        elif not cands:
            raise LogReadError(f"{source}: no IMU topic (accepted type: {rosmsg.IMU}); the bag "
                               f"has: {_topic_listing(types)}")
        else:
            raise LogReadError(f"{source}: several IMU topics, pass imu_topic: "
                               f"{', '.join(sorted(cands))}")
        taken.add(chosen["imu"])

    if "truth" not in chosen:
        chosen["truth"] = None
        if truth_topic is None:
            cands = [t for t, ty in types.items() if ty in rosmsg.TRUTH_TYPES and t not in taken]
            if DEFAULT_TRUTH_TOPIC in cands:
                chosen["truth"] = DEFAULT_TRUTH_TOPIC
            elif cands:
                notes.append("no reference read; candidate reference topics (pass truth_topic / --truth-topic "
                             f"to use one): {', '.join(sorted(cands))}")
    taken.add(chosen["truth"])
    fix_cands = sorted(t for t, ty in types.items() if ty in FIX_CANDIDATE_TYPES and t not in taken)
    depth_cands = sorted(t for t, ty in types.items() if t not in taken and (
        ty == rosmsg.FLUID_PRESSURE or (ty == rosmsg.FLOAT64 and "depth" in t.lower())))
    candidate_notes = []
    if not fixes and fix_cands:
        candidate_notes.append("no position fixes read; candidate fix topics (pass fix_topics / --fix-topic to "
                     f"use them; check that they are measurements, not estimates): {', '.join(fix_cands)}")
    if depth is None and depth_cands:
        candidate_notes.append("no depth read; candidate depth topics (pass depth_topic / --depth-topic): "
                     f"{', '.join(depth_cands)}")
    chosen["fixes"] = fixes
    chosen["depth"] = depth
    chosen["fix_candidates"] = fix_cands
    chosen["depth_candidates"] = depth_cands
    chosen["notes"] = notes
    chosen["candidate_notes"] = candidate_notes
    return chosen


#: Types gridnav info suggests as fix topics: nav_msgs/Odometry is left out (most often an
#: estimate, e.g. robot_localization's output), though it can be named.
FIX_CANDIDATE_TYPES = (rosmsg.NAVSATFIX, rosmsg.POSE_COV, rosmsg.POSE, rosmsg.POINT)


def _topic_types(reader) -> Dict[str, str]:
    return {topic: rosmsg.ros1_type_name(info.msgtype or "") for topic, info in
            reader.topics.items()}


def bag_info(path) -> dict:
    """What a bag holds and how :func:`read_bag` would read it.

    Returns {"path", "start_s", "end_s", "duration_s", "message_count",
    "topics": {topic: {"type", "count", "role"}}, "dvl_topic", "imu_topic", "truth_topic",
    "fix_topics" (suggested by type), "depth_topic" (suggested: the one FluidPressure, or
    Float64 named like a depth, topic), "notes": [...], "problems": [...], "format": "rosbag1" |
    "rosbag2", "storage": None | "sqlite3" | "mcap", "suggested_command": str (paths and topics
    quoted for the shell)}. A bag whose topics cannot be
    resolved still gets its listing, with the reason in "problems".
    """
    path = _check_bag_path(path)
    with open_bag(path) as bag:
        reader = bag.reader
        try:
            types = _topic_types(reader)
            counts = {t: int(info.msgcount) for t, info in reader.topics.items()}
            n = int(reader.message_count)
            start = rosmsg.ns_to_seconds(reader.start_time) if n else None
            end = rosmsg.ns_to_seconds(reader.end_time - 1) if n else None
        except Exception as err:  # rosbags raises ReaderError, UnicodeDecodeError, struct.error ...
            raise LogReadError(f"{path}: cannot list the bag ({type(err).__name__}: {err})") from err
    problems: List[str] = []
    try:
        chosen = resolve_topics(types, source=str(path))
    except LogReadError as err:
        problems.append(str(err))
        chosen = {"dvl": None, "imu": None, "truth": None, "fix_candidates": [],
                  "depth_candidates": [], "notes": []}
    roles = {chosen[r]: r for r in ("dvl", "imu", "truth") if chosen.get(r)}
    fix_topics = list(chosen["fix_candidates"])
    depth_cands = list(chosen["depth_candidates"])
    depth_topic = depth_cands[0] if len(depth_cands) == 1 else None
    roles.update({t: "fix (suggested)" for t in fix_topics})
    if depth_topic:
        roles[depth_topic] = "depth (suggested)"
    topics = {t: {"type": types[t], "count": counts.get(t, 0), "role": roles.get(t)}
              for t in sorted(types)}
    q = shlex.quote
    command = f"gridnav replay {q(str(path))} -o {q('out/' + path.stem)}"
    if chosen["dvl"]:
        command += f" --dvl-topic {q(chosen['dvl'])} --imu-topic {q(chosen['imu'])}"
        if chosen["truth"]:
            command += f" --truth-topic {q(chosen['truth'])}"
    for topic in fix_topics:
        command += f" --fix-topic {q(topic)}"
    navsat = [t for t in fix_topics if types[t] == rosmsg.NAVSATFIX]
    mixed = bool(navsat) and len(navsat) < len(fix_topics)
    datum = first_navsat_datum(path, navsat) if navsat else None
    if datum is not None:  # what replay takes without --datum, written out: the same frame every time
        datum = (round(datum[0], 10), round(datum[1], 10), round(datum[2], 3))  # 0.01 mm, 1 mm
        command += " --datum " + ",".join(repr(float(v)) for v in datum)
    if depth_topic:
        command += f" --depth-topic {q(depth_topic)}"
    notes = list(chosen["notes"])
    if fix_topics:
        notes.append(f"suggested fix topics (by type): {', '.join(fix_topics)}; check that they are "
                     "measurements (USBL, GPS), not estimates; PoseStamped / PointStamped fixes get "
                     f"--fix-std (default {DEFAULT_FIX_STD:g} m)")
    if navsat and datum is None:
        notes.append(f"no NavSatFix message on {', '.join(navsat)} has a fix (status NO_FIX or no messages): "
                     "no datum suggested")
    elif datum is not None:
        notes.append(f"--datum {datum[0]!r},{datum[1]!r},{datum[2]!r} (lat deg, lon deg, alt m) is the first "
                     f"valid NavSatFix on {', '.join(navsat)}, which replay takes as the ENU origin without --datum")
    if mixed:
        notes.append(f"fixes from NavSatFix ({', '.join(navsat)}) and from poses "
                     f"({', '.join(t for t in fix_topics if t not in navsat)}): if you know the geodetic origin "
                     "of the poses' world frame (for a bag from `gridnav simulate`, the scenario's datum_lat_deg, "
                     "datum_lon_deg), give it as --datum instead, else the two kinds may disagree")
    if len(depth_cands) > 1:
        notes.append(f"several depth candidates, none suggested: {', '.join(depth_cands)}")
    return {"path": str(path), "start_s": start, "end_s": end,
            "duration_s": (end - start) if n else 0.0, "message_count": n, "topics": topics,
            "dvl_topic": chosen["dvl"], "imu_topic": chosen["imu"],
            "truth_topic": chosen["truth"], "fix_topics": fix_topics, "depth_topic": depth_topic,
            "datum": list(datum) if datum is not None else None,
            "notes": list(bag.notes) + notes, "problems": problems, "format": bag.format,
            "storage": bag.storage, "suggested_command": command}



def first_navsat_datum(path, topics: Sequence[str]) -> Optional[Tuple[float, float, float]]:
    """(lat deg, lon deg, alt m) of the first NavSatFix with a fix (by header stamp, a zero stamp
    read as its receive time) over ``topics``: the datum read_bag takes without one; None if
    there is none."""
    best = None
    with open_bag(path) as bag:
        reader = bag.reader
        connections = [c for t in topics for c in reader.topics[t].connections]
        store = bag.typestore(connections)
        try:
            for conn, receive_ns, data in reader.messages(connections=connections):
                msg = bag.deserialize(store, data, conn.msgtype)
                fields = rosmsg.fix_fields(msg, conn.msgtype)
                if fields["latlonalt"] is None or not _navsat_has_fix(fields):
                    continue
                lla = [float(v) for v in fields["latlonalt"]]
                if not all(math.isfinite(v) for v in lla):
                    continue
                stamp = rosmsg.stamp_to_ns(msg.header.stamp) or receive_ns
                if best is None or stamp < best[0]:
                    best = (stamp, tuple(lla))
        except Exception as err:  # rosbags raises ReaderError, struct.error ...
            raise LogReadError(f"{path}: reading the NavSatFix topics failed ({type(err).__name__}: {err})") from err
    return best[1] if best else None


def check_fix_std(fix_std: float) -> float:
    """fix_std (m) as a float; ValueError unless finite and > 0."""
    try:
        value = float(fix_std)
    except (TypeError, ValueError):
        raise ValueError(f"fix_std must be a number of metres > 0, got {fix_std!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"fix_std must be a finite number of metres > 0, got {fix_std!r}")
    return value


def check_datum(datum) -> Optional[Tuple[float, float, float]]:
    """(lat deg, lon deg, alt m) of a datum given as 2 or 3 numbers (alt 0 by default), or None.
    ValueError for anything else, a latitude outside [-90, 90] or a longitude outside [-180, 360)."""
    if datum is None:
        return None
    try:
        values = tuple(float(v) for v in datum)
    except (TypeError, ValueError):
        raise ValueError(f"datum must be LAT,LON[,ALT] (deg, deg, m), got {datum!r}") from None
    if len(values) == 2:
        values += (0.0,)
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f"datum must be 2 or 3 finite numbers LAT,LON[,ALT] (deg, deg, m), got {datum!r}")
    if not -90.0 <= values[0] <= 90.0:
        raise ValueError(f"datum latitude must lie in [-90, 90] deg, got {values[0]:g} (LAT comes first)")
    if not -180.0 <= values[1] < 360.0:
        raise ValueError(f"datum longitude must lie in [-180, 360) deg, got {values[1]:g}")
    if abs(values[2]) > DATUM_MAX_ALTITUDE_M:
        raise ValueError(f"datum altitude must lie in [-{DATUM_MAX_ALTITUDE_M:g}, {DATUM_MAX_ALTITUDE_M:g}] m "
                         f"(ALT comes third, in metres), got {values[2]:g}")
    return values


#: m: a datum altitude outside this range (the deepest ocean trench to above the highest summit)
#: is warned about; beyond DATUM_MAX_ALTITUDE_M it is refused (no point of the Earth is there).
DATUM_PLAUSIBLE_ALTITUDE_M = (-11000.0, 9000.0)
DATUM_MAX_ALTITUDE_M = 2.0e7
#: m: NavSatFix fixes whose median horizontal distance from a given --datum exceeds this are
#: warned about: a local ENU frame about a datum holds a region of tens of km (beyond it the
#: tangent plane leaves the Earth's surface by d^2 / 2R: 785 m at 100 km).
DATUM_MAX_DISTANCE_M = 100e3


def datum_warnings(datum, xyz) -> list:
    """Warnings for a user-given datum (lat, lon, alt): an altitude outside
    DATUM_PLAUSIBLE_ALTITUDE_M, or NavSatFix fixes (xyz (k, 3) ENU about it) whose median
    horizontal distance from it exceeds DATUM_MAX_DISTANCE_M."""
    out = []
    lo, hi = DATUM_PLAUSIBLE_ALTITUDE_M
    if not lo <= datum[2] <= hi:
        out.append(f"--datum altitude {datum[2]:g} m is outside [{lo:g}, {hi:g}] m (the deepest ocean to above "
                   "the highest summit): check its third value (metres above the WGS84 ellipsoid)")
    xy = np.asarray(xyz, dtype=float).reshape(-1, 3)[:, :2]
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    if len(xy):
        d = float(np.median(np.hypot(xy[:, 0], xy[:, 1])))
        if d > DATUM_MAX_DISTANCE_M:
            out.append(f"the NavSatFix fixes lie {d / 1000:.0f} km from --datum {datum[0]:g},{datum[1]:g} (median): "
                       f"more than {DATUM_MAX_DISTANCE_M / 1000:g} km, farther than a local ENU frame about a datum "
                       "holds; check --datum (LAT first, then LON)")
    return out


def check_depth_parameters(water_density: float, atmospheric_pressure: float) -> Tuple[float, float]:
    """(density kg/m^3, pressure Pa) as floats; ValueError naming the option and the likely unit
    for a density outside [500, 2000] kg/m^3 (1.025 is g/cm^3) or a negative or non-finite
    atmospheric pressure, or one below 2000 Pa other than 0 (1013 is hPa; 0 reads gauge pressure)."""
    try:
        rho, p_atm = float(water_density), float(atmospheric_pressure)
    except (TypeError, ValueError):
        raise ValueError(f"water density and atmospheric pressure must be numbers, got "
                         f"{water_density!r} and {atmospheric_pressure!r}") from None
    if not (math.isfinite(rho) and 500.0 <= rho <= 2000.0):
        hint = " (that looks like g/cm^3: multiply by 1000)" if 0.5 <= rho <= 2.0 else ""
        raise ValueError(f"--water-density must be in kg/m^3 between 500 and 2000 (fresh water 997-1000, "
                         f"sea water 1025), got {water_density!r}{hint}")
    if not (math.isfinite(p_atm) and p_atm >= 0.0):
        raise ValueError(f"--atmospheric-pressure must be a finite number of Pa >= 0 (standard 101325; 0 "
                         f"for a sensor that reports gauge pressure), got {atmospheric_pressure!r}")
    if 0.0 < p_atm < 2000.0:
        raise ValueError(f"--atmospheric-pressure is in Pa: {atmospheric_pressure!r} looks like hPa/mbar or "
                         f"kPa (standard 101325 Pa = 1013.25 hPa = 101.325 kPa)")
    return rho, p_atm


def read_bag(path, dvl_topic: Optional[str] = None, imu_topic: Optional[str] = None,
             truth_topic: Optional[str] = None, frames: fr.FrameConfig = fr.FrameConfig(),
             use_receive_time: bool = False, progress: Optional[ProgressCallback] = None, *,
             dvl_default_std: float = fr.DEFAULT_DVL_STD,
             dvl_gap_threshold: Optional[float] = None,
             imu_gap_threshold: Optional[float] = None,
             name: Optional[str] = None,
             fix_topics: Sequence[str] = (), depth_topic: Optional[str] = None,
             fix_std: float = DEFAULT_FIX_STD, datum=None,
             water_density: float = WATER_DENSITY_KG_M3,
             atmospheric_pressure: float = ATMOSPHERIC_PA,
             dvl_frame_id: Optional[str] = None, imu_frame_id: Optional[str] = None) -> SensorLog:
    """Read a ROS 1 or ROS 2 bag into a SensorLog (body FLU / world ENU).

    path: the .bag file, or the ROS 2 bag (its folder, or a .db3 / .mcap file). dvl_topic,
    imu_topic, truth_topic: topic names or None (auto-detect,
    see the module docstring; ``truth_topic=""`` for none). frames: the sensors' conventions and
    mountings. use_receive_time: stamp samples with the bag receive time instead of the header.
    progress: called as ``progress(messages_done, messages_total)`` every 1000 messages and at
    the end. dvl_default_std (m/s): std for DVL samples without a usable covariance.
    dvl_gap_threshold, imu_gap_threshold (s): report gaps longer than this (default 5 x the
    median interval). name: the log's name (default: the file stem).
    fix_topics: position-fix topics (``log.fixes``, each fix's source its topic); fix_std (m):
    std of a fix without a usable covariance; datum: (lat deg, lon deg[, alt m]) of the local
    ENU origin for NavSatFix fixes (and a NavSatFix reference), default the first fix.
    depth_topic: the depth topic (``log.depth``); water_density (kg/m^3) and
    atmospheric_pressure (Pa) convert a FluidPressure (see :mod:`gridnav.io.pressure`).
    dvl_frame_id, imu_frame_id: read only the DVL / IMU messages with this header.frame_id
    (two sensors on one topic, :mod:`gridnav.io.sources`); None reads every message and refuses
    a topic whose messages carry several frame ids.

    Raises LogReadError for a missing file or topic, an unsupported message type, a message
    that cannot be decoded, a truncated/corrupt bag, or a pressure topic whose values are not
    absolute pressures in Pa; the message says what was read. ValueError for bad parameters.
    """
    path = _check_bag_path(path)
    if not isinstance(frames, fr.FrameConfig):
        raise ValueError("frames must be a gridnav.io.frames.FrameConfig")
    if not (dvl_default_std > 0 and math.isfinite(dvl_default_std)):
        raise ValueError(f"dvl_default_std must be a finite value > 0 m/s, got {dvl_default_std}")
    if isinstance(fix_topics, str):
        fix_topics = [fix_topics]
    fix_std = check_fix_std(fix_std)
    datum = check_datum(datum)
    water_density, atmospheric_pressure = check_depth_parameters(water_density, atmospheric_pressure)
    counts: Dict[str, int] = {}
    bag = open_bag(path)  # ROS 1 or ROS 2: only the container differs from here on
    reader = bag.reader
    try:
        types = _topic_types(reader)
        chosen = resolve_topics(types, dvl_topic, imu_topic, truth_topic, source=str(path),
                                fix_topics=fix_topics, depth_topic=depth_topic)
        roles: Dict[str, List[str]] = {}
        for role in ("dvl", "imu", "truth"):
            if chosen[role]:
                roles.setdefault(chosen[role], []).append(role)
        for topic in chosen["fixes"]:
            roles.setdefault(topic, []).append("fix")
        if chosen["depth"]:
            roles.setdefault(chosen["depth"], []).append("depth")
        infos = reader.topics
        connections = [c for t in roles for c in infos[t].connections]
        store = bag.typestore(connections)
        total = sum(int(infos[t].msgcount) for t in roles)
        raw: Dict[str, list] = {"dvl": [], "imu": [], "truth": [], "depth": []}
        received: Dict[str, list] = {"dvl": [], "imu": [], "truth": [], "depth": []}  # receive times
        fix_raw: Dict[str, list] = {t: [] for t in chosen["fixes"]}
        fix_received: Dict[str, list] = {t: [] for t in chosen["fixes"]}
        frame_ids: Dict[str, list] = {"dvl": [], "imu": []}  # header.frame_id of each message
        counts = {t: 0 for t in roles}
        zero_stamps = 0
        no_header = 0
        done = 0
        try:
            for conn, receive_ns, data in reader.messages(connections=connections):
                msg = bag.deserialize(store, data, conn.msgtype)
                if rosmsg.has_header(msg):
                    stamp_ns = rosmsg.stamp_to_ns(msg.header.stamp)
                else:  # std_msgs/Float64: no header
                    stamp_ns = receive_ns
                    no_header += 1
                if use_receive_time:
                    stamp_ns = receive_ns
                elif stamp_ns == 0 and receive_ns != 0:
                    stamp_ns = receive_ns
                    zero_stamps += 1
                t_msg, t_rec = rosmsg.ns_to_seconds(stamp_ns), rosmsg.ns_to_seconds(receive_ns)
                for role in roles[conn.topic]:
                    if role == "fix":
                        fix_raw[conn.topic].append((t_msg, rosmsg.fix_fields(msg, conn.msgtype)))
                        fix_received[conn.topic].append(t_rec)
                    else:
                        raw[role].append((t_msg, _EXTRACT[role](msg, conn.msgtype)))
                        received[role].append(t_rec)
                        if role in frame_ids:
                            frame = msg.header.frame_id if rosmsg.has_header(msg) else ""
                            frame_ids[role].append(str(frame).lstrip("/"))
                counts[conn.topic] += 1
                done += 1
                if progress is not None and done % 1000 == 0:
                    progress(done, total)
        except Exception as err:  # rosbags raises ReaderError, struct.error, AssertionError ...
            raise LogReadError(
                f"{path}: reading failed after {done} of {total} messages "
                f"({type(err).__name__}: {err}); read before the failure: "
                f"{_format_counts(counts)}") from err
        if progress is not None:
            progress(done, total)
    finally:
        reader.close()

    listed = {t: int(infos[t].msgcount) for t in roles}
    count_warnings = []
    if bag.format == "rosbag2":  # the storage must hold what metadata.yaml counts
        short = {t: (counts[t], n) for t, n in listed.items() if counts[t] < n}
        if short:
            missing = ", ".join(f"{t}: {got} of {n} ({n - got} missing)" for t, (got, n) in sorted(short.items()))
            raise LogReadError(
                f"{path}: the storage holds fewer messages than metadata.yaml counts ({missing}); the "
                f"storage is damaged or cut short, and a replay would skip the lost time silently; read: "
                f"{_format_counts(counts)}. `mcap recover` (MCAP) or `sqlite3 FILE.db3 .recover` (.db3) "
                "may restore what is left, then `ros2 bag reindex` rebuilds metadata.yaml")
        extra = {t: (counts[t], n) for t, n in listed.items() if counts[t] > n}
        if extra:
            count_warnings.append(
                "the storage holds more messages than metadata.yaml counts ("
                + ", ".join(f"{t}: {got}, listed {n}" for t, (got, n) in sorted(extra.items()))
                + "); metadata.yaml is out of date (`ros2 bag reindex` rebuilds it)")

    for role in ("dvl", "imu"):
        if not raw[role]:
            raise LogReadError(f"{path}: topic {chosen[role]} ({role}) has no messages; read: "
                               f"{_format_counts(counts)}")
    other_sources = {}
    for role, wanted, option in (("dvl", dvl_frame_id, "--dvl-frame-id"), ("imu", imu_frame_id, "--imu-frame-id")):
        keep = pick_frame_id(frame_ids[role], wanted, f"{path}: {role.upper()} topic {chosen[role]}", option)
        if not np.all(keep):
            other_sources[role] = int(np.count_nonzero(~keep))
            raw[role] = [r for r, k in zip(raw[role], keep) if k]
            received[role] = [r for r, k in zip(received[role], keep) if k]
            frame_ids[role] = [r for r, k in zip(frame_ids[role], keep) if k]
    report = {"source": str(path), "format": bag.format,
              "time_source": "receive" if use_receive_time else "header",
              "frames": frames.describe(), "dvl_topic": chosen["dvl"],
              "imu_topic": chosen["imu"], "truth_topic": chosen["truth"],
              "messages": dict(counts),
              "notes": list(bag.notes) + list(chosen["notes"]) + list(chosen["candidate_notes"])}
    if bag.storage:
        report["storage"] = bag.storage
    for role, wanted in (("dvl", dvl_frame_id), ("imu", imu_frame_id)):
        if wanted is not None:
            report[f"{role}_frame_id"] = wanted
            report[f"{role}_other_frame_ids_skipped"] = other_sources.get(role, 0)
            if other_sources.get(role):
                report["notes"].append(f"{role.upper()} topic {chosen[role]}: {other_sources[role]} messages "
                                       f"with another frame id than {wanted!r} were skipped")
    if count_warnings:
        report.setdefault("warnings", []).extend(count_warnings)
    if zero_stamps:
        report["notes"].append(f"{zero_stamps} messages had a zero header stamp; their "
                               "receive time was used")
    if no_header:
        report["notes"].append(f"{no_header} messages (std_msgs/Float64) have no header; their "
                               "receive time was used")
    dvl = convert_dvl_fields(raw["dvl"], frames, dvl_default_std)
    dvl.update(t_record=np.array(received["dvl"], dtype=float), source=f"DVL topic {chosen['dvl']}",
               frame_ids=frame_ids["dvl"])
    imu = convert_imu_fields(raw["imu"], frames, report, t_record=received["imu"])
    if imu is None:
        raise LogReadError(f"{path}: none of the {len(raw['imu'])} messages on {chosen['imu']} "
                           "carries an orientation (orientation_covariance[0] == -1 or a "
                           f"non-unit quaternion, REP-145); read: {_format_counts(counts)}")
    if imu is not None:
        imu["source"] = f"IMU topic {chosen['imu']}"
        imu["frame_ids"] = frame_ids["imu"]

    fixes = None
    if chosen["fixes"]:
        fixes = []
        report["fix_topics"] = list(chosen["fixes"])
        report["fix_std_m"] = fix_std
        if datum is None:  # the first fix (by stamp) over every NavSatFix topic
            datum_from = "first fix"
            firsts = [(t, f) for topic in chosen["fixes"] for t, f in fix_raw[topic]
                      if f["latlonalt"] is not None and not navsat_problem(f)]
            if firsts:  # the first valid one: an invalid fix is skipped (below), never the datum
                datum = navsat_datum(min(firsts, key=lambda item: item[0])[1])
        else:
            datum_from = "--datum"
        per_topic, no_fix, nonfinite, default_cov, invalid = {}, {}, {}, {}, {}
        for topic in chosen["fixes"]:
            conv = convert_fix_fields(fix_raw[topic], frames, fix_std, datum)
            keep = conv["keep"]
            no_fix[topic] = int(np.count_nonzero(conv["no_fix"]))
            bad = [r for r in conv["reason"] if r and not r.startswith("status")]
            nonfinite[topic] = sum(r == "non-finite position" for r in bad)
            kinds: Dict[str, int] = {}
            for r in bad:
                if r != "non-finite position":
                    kinds[_problem_kind(r)] = kinds.get(_problem_kind(r), 0) + 1
            invalid[topic] = kinds
            if kinds:
                first = next(r for r in bad if r != "non-finite position")
                report["notes"].append(
                    f"fix topic {topic}: {sum(kinds.values())} invalid NavSatFix messages were skipped ("
                    + ", ".join(f"{n} {kind}" for kind, n in sorted(kinds.items())) + f"; the first: {first})")
            default_cov[topic] = int(np.count_nonzero(conv["default_cov"] & keep))
            per_topic[topic] = int(np.count_nonzero(keep))
            if no_fix[topic]:
                report["notes"].append(f"fix topic {topic}: {no_fix[topic]} NavSatFix messages with "
                                       "status NO_FIX were skipped")
            if nonfinite[topic]:
                report["notes"].append(f"fix topic {topic}: {nonfinite[topic]} messages with a "
                                       "non-finite position were skipped")
            if not per_topic[topic]:
                report["notes"].append(f"fix topic {topic} gave no usable fix ({counts[topic]} messages)")
            t_rec = np.asarray(fix_received[topic], dtype=float)
            fixes.append({"t": conv["t"][keep], "xyz": conv["xyz"][keep], "cov": conv["cov"][keep],
                          "arrival": t_rec[keep], "t_record": t_rec[keep], "fix_source": topic,
                          "source": f"fix topic {topic}"})
        report["fixes_per_topic"] = per_topic
        report["fixes_no_fix_skipped"] = no_fix
        report["fixes_nonfinite_skipped"] = nonfinite
        report["fixes_invalid_skipped"] = invalid
        report["fixes_default_cov"] = default_cov
        navsat = [t for t in chosen["fixes"] if types[t] == rosmsg.NAVSATFIX]
        if datum is not None and navsat:
            report["datum"] = {"lat_deg": datum[0], "lon_deg": datum[1], "alt_m": datum[2],
                               "from": datum_from}
            if datum_from == "--datum":
                navsat_xyz = [f["xyz"] for f in fixes if f["fix_source"] in navsat]
                report.setdefault("warnings", []).extend(
                    datum_warnings(datum, np.concatenate(navsat_xyz) if navsat_xyz else np.zeros((0, 3))))
            if datum_from == "first fix" and len(navsat) < len(chosen["fixes"]):
                report.setdefault("warnings", []).append(
                    f"fixes from NavSatFix ({', '.join(navsat)}) and from poses "
                    f"({', '.join(t for t in chosen['fixes'] if t not in navsat)}) without --datum: the "
                    "NavSatFix fixes are placed about their first fix, the poses about the origin of the "
                    "world frame, so the two disagree by the distance between those points; pass the "
                    "world frame's origin as --datum LAT,LON[,ALT]")

    depth = None
    if chosen["depth"]:
        topic = chosen["depth"]
        report["depth_topic"] = topic
        kind = types[topic]
        if kind == rosmsg.FLUID_PRESSURE:
            pressures = np.array([f["pressure"] for _, f in raw["depth"]], dtype=float)
            check_pressure_values(pressures, atmospheric_pressure, f"{path}: depth topic {topic}")
            report["depth_source"] = "sensor_msgs/FluidPressure (absolute Pa), depth = (p - p_atm) / (rho g)"
            report["water_density_kg_m3"] = water_density
            report["atmospheric_pressure_pa"] = atmospheric_pressure
        elif kind == rosmsg.FLOAT64:
            report["depth_source"] = "std_msgs/Float64 data (m, positive down)"
        else:
            report["depth_source"] = f"{kind} position z (world {frames.world}; depth = -z up)"
        conv = convert_depth_fields(raw["depth"], frames, water_density, atmospheric_pressure)
        keep, implausible = conv["keep"], conv["implausible"]
        nonfinite_depth = int(np.count_nonzero(~keep & ~implausible))
        if nonfinite_depth:
            report["notes"].append(f"depth topic {topic}: {nonfinite_depth} messages with a "
                                   "non-finite value were skipped")
        report["depth_implausible_skipped"] = int(np.count_nonzero(implausible))
        if np.any(implausible):
            first = int(np.flatnonzero(implausible)[0])
            what = ("" if kind != rosmsg.FLUID_PRESSURE
                    else f" (fluid_pressure {raw['depth'][first][1]['pressure']:.6g} Pa)")
            report.setdefault("warnings", []).append(
                f"depth topic {topic}: {report['depth_implausible_skipped']} messages with an impossible depth "
                f"(deeper than {DEPTH_MAX_M:g} m or more than {DEPTH_MAX_ABOVE_SURFACE_M:g} m above the surface, "
                "or a pressure below a quarter of an atmosphere) "
                f"were skipped; the first: {conv['depth'][first]:.6g} m at {conv['t'][first]:.3f} s{what}")
        t_rec = np.asarray(received["depth"], dtype=float)
        depth = {"t": conv["t"][keep], "depth": conv["depth"][keep], "var": conv["var"][keep],
                 "t_record": t_rec[keep], "source": f"depth topic {topic}"}

    truth = (_convert_truth(raw["truth"], frames, report, t_record=received["truth"], datum=datum)
             if chosen["truth"] else None)
    if truth is not None:
        truth["source"] = f"reference topic {chosen['truth']}"
    if truth is not None and truth["t"].size == 0:
        report["notes"].append(f"reference topic {chosen['truth']} gave no usable sample "
                               f"({counts[chosen['truth']]} messages, none with a fix)"
                               if counts[chosen["truth"]] else
                               f"reference topic {chosen['truth']} has no messages")
        truth = None
    return assemble_log(dvl, imu, truth, name or path.stem, report,
                        dvl_gap_threshold=dvl_gap_threshold,
                        imu_gap_threshold=imu_gap_threshold, fixes=fixes, depth=depth)


def _typestore_for(connections, path: Path):
    store = make_typestore(register_a50=False)
    try:
        register_connection_types(store, connections)
        if rosbags_type_name(rosmsg.A50_DVL_TYPE) not in store.fielddefs:
            store = make_typestore(register_a50=True)
            register_connection_types(store, connections)
    except TypesysError as err:
        raise LogReadError(f"{path}: {err}") from err
    for conn in connections:
        if conn.msgtype not in store.fielddefs:
            raise LogReadError(f"{path}: topic {conn.topic}: unknown message type "
                               f"{conn.msgtype} and the bag carries no definition for it")
        expected = store.generate_msgdef(conn.msgtype)[1]
        if conn.digest and conn.digest != expected:
            raise LogReadError(
                f"{path}: topic {conn.topic}: the bag's {rosmsg.ros1_type_name(conn.msgtype)} "
                f"(md5 {conn.digest}) differs from the definition gridnav knows (md5 {expected})")
    return store


def convert_dvl_fields(raw, frames: fr.FrameConfig, default_std: float) -> dict:
    """DVL samples [(t, rosmsg.dvl_fields(msg, type)), ...] -> body-frame arrays (t, v_body, valid,
    cov, fom, altitude, default_cov).  Shared by read_bag and the ROS node, so both convert alike."""
    n = len(raw)
    t = np.empty(n)
    v = np.empty((n, 3))
    cov = np.zeros((n, 3, 3))  # zero = unknown -> default
    valid = np.empty(n, dtype=bool)
    fom = np.empty(n)
    altitude = np.empty(n)
    for i, (ti, (vi, ci, ok, fi, ai)) in enumerate(raw):
        t[i], v[i], valid[i], fom[i], altitude[i] = ti, vi, ok, fi, ai
        if ci is not None:
            cov[i] = ci
    default_cov = fr.is_unknown_covariance(cov)
    v_body, cov_body = fr.dvl_velocity_to_body(v, cov, frames, default_std=default_std)
    return {"t": t, "v_body": v_body, "valid": valid, "cov": cov_body, "fom": fom,
            "altitude": altitude, "default_cov": default_cov}


def convert_imu_fields(raw, frames: fr.FrameConfig, report: dict,
                       t_record=None) -> Optional[dict]:
    """IMU samples [(t, rosmsg.imu_fields(msg)), ...] -> world-ENU yaw arrays; drops and counts
    (in report) samples without orientation.  Shared by read_bag and the ROS node.
    t_record: (m,) s, the samples' receive times (kept as "t_record" for the samples kept)."""
    m = len(raw)
    t = np.empty(m)
    q = np.empty((m, 4))
    ori_cov = np.empty((m, 3, 3))
    omega = np.empty((m, 3))
    omega_cov = np.empty((m, 3, 3))
    has_ori = np.empty(m, dtype=bool)
    for i, (ti, fields) in enumerate(raw):
        t[i] = ti
        q[i], ori_cov[i], omega[i], omega_cov[i] = fields
        has_ori[i] = rosmsg.imu_has_orientation(q[i], ori_cov[i])
    report["imu_dropped_no_orientation"] = int(np.count_nonzero(~has_ori))
    if not np.any(has_ori):
        return None
    t, q, ori_cov, omega, omega_cov = t[has_ori], q[has_ori], ori_cov[has_ori], \
        omega[has_ori], omega_cov[has_ori]
    roll, pitch, yaw = fr.imu_orientation_to_body_rpy(q, frames)
    extra = {} if t_record is None else {"t_record": np.asarray(t_record, dtype=float)[has_ori]}
    has_rate = np.array([rosmsg.imu_has_angular_velocity(c) for c in omega_cov], dtype=bool)
    yaw_rate = np.where(has_rate, fr.imu_yaw_rate_to_body(omega, frames), np.nan)
    rate_var = np.where(has_rate, fr.imu_yaw_rate_variance_to_body(omega_cov, frames), np.nan)
    yaw_var = np.array([rosmsg.imu_yaw_variance(c) for c in ori_cov])
    return {"t": t, "yaw": yaw, "yaw_rate": yaw_rate, "yaw_var": yaw_var,
            "yaw_rate_var": rate_var, "roll": roll, "pitch": pitch, **extra}


def _navsat_has_fix(fields: dict) -> bool:
    return fields["status"] is None or fields["status"] > rosmsg.NAVSAT_STATUS_NO_FIX


def navsat_problem(fields: dict) -> str:
    """"" when NavSatFix fields (rosmsg.fix_fields) make a usable fix, else why not: status
    NO_FIX, a latitude outside [-90, 90] deg or a longitude outside [-180, 180] deg (NaN and
    Inf included), or an altitude that is infinite or beyond NAVSAT_MAX_ABS_ALTITUDE_M. A NaN
    altitude is allowed (a 2-D fix): the fix has no z. Each message is judged on its own."""
    if not _navsat_has_fix(fields):
        return "status NO_FIX"
    lat, lon, alt = (float(v) for v in fields["latlonalt"])
    if not -90.0 <= lat <= 90.0:
        return f"latitude {lat:g} outside [-90, 90] deg"
    if not -180.0 <= lon <= 180.0:
        return f"longitude {lon:g} outside [-180, 180] deg"
    if not (math.isnan(alt) or abs(alt) <= NAVSAT_MAX_ABS_ALTITUDE_M):
        return f"altitude {alt:g} outside [-{NAVSAT_MAX_ABS_ALTITUDE_M:g}, {NAVSAT_MAX_ABS_ALTITUDE_M:g}] m"
    return ""


def navsat_datum(fields: dict) -> Tuple[float, float, float]:
    """The datum a valid NavSatFix makes: its latitude, longitude and altitude (0, the
    ellipsoid, where the altitude is NaN)."""
    lat, lon, alt = (float(v) for v in fields["latlonalt"])
    return (lat, lon, 0.0 if math.isnan(alt) else alt)


def _problem_kind(reason: str) -> str:
    """The counted kind of a skip reason: its first word ("latitude", "longitude", ...)."""
    return reason.split(" ", 1)[0] if not reason.startswith("status") else "no_fix"


def _geodetic_to_enu_rows(lla: np.ndarray, datum: Tuple[float, float, float]) -> np.ndarray:
    """ENU (k, 3) m about datum of (k, 3) lat deg, lon deg, alt m; row by row alike whether
    converted alone (the node) or in a batch (frames._apply: no BLAS)."""
    d = geodetic_to_ecef(lla[:, 0], lla[:, 1], lla[:, 2]) - geodetic_to_ecef(*datum)
    return fr._apply(ecef_to_enu_matrix(datum[0], datum[1]), d.reshape(-1, 3))


def convert_fix_fields(raw, frames: fr.FrameConfig, default_std: float = DEFAULT_FIX_STD,
                       datum=None) -> dict:
    """Fix messages of one topic [(t, rosmsg.fix_fields(msg, type)), ...] -> world-ENU arrays.
    Shared by read_bag and the ROS node, so both convert a message alike.

    Returns {"t" (k,) s, "xyz" (k, 3) m ENU (z NaN where not measured), "cov" (k, 3, 3) m^2 (z
    row and column NaN there), "keep" (k,) bool (False: skipped), "no_fix" (k,) bool (a NavSatFix
    with status NO_FIX: skipped), "reason" (k,) str ("" when kept, else why skipped: see
    navsat_problem; "non-finite position"), "default_cov" (k,) bool (given default_std), "datum"}.

    Poses: position and covariance in ``frames.world``, rotated into ENU (a NED fix (n, e, d)
    becomes (e, n, -d)). NavSatFix: ENU about ``datum`` = (lat deg, lon deg, alt m), default
    (None) the first *valid* NavSatFix (navsat_problem; NaN altitude: 0), which is returned as
    "datum" (a live user passes it back with the next message); an invalid one is skipped with
    its reason and never becomes the datum. A fix with a NaN altitude is placed on the tangent
    plane at the datum's altitude and has no z. Its covariance is already ENU. A covariance that is unknown
    (None, all zero, a negative diagonal, non-finite) or whose horizontal block is not positive
    definite becomes default_std^2 I; a vertical variance >= UNMEASURED_Z_VARIANCE means no z;
    a non-positive one gets default_std^2. Non-finite horizontal positions are skipped (keep False).
    """
    default_std = check_fix_std(default_std)
    k = len(raw)
    t = np.empty(k)
    xyz = np.full((k, 3), np.nan)
    cov = np.zeros((k, 3, 3))
    keep = np.ones(k, dtype=bool)
    no_fix = np.zeros(k, dtype=bool)
    default_cov = np.zeros(k, dtype=bool)
    world = np.zeros(k, dtype=bool)  # rows whose position and covariance are in frames.world
    reason = np.full(k, "", dtype=object)
    datum = check_datum(datum)
    for i, (ti, f) in enumerate(raw):
        t[i] = ti
        if f["latlonalt"] is not None:
            problem = navsat_problem(f)
            if problem:
                no_fix[i] = not _navsat_has_fix(f)
                keep[i], reason[i] = False, problem
                continue
            if datum is None:
                datum = navsat_datum(f)
            lla = np.asarray(f["latlonalt"], dtype=float)
            no_alt = math.isnan(lla[2])
            if no_alt:
                lla = np.array([lla[0], lla[1], datum[2]])
            xyz[i] = _geodetic_to_enu_rows(lla.reshape(1, 3), datum)[0]
            if no_alt:
                xyz[i, 2] = np.nan
        else:
            xyz[i] = np.asarray(f["position"], dtype=float)
            world[i] = True
        if f["cov"] is None:
            default_cov[i] = True
        else:
            cov[i] = f["cov"]
    if np.any(world):
        z_known = np.isfinite(xyz[:, 2])
        pos = xyz[world].copy()
        pos[~z_known[world], 2] = 0.0  # a NaN z would spread into x and y through NED
        xyz[world] = fr.world_to_enu_position(pos, frames)
        xyz[world & ~z_known, 2] = np.nan
        a = frames.world_matrix
        cov[world] = np.stack([fr._congruence(a, c) for c in cov[world]])
    finite = np.all(np.isfinite(xyz[:, :2]), axis=1)
    reason[keep & ~finite] = "non-finite position"
    keep &= finite
    h = cov[:, :2, :2]
    usable = (~fr.is_unknown_covariance(cov) if k else np.zeros(0, bool))
    with np.errstate(invalid="ignore", over="ignore"):  # a non-finite or huge covariance: not usable
        det = h[:, 0, 0] * h[:, 1, 1] - h[:, 0, 1] * h[:, 1, 0]
        usable &= np.all(np.isfinite(h), axis=(1, 2)) & (h[:, 0, 0] > 0) & (h[:, 1, 1] > 0) & (det > 0)
        usable &= np.abs(h[:, 0, 1] - h[:, 1, 0]) <= 1e-9 * np.maximum(h[:, 0, 0], h[:, 1, 1])
    default_cov |= ~usable
    var = default_std ** 2
    cov[default_cov] = var * np.eye(3)
    zvar = cov[:, 2, 2].copy()
    cov[(zvar <= 0) | ~np.isfinite(zvar), 2, 2] = var
    no_z = (cov[:, 2, 2] >= UNMEASURED_Z_VARIANCE) | ~np.isfinite(xyz[:, 2])
    xyz[no_z, 2] = np.nan
    cov[no_z, 2, :] = np.nan
    cov[no_z, :, 2] = np.nan
    return {"t": t, "xyz": xyz, "cov": cov, "keep": keep, "no_fix": no_fix, "reason": reason,
            "default_cov": default_cov, "datum": datum}


def check_pressure_values(pressure_pa, atmospheric_pressure: float, where: str) -> None:
    """LogReadError where FluidPressure values cannot be absolute pressures in Pa under water:
    a median below half the atmospheric pressure (a driver publishing hPa/mbar, kPa or bar, or
    gauge pressure: then pass atmospheric_pressure 0)."""
    p = np.asarray(pressure_pa, dtype=float)
    p = p[np.isfinite(p)]
    if p.size == 0 or atmospheric_pressure <= 0:
        return
    median = float(np.median(p))
    if median < 0.5 * atmospheric_pressure:
        raise LogReadError(
            f"{where}: the median fluid_pressure is {median:.6g}, below half the atmospheric pressure "
            f"({atmospheric_pressure:g} Pa): sensor_msgs/FluidPressure is absolute Pa, so the driver "
            "publishes another unit (hPa/mbar: about 1013 at the surface; kPa: 101.3; bar: 1.013) or gauge "
            "pressure (then pass --atmospheric-pressure 0)")


def convert_depth_fields(raw, frames: fr.FrameConfig, water_density: float = WATER_DENSITY_KG_M3,
                         atmospheric_pressure: float = ATMOSPHERIC_PA) -> dict:
    """Depth messages [(t, rosmsg.depth_fields(msg, type)), ...] -> {"t" (k,) s, "depth" (k,) m
    positive down, "var" (k,) m^2 (NaN: unknown, the estimator's default_depth_std), "keep"
    (k,) bool (finite and plausible), "implausible" (k,) bool (finite, but deeper than
    DEPTH_MAX_M or more than DEPTH_MAX_ABOVE_SURFACE_M above the surface, or a FluidPressure
    below a quarter of atmospheric_pressure (gauge, atmospheric_pressure 0: below -101325 Pa):
    skipped)}. Shared by read_bag and the ROS node.

    FluidPressure: depth = (p - atmospheric_pressure) / (water_density g), variance likewise
    (:mod:`gridnav.io.pressure`). Float64: the depth itself. Poses: the position in
    ``frames.world`` to ENU, depth = -z (NED: the z itself), variance the pose's z variance.
    """
    k = len(raw)
    t = np.empty(k)
    depth = np.full(k, np.nan)
    var = np.full(k, np.nan)
    low_pressure = np.zeros(k, dtype=bool)
    # An absolute pressure below a quarter of the atmosphere's (the air at 10 km) or a gauge
    # pressure below minus one atmosphere cannot come from a sensor in water or at its surface.
    p_min = 0.25 * atmospheric_pressure if atmospheric_pressure > 0 else -ATMOSPHERIC_PA
    for i, (ti, f) in enumerate(raw):
        t[i] = ti
        if f["pressure"] is not None:
            low_pressure[i] = bool(f["pressure"] < p_min)
            depth[i] = pressure_to_depth(f["pressure"], water_density, atmospheric_pressure)
            var[i] = pressure_variance_to_depth(f["pressure_var"], water_density)
        elif f["depth"] is not None:
            depth[i] = f["depth"]
        elif f["position"] is not None:
            depth[i] = -fr.world_to_enu_position(np.asarray(f["position"], float), frames)[2]
            var[i] = f["z_var"]
    var = np.where(np.isfinite(var) & (var > 0), var, np.nan)
    finite = np.isfinite(depth)
    with np.errstate(invalid="ignore"):
        implausible = finite & ((depth > DEPTH_MAX_M) | (depth < -DEPTH_MAX_ABOVE_SURFACE_M) | low_pressure)
    return {"t": t, "depth": depth, "var": var, "keep": finite & ~implausible, "implausible": implausible}


def _convert_truth(raw, frames: fr.FrameConfig, report: dict, t_record=None,
                   datum=None) -> Optional[dict]:
    k = len(raw)
    t = np.array([r[0] for r in raw], dtype=float)
    fields = [r[1] for r in raw]
    fix = np.array([f["fix"] for f in fields], dtype=bool)
    report["truth_dropped_no_fix"] = int(np.count_nonzero(~fix))
    if k and fields[0]["latlonalt"] is not None:  # a NavSatFix reference: judged as fixes are
        invalid = np.array([bool(f["fix"]) and bool(navsat_problem({"status": None, "latlonalt": f["latlonalt"]}))
                            for f in fields], dtype=bool)
        if np.any(invalid):
            report["truth_dropped_invalid"] = int(np.count_nonzero(invalid))
            report["notes"].append(f"reference: {report['truth_dropped_invalid']} NavSatFix messages with an "
                                   "impossible latitude, longitude or altitude were dropped")
            fix &= ~invalid
    xy = np.full((k, 2), np.nan)
    yaw = np.full(k, np.nan)
    v_body = np.full((k, 2), np.nan)
    if k and fields[0]["latlonalt"] is not None:
        good = np.flatnonzero(fix)
        if good.size:
            lla = np.array([fields[i]["latlonalt"] for i in good])
            ref = np.asarray(datum, float) if datum is not None else lla[int(np.argmin(t[good]))]
            xy[good] = geodetic_to_local_enu(lla[:, 0], lla[:, 1], lla[:, 2], tuple(ref))[:, :2]
            report["truth_origin_lat_lon_alt"] = [float(v) for v in ref]
    elif k:
        pos = np.array([f["position"] for f in fields])
        xy[:] = fr.world_to_enu_position(pos, frames)[:, :2]
        has_q = np.array([f["q"] is not None for f in fields], dtype=bool)
        if np.any(has_q):
            q = np.array([f["q"] for f in fields if f["q"] is not None])
            yaw[has_q] = fr.pose_orientation_to_yaw(q, frames)
        has_v = np.array([f["v_body"] is not None for f in fields], dtype=bool)
        if np.any(has_v):
            v = np.array([f["v_body"] for f in fields if f["v_body"] is not None])
            v_body[has_v] = fr.sensor_to_body_flu(v, frames)[:, :2]
    out = {"t": t[fix], "xy": xy[fix], "yaw": yaw[fix], "v_body": v_body[fix]}
    if t_record is not None:
        out["t_record"] = np.asarray(t_record, dtype=float).reshape(-1)[fix]
    return out


_EXTRACT = {"dvl": rosmsg.dvl_fields, "imu": lambda msg, _type: rosmsg.imu_fields(msg),
            "truth": rosmsg.truth_fields, "depth": rosmsg.depth_fields}
