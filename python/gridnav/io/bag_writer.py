"""SensorLog -> ROS 1 bag (:func:`write_bag`) or ROS 2 bag (:func:`write_rosbag2`, sqlite3 or
MCAP storage), with ``rosbags``, readable by :func:`gridnav.io.bag.read_bag` and by ROS.

Topics written (frame ids in brackets):

- ``/dvl/twist``: geometry_msgs/TwistWithCovarianceStamped [dvl_link]; velocity and its 3x3
  covariance in the DVL frame; the angular block is unmeasured (variance 1e6 on its diagonal).
  The message has no validity flag, so an invalid sample is written with a NaN velocity (the
  reader marks non-finite velocities invalid).
- ``/dvl/data``: waterlinked_a50_ros_driver/DVL [dvl_link]; velocity (also of invalid samples)
  with ``velocity_valid``; ``fom`` = the log's fom where finite, else sqrt of the largest
  variance of the sensor-frame covariance; ``altitude`` = -1 where unknown; ``time`` = ms since
  the previous sample (as the A50 reports it); no beams; ``status`` 0; ``form`` empty.
- ``/imu/data``: sensor_msgs/Imu [imu_link]; orientation from yaw and roll/pitch (0 where NaN);
  ``orientation_covariance`` = diag(0, 0, yaw_var) (all 0 where yaw_var is NaN: unknown);
  ``angular_velocity`` = the body yaw rate about body z, roll/pitch rates 0 (element 0 of its
  covariance -1 where the yaw rate is NaN: not provided); linear acceleration not provided.
- ``/ground_truth/odom`` (if the log has truth): nav_msgs/Odometry [odom -> base_link]; x, y,
  z (the truth's z, up in ENU; 0 where NaN), orientation from yaw (an all-zero quaternion where
  yaw is NaN), twist linear = (surge, sway, 0) in the body frame.
- ``/usbl/pose`` (fixes with source ``usbl`` or ``/usbl/pose``):
  geometry_msgs/PoseWithCovarianceStamped [odom, the truth's world frame]; position in
  ``frames.world`` (a NaN z is written 0 with variance 1e6), covariance = the fix's 3x3 in that
  frame; no orientation: identity quaternion, rotation variances 1e6 (unmeasured).
- ``/gps/fix`` (fixes with source ``gps`` or ``/gps/fix``): sensor_msgs/NavSatFix [gps_link];
  latitude/longitude/altitude of the ENU fix about the log's datum (``datum=`` or
  ``log.report["datum"]`` = {"lat_deg", "lon_deg", "alt_m"}, see
  :mod:`gridnav.io.geodesy_inverse`); a fix without z is put on the surface (up = 0) with
  variance 1e6 on up; ``position_covariance`` in ENU as NavSatFix defines it, type
  DIAGONAL_KNOWN (2) or KNOWN (3) when it has off-diagonal terms; status STATUS_FIX, service
  GPS.
- ``/pressure`` (if the log has depth samples): sensor_msgs/FluidPressure [pressure_link];
  absolute pressure in Pa from the depth, ``variance`` in Pa^2 (0 = unknown), by
  :mod:`gridnav.io.pressure` (1025 kg/m^3, 101325 Pa at the surface).

Header stamps are the sample times and the bag receive time equals the header stamp, both the
same integer nanoseconds (see :func:`gridnav.io.rosmsg.seconds_to_ns` for the rounding), except
for position fixes: their header stamp is the measurement time and their receive time the
arrival time (``PositionFixes.arrival``; the measurement time where NaN), as a live system
records delayed fixes. Any other fix source is an error (its topic would be a guess).
Data are converted back into the conventions of ``frames`` (the inverse of the reader's chain),
so ``read_bag(path, frames=frames)`` returns the log.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer

from ..data import SensorLog
from . import frames as fr
from . import rosmsg
from .bag_types import make_typestore, rosbags_type_name
from .geodesy_inverse import local_enu_to_geodetic
from .pressure import depth_to_pressure, depth_variance_to_pressure

DVL_TWIST_TOPIC = "/dvl/twist"
DVL_A50_TOPIC = "/dvl/data"
IMU_TOPIC = "/imu/data"
TRUTH_TOPIC = "/ground_truth/odom"
USBL_TOPIC = "/usbl/pose"
GPS_TOPIC = "/gps/fix"
PRESSURE_TOPIC = "/pressure"
FLUID_PRESSURE = "sensor_msgs/FluidPressure"

#: Fix sources written as poses on USBL_TOPIC and as NavSatFix on GPS_TOPIC.
USBL_SOURCES = ("usbl", USBL_TOPIC)
GPS_SOURCES = ("gps", GPS_TOPIC)

_UNMEASURED_VARIANCE = 1e6


def _datum(log: SensorLog, datum):
    """(lat deg, lon deg, alt m) from the argument or log.report["datum"], else None."""
    if datum is None:
        d = log.report.get("datum") if isinstance(log.report, dict) else None
        if not d:
            return None
        try:
            datum = (d["lat_deg"], d["lon_deg"], d.get("alt_m", 0.0))
        except (KeyError, TypeError, AttributeError):
            raise ValueError(f"log.report['datum'] must be {{'lat_deg', 'lon_deg', 'alt_m'}}, "
                             f"got {d!r}") from None
    values = tuple(float(v) for v in datum)
    if len(values) == 2:
        values += (0.0,)
    if len(values) != 3 or not all(np.isfinite(values)):
        raise ValueError(f"datum must be finite (lat deg, lon deg[, alt m]), got {datum!r}")
    return values


def write_bag(log: SensorLog, path, frames: fr.FrameConfig = fr.FrameConfig(), *,
              overwrite: bool = False, datum=None) -> Path:
    """Write ``log`` as a ROS 1 bag at ``path``; returns the path.

    datum: (lat deg, lon deg[, alt m]) of the ENU origin for GPS fixes; default
    ``log.report["datum"]`` (the simulator sets it from the scenario).

    Raises FileExistsError when ``path`` exists and overwrite is False, ValueError for negative
    or non-finite sample times (ROS 1 times are unsigned), fixes of an unknown source, and GPS
    fixes without a datum. The bag is written to a temporary file beside ``path`` and moved
    into place, so a failed write leaves no partial bag.
    """
    path = _check_write_args(log, frames, path, overwrite, "write_bag")
    store = make_typestore()
    topics, messages = _encode_log(log, frames, store, store.serialize_ros1, datum)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    if tmp.exists():
        tmp.unlink()
    try:
        with Writer(tmp) as writer:
            conns = [writer.add_connection(topic, msgtype, typestore=store)
                     for topic, msgtype in topics]
            for ns, topic_index, _, data in messages:
                writer.write(conns[topic_index], ns, data)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


#: Storage plugins :func:`write_rosbag2` writes (rosbag2's names).
ROS2_STORAGES = ("sqlite3", "mcap")
#: rosbag2 metadata version written: 8 (Jazzy's; readable by rosbags and by ROS 2 from Jazzy on).
ROS2_BAG_VERSION = 8


def write_rosbag2(log: SensorLog, path, frames: fr.FrameConfig = fr.FrameConfig(), *,
                  storage: str = "sqlite3", overwrite: bool = False, datum=None) -> Path:
    """Write ``log`` as a ROS 2 bag: the folder ``path`` with ``metadata.yaml`` and one storage
    file (``<name>_0.db3`` for ``storage="sqlite3"``, ``<name>_0.mcap`` for ``"mcap"``), CDR
    serialised; returns the path.

    Topics, types (ROS 2 names, ``geometry_msgs/msg/TwistWithCovarianceStamped`` ...), frame
    ids, stamps and receive times are those of :func:`write_bag` (the A50 message keeps its
    ROS 1 package and layout, ``waterlinked_a50_ros_driver/msg/DVL``, less the header's seq,
    which ROS 2 headers lack), so ``read_bag(path)`` returns what ``read_bag`` of the ROS 1 bag
    does. Both storage files carry the message definitions (MCAP schemas; the sqlite3
    message_definitions table), so ROS 2 tools need not know the A50 package.

    Raises ValueError for an unknown storage, a rosbags too old to write it, times that do not
    fit a ROS 2 time (int32 seconds) and everything :func:`write_bag` refuses; FileExistsError
    as write_bag, and with overwrite for a folder holding anything but a ROS 2 bag's files
    (metadata.yaml, .db3, .mcap), which is never deleted. The folder is built under a temporary
    sibling and moved into place, so a failed write leaves no partial bag.
    """
    if storage not in ROS2_STORAGES:
        raise ValueError(f"storage must be one of {', '.join(ROS2_STORAGES)}, got {storage!r}")
    path = _check_write_args(log, frames, path, overwrite, "write_rosbag2")
    if path.is_dir() and not path.is_symlink():
        foreign = sorted(p.name for p in path.iterdir()
                         if not (p.is_file() and (p.name == "metadata.yaml" or p.suffix in (".db3", ".mcap")
                                                  or p.name.endswith((".db3-wal", ".db3-shm")))))
        if foreign:
            raise FileExistsError(f"{path} is a folder holding more than a ROS 2 bag "
                                  f"({', '.join(foreign[:5])}); write_rosbag2 does not replace it")
    from rosbags.rosbag2 import Writer as Writer2
    store = make_typestore(ros2=True)
    topics, messages = _encode_log(log, frames, store, store.serialize_cdr, datum)
    if messages and max(m[0] for m in messages) >= 2 ** 31 * 1_000_000_000:
        raise ValueError("a time stamp does not fit a ROS 2 time (int32 seconds)")
    work = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    try:
        tmp = work / path.name
        writer = _rosbag2_writer(Writer2, tmp, storage)
        with writer:
            conns = [writer.add_connection(topic, msgtype, typestore=store)
                     for topic, msgtype in topics]
            for ns, topic_index, _, data in messages:
                writer.write(conns[topic_index], ns, data)
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif path.exists() or path.is_symlink():
            path.unlink()
        os.rename(tmp, path)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return path


def _rosbag2_writer(writer_cls, path: Path, storage: str):
    """A rosbags rosbag2 Writer for ``storage``, across the rosbags versions gridnav accepts."""
    import rosbags
    from rosbags.rosbag2 import enums
    plugin = getattr(getattr(enums, "StoragePlugin", None), storage.upper(), None)
    try:
        if plugin is None:
            raise TypeError("no StoragePlugin")
        return writer_cls(path, version=ROS2_BAG_VERSION, storage_plugin=plugin)
    except TypeError:  # a rosbags without storage plugins or versions: sqlite3 only
        if storage != "sqlite3":
            raise ValueError(f"the installed rosbags {getattr(rosbags, '__version__', '?')} cannot "
                             f"write {storage} rosbag2 storage; use storage='sqlite3' or a newer "
                             "rosbags") from None
        return writer_cls(path)


def _check_write_args(log, frames, path, overwrite: bool, caller: str) -> Path:
    if not isinstance(log, SensorLog):
        raise ValueError("log must be a gridnav.data.SensorLog")
    if not isinstance(frames, fr.FrameConfig):
        raise ValueError("frames must be a gridnav.io.frames.FrameConfig")
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; remove it or choose another path "
                              f"({caller}(..., overwrite=True) replaces it)")
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _encode_log(log: SensorLog, frames: fr.FrameConfig, store, serialize, datum):
    """The log's messages for a bag: (topics [(topic, rosbags type name)], messages [(receive
    ns, topic index, seq, bytes)] sorted), built with ``store``'s types (ROS 1 or ROS 2: the
    header's ``seq`` is set where the store's Header has one) and encoded by ``serialize``
    (``store.serialize_ros1`` or ``store.serialize_cdr``)."""
    messages = []  # (ns, topic index, seq order, bytes)

    types = store.types
    Header = types["std_msgs/msg/Header"]
    Time = types["builtin_interfaces/msg/Time"]
    Vector3 = types["geometry_msgs/msg/Vector3"]
    Quaternion = types["geometry_msgs/msg/Quaternion"]
    header_has_seq = "seq" in getattr(Header, "__dataclass_fields__", {"seq": None})

    def header(seq: int, ns: int, frame_id: str):
        sec, nsec = divmod(ns, 1_000_000_000)
        if header_has_seq:
            return Header(seq=seq, stamp=Time(sec=sec, nanosec=nsec), frame_id=frame_id)
        return Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=frame_id)

    def vec(v):
        return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def stamps(t, what):
        try:
            return [rosmsg.seconds_to_ns(x) for x in np.asarray(t, float)]
        except ValueError as err:
            raise ValueError(f"{what}: {err}") from None

    # DVL ---------------------------------------------------------------------------------
    dvl = log.dvl
    dvl_ns = stamps(dvl.t, "log.dvl.t")
    v_s, cov_s = fr.body_velocity_to_dvl(dvl.v_body, dvl.cov, frames)
    twist_type = rosbags_type_name(rosmsg.TWIST_COV)
    a50_type = rosbags_type_name(rosmsg.A50_DVL_TYPE)
    TwistCov = types[twist_type]
    TwistWithCovariance = types["geometry_msgs/msg/TwistWithCovariance"]
    Twist = types["geometry_msgs/msg/Twist"]
    A50 = types[a50_type]
    angular_block = np.diag([_UNMEASURED_VARIANCE] * 3)
    prev_t = None
    for i, ns in enumerate(dvl_ns):
        cov6 = np.zeros((6, 6))
        cov6[:3, :3] = cov_s[i]
        cov6[3:, 3:] = angular_block
        linear = v_s[i] if dvl.valid[i] else np.full(3, np.nan)
        msg = TwistCov(header=header(i, ns, "dvl_link"),
                       twist=TwistWithCovariance(
                           twist=Twist(linear=vec(linear), angular=vec((0.0, 0.0, 0.0))),
                           covariance=cov6.reshape(36)))
        messages.append((ns, 0, i, serialize(msg, twist_type)))
        fom = float(dvl.fom[i]) if np.isfinite(dvl.fom[i]) else rosmsg.covariance_to_fom(cov_s[i])
        altitude = float(dvl.altitude[i]) if np.isfinite(dvl.altitude[i]) else -1.0
        dt_ms = 0.0 if prev_t is None else (float(dvl.t[i]) - prev_t) * 1000.0
        prev_t = float(dvl.t[i])
        msg = A50(header=header(i, ns, "dvl_link"), time=dt_ms, velocity=vec(v_s[i]), fom=fom,
                  altitude=altitude, beams=[], velocity_valid=bool(dvl.valid[i]), status=0,
                  form="")
        messages.append((ns, 1, i, serialize(msg, a50_type)))

    # IMU ---------------------------------------------------------------------------------
    imu = log.imu
    imu_ns = stamps(imu.t, "log.imu.t")
    if not np.all(np.isfinite(imu.yaw)):
        raise ValueError("log.imu.yaw must be finite (drop unknown headings before writing)")
    roll = np.where(np.isfinite(imu.roll), imu.roll, 0.0)
    pitch = np.where(np.isfinite(imu.pitch), imu.pitch, 0.0)
    q = np.asarray(fr.body_attitude_to_imu_orientation(roll, pitch, imu.yaw, frames)).reshape(-1, 4)
    has_rate = np.isfinite(imu.yaw_rate)
    omega = fr.body_yaw_rate_to_imu(np.where(has_rate, imu.yaw_rate, 0.0), frames).reshape(-1, 3)
    rate_cov = fr.body_yaw_rate_variance_to_imu(
        np.where(np.isfinite(imu.yaw_rate_var), imu.yaw_rate_var, 0.0), frames).reshape(-1, 3, 3)
    imu_type = rosbags_type_name(rosmsg.IMU)
    Imu = types[imu_type]
    not_provided = np.zeros(9)
    not_provided[0] = -1.0
    for i, ns in enumerate(imu_ns):
        ori_cov = np.zeros(9)
        if np.isfinite(imu.yaw_var[i]):
            ori_cov[8] = imu.yaw_var[i]
        msg = Imu(header=header(i, ns, "imu_link"),
                  orientation=Quaternion(x=float(q[i, 0]), y=float(q[i, 1]), z=float(q[i, 2]),
                                         w=float(q[i, 3])),
                  orientation_covariance=ori_cov,
                  angular_velocity=vec(omega[i]),
                  angular_velocity_covariance=(rate_cov[i].reshape(9) if has_rate[i]
                                               else not_provided.copy()),
                  linear_acceleration=vec((0.0, 0.0, 0.0)),
                  linear_acceleration_covariance=not_provided.copy())
        messages.append((ns, 2, i, serialize(msg, imu_type)))

    # Reference ---------------------------------------------------------------------------
    topics = [(DVL_TWIST_TOPIC, twist_type), (DVL_A50_TOPIC, a50_type), (IMU_TOPIC, imu_type)]
    if log.truth is not None and len(log.truth):
        truth = log.truth
        odom_type = rosbags_type_name(rosmsg.ODOMETRY)
        truth_index = len(topics)
        topics.append((TRUTH_TOPIC, odom_type))
        Odometry = types[odom_type]
        PoseWithCovariance = types["geometry_msgs/msg/PoseWithCovariance"]
        Pose = types["geometry_msgs/msg/Pose"]
        Point = types["geometry_msgs/msg/Point"]
        truth_ns = stamps(truth.t, "log.truth.t")
        z = np.where(np.isfinite(truth.z), truth.z, 0.0)
        pos = fr.enu_to_world_position(np.column_stack([truth.xy, z]), frames)
        twist_body = fr.sensor_to_body_flu(
            np.column_stack([truth.v_body, np.zeros(len(truth))]), frames)
        for i, ns in enumerate(truth_ns):
            if np.isfinite(truth.yaw[i]):
                qi = np.asarray(fr.body_yaw_to_pose_orientation(truth.yaw[i], frames)).reshape(4)
            else:
                qi = np.zeros(4)
            msg = Odometry(
                header=header(i, ns, "odom"), child_frame_id="base_link",
                pose=PoseWithCovariance(
                    pose=Pose(position=Point(x=float(pos[i, 0]), y=float(pos[i, 1]),
                                             z=float(pos[i, 2])),
                              orientation=Quaternion(x=float(qi[0]), y=float(qi[1]),
                                                     z=float(qi[2]), w=float(qi[3]))),
                    covariance=np.zeros(36)),
                twist=TwistWithCovariance(
                    twist=Twist(linear=vec(twist_body[i]), angular=vec((0.0, 0.0, 0.0))),
                    covariance=np.zeros(36)))
            messages.append((ns, truth_index, i, serialize(msg, odom_type)))

    # Position fixes ------------------------------------------------------------------------
    fixes = log.fixes
    if fixes is not None and len(fixes):
        sources = np.array(fixes.source, dtype=object)
        is_usbl = np.isin(sources, USBL_SOURCES)
        is_gps = np.isin(sources, GPS_SOURCES)
        unknown = sorted(set(sources[~(is_usbl | is_gps)]))
        if unknown:
            raise ValueError(f"log.fixes: no topic for source(s) {unknown}; write_bag knows "
                             f"{list(USBL_SOURCES)} ({USBL_TOPIC}) and {list(GPS_SOURCES)} "
                             f"({GPS_TOPIC})")
        fix_ns = stamps(fixes.t, "log.fixes.t")
        arrival = np.where(np.isfinite(fixes.arrival), fixes.arrival, fixes.t)
        arrival_ns = stamps(arrival, "log.fixes.arrival")
        if np.any(is_usbl):
            messages += _usbl_messages(store, serialize, header, fixes, np.flatnonzero(is_usbl), fix_ns,
                                       arrival_ns, frames, len(topics))
            topics.append((USBL_TOPIC, rosbags_type_name(rosmsg.POSE_COV)))
        if np.any(is_gps):
            ref = _datum(log, datum)
            if ref is None:
                raise ValueError("log.fixes has GPS fixes but no datum: pass write_bag(..., "
                                 "datum=(lat, lon, alt)) or set log.report['datum']")
            messages += _gps_messages(store, serialize, header, fixes, np.flatnonzero(is_gps), fix_ns,
                                      arrival_ns, ref, len(topics))
            topics.append((GPS_TOPIC, rosbags_type_name(rosmsg.NAVSATFIX)))

    # Depth -------------------------------------------------------------------------------
    depth = log.depth
    if depth is not None and len(depth):
        depth_ns = stamps(depth.t, "log.depth.t")
        if not np.all(np.isfinite(depth.depth)):
            raise ValueError("log.depth.depth must be finite")
        pressure_type = rosbags_type_name(FLUID_PRESSURE)
        FluidPressure = types[pressure_type]
        pa = depth_to_pressure(depth.depth)
        var = np.where(np.isfinite(depth.var), depth_variance_to_pressure(depth.var), 0.0)
        index = len(topics)
        topics.append((PRESSURE_TOPIC, pressure_type))
        for i, ns in enumerate(depth_ns):
            msg = FluidPressure(header=header(i, ns, "pressure_link"),
                                fluid_pressure=float(pa[i]), variance=float(var[i]))
            messages.append((ns, index, i, serialize(msg, pressure_type)))

    messages.sort(key=lambda m: (m[0], m[1], m[2]))
    return topics, messages


def _usbl_messages(store, serialize, header, fixes, rows, stamp_ns, record_ns, frames, index):
    """PoseWithCovarianceStamped messages of the fixes at ``rows``: (record ns, topic index,
    seq, bytes); header stamp = measurement time."""
    types = store.types
    pose_type = rosbags_type_name(rosmsg.POSE_COV)
    PoseCov = types[pose_type]
    PoseWithCovariance = types["geometry_msgs/msg/PoseWithCovariance"]
    Pose = types["geometry_msgs/msg/Pose"]
    Point = types["geometry_msgs/msg/Point"]
    Quaternion = types["geometry_msgs/msg/Quaternion"]
    m = frames.world_matrix.T  # world = m @ enu
    out = []
    for seq, k in enumerate(rows):
        xyz = np.array(fixes.xyz[k], dtype=float)
        cov = np.array(fixes.cov[k], dtype=float)
        if not np.isfinite(xyz[2]):
            xyz[2] = 0.0
            cov[2, :] = cov[:, 2] = 0.0
            cov[2, 2] = _UNMEASURED_VARIANCE
        if not (np.all(np.isfinite(xyz)) and np.all(np.isfinite(cov))):
            raise ValueError(f"log.fixes row {k}: a USBL fix needs a finite x, y and covariance")
        pos = fr.enu_to_world_position(xyz, frames)
        cov6 = np.zeros((6, 6))
        cov6[:3, :3] = m @ cov @ m.T
        cov6[3:, 3:] = np.eye(3) * _UNMEASURED_VARIANCE
        msg = PoseCov(header=header(seq, stamp_ns[k], "odom"),
                      pose=PoseWithCovariance(
                          pose=Pose(position=Point(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                                    orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
                          covariance=cov6.reshape(36)))
        out.append((record_ns[k], index, seq, serialize(msg, pose_type)))
    return out


def _gps_messages(store, serialize, header, fixes, rows, stamp_ns, record_ns, ref, index):
    """NavSatFix messages of the fixes at ``rows`` (ENU about ``ref``)."""
    types = store.types
    fix_type = rosbags_type_name(rosmsg.NAVSATFIX)
    NavSatFix = types[fix_type]
    NavSatStatus = types["sensor_msgs/msg/NavSatStatus"]
    enu = np.array(fixes.xyz[rows], dtype=float).reshape(-1, 3)
    cov = np.array(fixes.cov[rows], dtype=float).reshape(-1, 3, 3)
    no_z = ~np.isfinite(enu[:, 2])
    enu[no_z, 2] = 0.0
    cov[no_z, 2, :] = 0.0
    cov[no_z, :, 2] = 0.0
    cov[no_z, 2, 2] = _UNMEASURED_VARIANCE
    if not (np.all(np.isfinite(enu)) and np.all(np.isfinite(cov))):
        raise ValueError("log.fixes: a GPS fix needs a finite x, y and horizontal covariance")
    lat, lon, alt = local_enu_to_geodetic(enu, ref)
    out = []
    for seq, k in enumerate(rows):
        c = cov[seq]
        kind = (NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN if np.count_nonzero(c - np.diag(np.diag(c))) == 0
                else NavSatFix.COVARIANCE_TYPE_KNOWN)
        msg = NavSatFix(header=header(seq, stamp_ns[k], "gps_link"),
                        status=NavSatStatus(status=NavSatStatus.STATUS_FIX,
                                            service=NavSatStatus.SERVICE_GPS),
                        latitude=float(lat[seq]), longitude=float(lon[seq]), altitude=float(alt[seq]),
                        position_covariance=c.reshape(9), position_covariance_type=kind)
        out.append((record_ns[k], index, seq, serialize(msg, fix_type)))
    return out
