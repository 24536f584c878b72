"""The gridnav ROS 1 node: DVL + IMU (+ position fixes, depth) in; grid-cell, EKF and fusion odometry out.

One :class:`gridnav.pipeline.StreamingEstimator` does all the estimation, the same class that
``gridnav replay`` runs over a bag, and every message is converted by the bag reader's own
functions (:mod:`gridnav_ros.inputs`).  The estimator buffers IMU and DVL samples and orders
them by header stamp, so the published estimates do not depend on how the two topics
interleave on arrival: the node publishes one ``~grid/odom`` (and ``~ekf/odom``,
``~fusion/odom``) message per processed DVL sample, equal to the replay's output for that sample.

Position fixes and depth go to the estimator as they arrive, stamped at their measurement time
(the header stamp).  A fix that arrives after later DVL samples were processed (an acoustic fix
is 0.3-2 s late) makes the estimator re-run its recent history (docs/model.md, eq. 88); the
re-run revises outputs the node has already published.  Like robot_localization with
``smooth_lagged_data``, the node publishes only outputs newer than the last one it published
(the revised ones are counted, ``outputs_revised``): the fix shows from the next DVL sample on,
and from then on the outputs equal the replay's, which applies every fix at its measurement time.

An initial pose (``~initial_pose_topic``, geometry_msgs/PoseWithCovarianceStamped in
``~odom_frame``, as rviz's "2D Pose Estimate" publishes on ``/initialpose``) restarts the
estimator at that position (x, y, its std from the covariance, z); the heading keeps coming from
the IMU.  ``~estimator/initial_position`` (+ ``initial_position_std``, ``initial_z``) is the same at
start-up, which lets a restarted node continue where it was.

Threads: rospy runs each subscription's callback in its own thread; one lock serialises the
estimator, and outputs are published under it so they leave in stamp order.  Diagnostics and
the activity image come from one wall-clock worker thread (so they keep coming while a
``rosbag play --clock`` is paused); sensor ages are measured in ROS time (sim time aware).
Diagnostics go out through ``diagnostic_updater.Updater`` (three tasks: DVL input, IMU input,
estimator), which the worker forces at ``~diagnostics_rate``; the Updater's own ROS-time
``update()`` / ``~diagnostic_period`` are not used, so a paused playback does not stop them.

Topics (``~`` = the node's namespace, ``/gridnav`` by default):

- in: ``~dvl_topic`` (TwistWithCovarianceStamped, TwistStamped, Odometry or
  waterlinked_a50_ros_driver/DVL; ``~dvl_type`` "auto" subscribes with rospy.AnyMsg and takes
  the type from the publisher), ``~imu_topic`` (sensor_msgs/Imu), each of ``~fix_topics``
  (NavSatFix, PoseWithCovarianceStamped, PoseStamped, PointStamped, Odometry; the type from
  the publisher), ``~depth_topic`` (FluidPressure, Float64 or a pose's z), ``~initial_pose_topic``.
- out: ``~grid/odom``, ``~ekf/odom`` and ``~fusion/odom`` (nav_msgs/Odometry; z from depth in
  each), ``/tf`` (tf2_msgs/TFMessage, when ``~publish_tf``), ``~activity`` (sensor_msgs/Image;
  several grid modules side by side, a one-pixel separator column between them),
  ``/diagnostics`` (diagnostic_msgs/DiagnosticArray,
  statuses ``<node name>: DVL input``, ``...: IMU input``, ``...: estimator`` and, when
  configured, ``...: fix input`` and ``...: depth input``; the node name without its leading
  ``/`` as diagnostic_updater names them).
"""
from __future__ import annotations

import collections
import dataclasses
import math
import sys
import threading
import time
from typing import Deque, Dict, List, Optional

import diagnostic_updater
import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image, Imu

from gridnav import FixDecision
from gridnav.fixes import systematic_rejections
from gridnav.io import rosmsg
from gridnav.pipeline import EstimateOutput, EstimatorConfig, StreamingEstimator

from . import inputs, outputs
from .msg_classes import class_from_connection, dvl_class, tf_message_class
from .params import DVL_TYPE_AUTO, NODE_PARAMETERS, NodeSettings

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
#: s: a DVL sample stamped further ahead of both the latest IMU stamp and the ROS time is
#: refused (counted, dvl_ahead_refused; DVL input WARN): it would wait for a heading for good.
DVL_MAX_AHEAD_S = 10.0
#: m: an initial pose (~initial_pose_topic) farther than this from the odom origin in x or y (a
#: UTM northing is below 1e7 m) or a z beyond INITIAL_POSE_MAX_Z_M is refused.
INITIAL_POSE_MAX_XY_M = 1e7
INITIAL_POSE_MAX_Z_M = 11000.0
#: Seconds between repeats of one log warning (stalled sensor, bad messages).
LOG_THROTTLE_S = 10.0
#: Under use_sim_time, a sensor's header stamp more than this (s) older than that sensor's
#: previous stamp means a new playback (``rosbag play`` restarted or looping): the estimator
#: is reset, so the new playback gives the same outputs as the first.  Without sim time such
#: a message is out of order (rejected and counted by the estimator).
TIME_JUMP_RESET_S = 1.0
#: s of ROS time over which an input's diagnostics rate ("receiving (5.0 Hz)") is measured.
RATE_WINDOW_S = 5.0


def gate_text(gate: float) -> str:
    """The fix gate as a warning names it: "gate 3.717 (chi-square, 2 dof, 99.9 %)".  A gate
    of g standard deviations on a 2-D position passes a consistent fix with probability
    P(chi2_2 <= g^2) = 1 - exp(-g^2 / 2), in % with the fewest decimals (1 to 6) that tell it
    from 100 % (beyond: "100 %")."""
    inside = 100.0 - math.exp(-0.5 * gate * gate) * 100.0
    for decimals in range(1, 7):
        if round(inside, decimals) < 100.0:
            return f"gate {gate:.4g} (chi-square, 2 dof, {inside:.{decimals}f} %)"
    return f"gate {gate:.4g} (chi-square, 2 dof, 100 %)"


class SensorMonitor:
    """Counts and receive times of one input topic, judged against a timeout (ROS time, s).

    The rate shown is over the last RATE_WINDOW_S s of ROS time (a sensor that slowed down
    shows its new rate).  An input is stalled when no message came for the timeout: in ROS
    time, or, while ROS time stands still (use_sim_time with a paused or finished
    ``rosbag play --clock``), in wall-clock time (time.monotonic)."""

    def __init__(self, role: str, topic: str, timeout: float) -> None:
        self.role, self.topic, self.timeout = role, topic, timeout
        self.reset()

    def reset(self) -> None:
        self.count = 0
        self.first_receive: Optional[float] = None
        self.last_receive: Optional[float] = None
        self.last_stamp: Optional[float] = None
        self.last_wall: Optional[float] = None  # time.monotonic() of the last message
        self.frame_ids: Dict[str, int] = {}  # header.frame_id -> messages (DVL and IMU)
        self._recent: Deque[float] = collections.deque()  # ROS receive times within RATE_WINDOW_S
        self._clock: Optional[tuple] = None  # (ROS time, wall time it was first seen at)

    def _see_clock(self, now: float, wall: float) -> None:
        if self._clock is None or now != self._clock[0]:
            self._clock = (now, wall)

    def received(self, now: float, stamp: float, frame_id: Optional[str] = None,
                 wall: Optional[float] = None) -> None:
        """A message stamped stamp arrived at ROS time now (wall: time.monotonic(), default now)."""
        wall = time.monotonic() if wall is None else wall
        self.count += 1
        if frame_id is not None:
            frame_id = frame_id.lstrip("/")
            self.frame_ids[frame_id] = self.frame_ids.get(frame_id, 0) + 1
        if self.first_receive is None:
            self.first_receive = now
        self.last_receive = now
        self.last_stamp = stamp
        self.last_wall = wall
        self._see_clock(now, wall)
        self._recent.append(now)
        while self._recent and self._recent[0] < now - RATE_WINDOW_S:
            self._recent.popleft()

    def recent_rate(self, now: float) -> float:
        """Messages per second over the last RATE_WINDOW_S s of ROS time before now (nan: fewer
        than two messages in that window)."""
        times = [r for r in self._recent if now - RATE_WINDOW_S <= r <= now]
        span = times[-1] - times[0] if len(times) > 1 else 0.0
        return (len(times) - 1) / span if span > 0 else float("nan")

    def assess(self, now: float, started: Optional[float],
               wall: Optional[float] = None) -> "tuple[int, str]":
        """(diagnostic level, message) at ROS time now; started: ROS time the node began waiting;
        wall: time.monotonic() (default: now)."""
        wall = time.monotonic() if wall is None else wall
        if now <= 0.0 or started is None:
            return WARN, "no ROS time yet (use_sim_time is set and nothing publishes /clock)"
        self._see_clock(now, wall)
        if self.count == 0 or self.last_receive is None:
            waited = now - started
            if waited > self.timeout:
                return ERROR, f"no message on {self.topic} in {waited:.1f} s since start"
            return OK, f"waiting for the first message on {self.topic}"
        age = now - self.last_receive
        if age > self.timeout:
            return WARN, f"stalled: last message on {self.topic} {age:.1f} s ago"
        wall_age = wall - self.last_wall
        stopped = wall - self._clock[1]  # wall-clock s that ROS time has stood at now
        if wall_age > self.timeout and stopped > self.timeout:
            return WARN, (f"stalled: no message on {self.topic} for {wall_age:.1f} s (wall clock); ROS time "
                          f"has stood at {now:.3f} s for {stopped:.1f} s (bag paused or finished?)")
        if len(self.frame_ids) > 1:  # two sensors on one topic (gridnav.io.sources): the estimate follows neither
            found = ", ".join(f"{f!r} ({n} messages)" for f, n in
                              sorted(self.frame_ids.items(), key=lambda item: -item[1]))
            return WARN, (f"{len(self.frame_ids)} sources on {self.topic}, told apart by header.frame_id: {found}; "
                          "the estimator reads one sensor per topic: publish each on its own topic")
        rate = self.recent_rate(now)
        return OK, f"receiving ({rate:.1f} Hz)" if rate == rate else "receiving"

    def __repr__(self) -> str:
        return f"SensorMonitor({self.role} {self.topic}, {self.count} messages)"


class GridnavNode:
    """Subscriptions, estimator and publishers of one node (rospy.init_node must have run)."""

    def __init__(self, settings: NodeSettings) -> None:
        self.settings = settings
        self.name = rospy.get_name()
        self._lock = threading.Lock()
        self.estimator = StreamingEstimator(settings.estimator)  # ValueError for bad parameters
        self._last_output: Optional[EstimateOutput] = None
        self._dvl_type_seen: Optional[str] = None if settings.dvl_type == DVL_TYPE_AUTO else settings.dvl_type
        self.counters = {"outputs_published": 0, "outputs_revised": 0, "zero_stamps": 0,
                         "imu_no_orientation": 0, "dvl_wrong_type": 0, "input_wrong_type": 0,
                         "bad_messages": 0, "estimator_resets": 0, "fixes_no_fix_skipped": 0,
                         "fixes_nonfinite_skipped": 0, "fixes_invalid_skipped": 0, "fixes_convert_failed": 0,
                         "fixes_default_cov": 0, "depth_nonfinite_skipped": 0, "depth_implausible_skipped": 0,
                         "initial_poses": 0, "initial_poses_rejected": 0, "dvl_ahead_refused": 0}
        self._reported: Dict[str, int] = {}
        self._log_times: Dict[str, float] = {}
        self.dvl_monitor = SensorMonitor("DVL", settings.dvl_topic, settings.sensor_timeout)
        self.imu_monitor = SensorMonitor("IMU", settings.imu_topic, settings.sensor_timeout)
        # Fixes come when they come (USBL dropouts, GPS only at the surface): counted and shown,
        # never reported stalled.  Depth is a steady sensor, judged like the DVL.
        self.fix_monitors = {t: SensorMonitor("fix", t, math.inf) for t in settings.fix_topics}
        self.depth_monitor = (SensorMonitor("depth", settings.depth_topic, settings.sensor_timeout)
                              if settings.depth_topic else None)
        self._datum = settings.datum or None
        self._gate_text = gate_text(settings.estimator.fix_rejection_threshold)
        self._last_fix: Dict[str, tuple] = {}  # topic -> (stamp, grid, ekf, fusion decisions)
        # topic -> {estimator: [accepted, rejected]} since the start (systematic rejection)
        self._fix_tally: Dict[str, Dict[str, list]] = {}
        self._last_fix_problem = ""  # why the latest skipped or unconvertible fix was refused
        self._last_published_t: Optional[float] = None
        self._started: Optional[float] = None
        # ROS time since which DVL samples have waited for heading with no output (None: none
        # waiting, or outputs still coming).  See _track_waiting.
        self._waiting_since: Optional[float] = None
        self._diag_snapshot: Optional[dict] = None
        self._sim_time = bool(rospy.get_param("/use_sim_time", False))

        q = settings.publisher_queue_size
        self.grid_pub = rospy.Publisher("~grid/odom", Odometry, queue_size=q)
        self.ekf_pub = rospy.Publisher("~ekf/odom", Odometry, queue_size=q) if settings.estimator.ekf else None
        self.fusion_pub = (rospy.Publisher("~fusion/odom", Odometry, queue_size=q)
                           if settings.estimator.fusion else None)
        self.tf_pub = None
        if settings.publish_tf:
            self._tf_class = tf_message_class()
            self.tf_pub = rospy.Publisher("/tf", self._tf_class, queue_size=q)
        self.image_pub = (rospy.Publisher("~activity", Image, queue_size=1)
                          if settings.activity_image_rate > 0 else None)
        self.diagnostics = diagnostic_updater.Updater()  # publishes /diagnostics
        self.diagnostics.setHardwareID(self.name)  # each task sets its own below
        self.diagnostics.add("DVL input", lambda stat: self._fill_sensor_status(stat, "DVL"))
        self.diagnostics.add("IMU input", lambda stat: self._fill_sensor_status(stat, "IMU"))
        self.diagnostics.add("estimator", self._fill_estimator_status)
        if self.fix_monitors:
            self.diagnostics.add("fix input", self._fill_fix_status)
        if self.depth_monitor is not None:
            self.diagnostics.add("depth input", lambda stat: self._fill_sensor_status(stat, "depth"))

        # queue_size=None: rospy never drops an incoming message (replay equality needs all).
        if settings.dvl_type == DVL_TYPE_AUTO:
            self.dvl_sub = rospy.Subscriber(settings.dvl_topic, rospy.AnyMsg, self._on_dvl_any,
                                            queue_size=None)
        else:
            self.dvl_sub = rospy.Subscriber(settings.dvl_topic, dvl_class(settings.dvl_type),
                                            self._on_dvl, callback_args=settings.dvl_type,
                                            queue_size=None)
        self.imu_sub = rospy.Subscriber(settings.imu_topic, Imu, self._on_imu, queue_size=None)
        self.fix_subs = [rospy.Subscriber(topic, rospy.AnyMsg, self._on_fix_any, callback_args=topic,
                                          queue_size=None) for topic in settings.fix_topics]
        self.depth_sub = (rospy.Subscriber(settings.depth_topic, rospy.AnyMsg, self._on_depth_any,
                                           queue_size=None) if settings.depth_topic else None)
        self.initial_pose_sub = (rospy.Subscriber(settings.initial_pose_topic, PoseWithCovarianceStamped,
                                                  self._on_initial_pose, queue_size=10)
                                 if settings.initial_pose_topic else None)

        self._stop = threading.Event()
        self._worker = threading.Thread(target=self._run_worker, name="gridnav_worker", daemon=True)
        self._worker.start()
        rospy.on_shutdown(self.shutdown)

    def __repr__(self) -> str:
        return f"GridnavNode({self.name}, {self.settings!r}, {self.estimator!r})"

    # ------------------------------------------------------------------------------ inputs
    def _count(self, key: str) -> None:
        with self._lock:
            self.counters[key] += 1

    def _now(self) -> "tuple[float, int]":
        now = rospy.get_rostime()
        return now.to_sec(), now.to_nsec()

    def _on_dvl_any(self, raw: rospy.AnyMsg) -> None:
        msg, type_name = self._decode_any(raw, self.settings.dvl_topic, "DVL", rosmsg.DVL_TYPES, "dvl_wrong_type")
        if msg is None:
            return
        self._dvl_type_seen = type_name
        self._on_dvl(msg, type_name)

    def _dvl_ahead(self, t: float, now: float) -> Optional[float]:
        """How far (s) a DVL stamp t lies ahead of the latest IMU stamp and of the ROS time now
        where that is more than DVL_MAX_AHEAD_S, else None (lock held; with neither known, None)."""
        refs = [r for r in (self.imu_monitor.last_stamp, now if now > 0 else None) if r is not None]
        if not refs or not math.isfinite(t):
            return None
        ahead = t - max(refs)
        return ahead if ahead > DVL_MAX_AHEAD_S else None

    def _arrived(self, monitor: SensorMonitor, t: float, now: float, fell_back: bool,
                 frame_id: Optional[str] = None) -> None:
        """A message of monitor's topic stamped t (with frame_id, for DVL and IMU) arrived at ROS
        time now (lock held): a new playback resets first; zero stamps are counted; the monitor
        notes it."""
        self._reset_on_new_playback(monitor, t, now)
        self.counters["zero_stamps"] += int(fell_back)
        monitor.received(now, t, frame_id)

    def _decode_any(self, raw: rospy.AnyMsg, topic: str, role: str, accepted,
                    wrong_type_counter: str = "input_wrong_type") -> "tuple":
        """(message, type name) of a message received as rospy.AnyMsg, or (None, type name) when
        its type is not one of accepted (counted in wrong_type_counter) or it cannot be decoded
        (bad_messages); both logged, throttled."""
        header = getattr(raw, "_connection_header", None) or {}
        type_name = header.get("type", "")
        if type_name not in accepted:
            self._count(wrong_type_counter)
            self._log_throttled(f"{topic}_type", rospy.logerr,
                                f"{topic} carries {type_name or 'an unknown type'}, not a {role} type "
                                f"({', '.join(accepted)}); messages ignored")
            return None, type_name
        try:
            msg = class_from_connection(header)()
            msg.deserialize(raw._buff)
        except Exception as err:  # genpy raises DeserializationError, struct.error, ValueError
            self._count("bad_messages")
            self._log_throttled(f"{topic}_decode", rospy.logerr,
                                f"cannot decode a {type_name} message on {topic}: {err}")
            return None, type_name
        return msg, type_name

    def _stamp_of(self, msg, now_ns: int) -> "tuple[float, bool]":
        """(t, fell back to receive time) of a fix or depth message (Float64 has no header)."""
        if not rosmsg.has_header(msg):
            return rosmsg.ns_to_seconds(now_ns), False
        return inputs.sample_time(msg.header.stamp, now_ns, self.settings.use_receive_time)

    def _on_fix_any(self, raw: rospy.AnyMsg, topic: str) -> None:
        msg, type_name = self._decode_any(raw, topic, "position fix", rosmsg.FIX_TYPES)
        if msg is None:
            return
        now_s, now_ns = self._now()
        t, fell_back = self._stamp_of(msg, now_ns)
        s = self.settings
        with self._lock:
            self._reset_on_new_playback(self.fix_monitors[topic], t, now_s)  # before the datum is used
            try:
                conv = inputs.convert_fix(msg, type_name, t, topic, s.frames, s.fix_std, self._datum)
            except (ValueError, AttributeError) as err:
                self.counters["bad_messages"] += 1
                self.counters["fixes_convert_failed"] += 1
                self._last_fix_problem = f"{topic}: cannot convert: {err}"
                self._log_throttled(f"{topic}_convert", rospy.logerr,
                                    f"cannot convert a {type_name} message on {topic}: {err}")
                return
            if self._datum is None and conv.datum is not None:
                self._datum = conv.datum
                rospy.loginfo("%s: NavSatFix datum (the first valid fix on %s): lat %.8f deg, lon %.8f deg, "
                              "alt %.3f m", self.name, topic, *conv.datum)
            self._arrived(self.fix_monitors[topic], t, now_s, fell_back)
            if conv.fix is None:
                key = {"no_fix": "fixes_no_fix_skipped", "invalid": "fixes_invalid_skipped"}.get(
                    conv.skipped, "fixes_nonfinite_skipped")
                self.counters[key] += 1
                if conv.skipped != "no_fix":
                    self._last_fix_problem = f"{topic}: {conv.reason}"
                    self._log_throttled(f"{topic}_invalid", rospy.logwarn,
                                        f"{self.name}: a {type_name} message on {topic} skipped: {conv.reason}")
                return
            self.counters["fixes_default_cov"] += int(conv.default_cov)
            self.estimator.add_fix(conv.fix)
            self._publish(self.estimator.poll(), now_s)

    def _on_depth_any(self, raw: rospy.AnyMsg) -> None:
        topic = self.settings.depth_topic
        msg, type_name = self._decode_any(raw, topic, "depth", rosmsg.DEPTH_TYPES)
        if msg is None:
            return
        now_s, now_ns = self._now()
        t, fell_back = self._stamp_of(msg, now_ns)
        s = self.settings
        try:
            sample = inputs.convert_depth(msg, type_name, t, s.frames, s.water_density, s.atmospheric_pressure)
        except inputs.ImplausibleDepth as err:
            with self._lock:
                self._arrived(self.depth_monitor, t, now_s, fell_back)
                self.counters["depth_implausible_skipped"] += 1
            self._log_throttled("depth_implausible", rospy.logwarn, f"{self.name}: {topic}: skipped: {err}")
            return
        except (ValueError, AttributeError) as err:
            self._count("bad_messages")
            self._log_throttled("depth_convert", rospy.logerr,
                                f"cannot convert a {type_name} message on {topic}: {err}")
            return
        with self._lock:
            self._arrived(self.depth_monitor, t, now_s, fell_back)
            if sample is None:
                self.counters["depth_nonfinite_skipped"] += 1
                return
            self.estimator.add_depth(sample)
            self._publish(self.estimator.poll(), now_s)

    def _on_initial_pose(self, msg: PoseWithCovarianceStamped) -> None:
        """Restart the estimator at the pose's position (see the module docstring)."""
        frame = msg.header.frame_id.lstrip("/")
        p = msg.pose.pose.position
        cov = list(msg.pose.covariance)
        problem = None
        if frame and frame != self.settings.odom_frame:
            problem = (f"its frame {msg.header.frame_id!r} is not the odom frame {self.settings.odom_frame!r} "
                       "(the node has no tf listener)")
        elif not all(math.isfinite(v) for v in (p.x, p.y, p.z)):
            problem = f"its position ({p.x}, {p.y}, {p.z}) is not finite"
        elif max(abs(p.x), abs(p.y)) > INITIAL_POSE_MAX_XY_M or abs(p.z) > INITIAL_POSE_MAX_Z_M:
            problem = (f"its position ({p.x:g}, {p.y:g}, {p.z:g}) m lies beyond the bounds |x|, |y| <= "
                       f"{INITIAL_POSE_MAX_XY_M:g} m, |z| <= {INITIAL_POSE_MAX_Z_M:g} m")
        elif len(cov) != 36 or not all(math.isfinite(c) and c >= 0.0 for c in (cov[0], cov[7])):
            problem = (f"its x, y variances ({cov[0] if cov else 'none'}, {cov[7] if len(cov) > 7 else 'none'}) "
                       "are not finite numbers >= 0 (0: the position is exact)")
        config = None
        if problem is None:
            try:
                config = dataclasses.replace(self.settings.estimator, initial_position=(float(p.x), float(p.y)),
                                             initial_position_std=math.sqrt(max(cov[0], cov[7])),
                                             initial_z=float(p.z))
            except ValueError as err:  # the estimator's own ranges (initial_position_std, ...)
                problem = str(err)
        if problem is not None:
            self._count("initial_poses_rejected")
            rospy.logerr("%s: initial pose on %s ignored: %s", self.name, self.settings.initial_pose_topic, problem)
            return
        with self._lock:
            self.counters["initial_poses"] += 1
            self._reset_locked(f"initial pose ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}) m, std "
                               f"{config.initial_position_std:.3f} m on {self.settings.initial_pose_topic}",
                               self._now()[0], config)

    def _on_dvl(self, msg, type_name: str) -> None:
        now_s, now_ns = self._now()
        t, fell_back = inputs.sample_time(msg.header.stamp, now_ns, self.settings.use_receive_time)
        try:
            sample = inputs.convert_dvl(msg, type_name, t, self.settings.frames,
                                        self.settings.estimator.default_dvl_std)
        except (ValueError, AttributeError) as err:
            self._count("bad_messages")
            self._log_throttled("dvl_convert", rospy.logerr,
                                f"cannot convert a {type_name} message on {self.settings.dvl_topic}: {err}")
            return
        with self._lock:
            ahead = self._dvl_ahead(t, now_s)
            if ahead is not None:
                self.counters["dvl_ahead_refused"] += 1
                self._log_throttled("dvl_ahead", rospy.logwarn,
                                    f"{self.name}: a DVL sample on {self.settings.dvl_topic} stamped {t:.3f} s, "
                                    f"{ahead:.3g} s ahead of the IMU stamps and the ROS time (more than "
                                    f"{DVL_MAX_AHEAD_S:g} s), refused: it would wait for a heading for good")
                return
            self._arrived(self.dvl_monitor, t, now_s, fell_back, msg.header.frame_id)
            self.estimator.add_dvl(sample)
            self._publish(self.estimator.poll(), now_s)

    def _on_imu(self, msg: Imu) -> None:
        now_s, now_ns = self._now()
        t, fell_back = inputs.sample_time(msg.header.stamp, now_ns, self.settings.use_receive_time)
        try:
            sample = inputs.convert_imu(msg, t, self.settings.frames)
        except ValueError as err:
            self._count("bad_messages")
            self._log_throttled("imu_convert", rospy.logerr,
                                f"cannot convert an Imu message on {self.settings.imu_topic}: {err}")
            return
        with self._lock:
            self._arrived(self.imu_monitor, t, now_s, fell_back, msg.header.frame_id)
            if sample is None:
                self.counters["imu_no_orientation"] += 1
                self._log_throttled("imu_orientation", rospy.logwarn,
                                    f"{self.settings.imu_topic}: Imu message without orientation "
                                    "(orientation_covariance[0] == -1 or not a unit quaternion) ignored")
                return
            self.estimator.add_imu(sample)
            self._publish(self.estimator.poll(), now_s)

    # ----------------------------------------------------------------------------- outputs
    def _publish(self, new: List[EstimateOutput], now: float) -> None:
        """Publish outputs (called with the lock held, so messages leave in stamp order).

        Outputs a re-run revised (stamped at or before the last one published) are counted, not
        published again: subscribers see each stamp once, in order (see the module docstring)."""
        if new and self.fix_monitors:  # fixes are decided while DVL samples are processed
            self._note_fix_decisions()
        fresh = []
        for out in new:
            if self._last_published_t is not None and out.t <= self._last_published_t:
                self.counters["outputs_revised"] += 1
            else:
                fresh.append(out)
        self._track_waiting(bool(new), now)
        s = self.settings
        for out in fresh:
            grid = outputs.grid_odometry(out, s.odom_frame, s.base_link_frame)
            self.grid_pub.publish(grid)
            ekf = fusion = None
            if self.ekf_pub is not None and out.ekf_state is not None:
                ekf = outputs.ekf_odometry(out, s.odom_frame, s.base_link_frame)
                self.ekf_pub.publish(ekf)
            if self.fusion_pub is not None and out.fusion_xy is not None:
                fusion = outputs.fusion_odometry(out, s.odom_frame, s.base_link_frame)
                self.fusion_pub.publish(fusion)
            if self.tf_pub is not None:
                source = {"grid": grid, "ekf": ekf, "fusion": fusion}[s.tf_source]
                if source is not None:
                    self.tf_pub.publish(self._tf_class(transforms=[outputs.transform(source)]))
            self._last_output = out
            self._last_published_t = out.t
            self.counters["outputs_published"] += 1

    def _note_fix_decisions(self) -> None:
        """Keep each fix topic's latest decisions; log rejections (throttled) and recoveries (lock held)."""
        records = self.estimator.poll_fixes()
        if not records["t"].size:
            return
        names = (("grid", "grid"), ("ekf", "EKF"), ("fusion", "fusion"))
        for i, topic in enumerate(records["source"]):
            decisions = {key: FixDecision(int(records[key][i])) for key, _ in names}
            self._last_fix[topic] = (float(records["t"][i]), decisions)
            tally = self._fix_tally.setdefault(topic, {key: [0, 0] for key, _ in names})
            for key, _ in names:
                if decisions[key] in (FixDecision.ACCEPTED, FixDecision.RECOVERED):
                    tally[key][0] += 1
                elif decisions[key] == FixDecision.REJECTED:
                    tally[key][1] += 1
            for key, label in names:
                if decisions[key] == FixDecision.RECOVERED:
                    rospy.logwarn("%s: %s re-aligned at the fix at %.3f s on %s: a rigid motion of its track "
                                  "explains the run of rejected fixes (re-alignment %d)",
                                  self.name, label, records["t"][i], topic,
                                  self.estimator.stats[f"{key}_recoveries"])
                elif decisions[key] == FixDecision.REJECTED:
                    self._log_throttled(f"reject_{key}", rospy.logwarn,
                                        f"{self.name}: {label} rejected a fix on {topic} (Mahalanobis "
                                        f"{records[key + '_mahalanobis'][i]:.2f} > {self._gate_text})")

    def _track_waiting(self, produced: bool, now: float) -> None:
        """Keep _waiting_since: the ROS time since which DVL samples wait for heading and no
        output came (lock held).  An output restarts the clock; samples dropped for want of
        heading do not, so a stalled IMU keeps the estimator status WARN (see
        _estimator_status)."""
        pending = self.estimator.pending_count
        if pending == 0:
            self._waiting_since = None
        elif produced or self._waiting_since is None:
            self._waiting_since = now

    def _publish_image(self) -> None:
        if self.image_pub is None or self.image_pub.get_num_connections() == 0:
            return
        with self._lock:
            modules = self.estimator.module_count
            activity = ([self.estimator.activity_grid(m).copy() for m in range(modules)] if modules > 1
                        else self.estimator.activity_grid().copy())
            t = self._last_output.t if self._last_output is not None else 0.0
        self.image_pub.publish(outputs.activity_image(activity, t, self.settings.activity_image_encoding))

    # ------------------------------------------------------------------------- diagnostics
    def _log_throttled(self, key: str, log, text: str) -> None:
        now = time.monotonic()
        if now - self._log_times.get(key, -float("inf")) >= LOG_THROTTLE_S:
            self._log_times[key] = now
            log("%s", text)

    def _reset_on_new_playback(self, monitor: SensorMonitor, t: float, now: float) -> None:
        """Under use_sim_time, reset when a sensor's stamps jump back (lock held)."""
        last = monitor.last_stamp
        if self._sim_time and last is not None and t < last - TIME_JUMP_RESET_S:
            self._reset_locked(f"{monitor.role} stamps jumped back from {last:.3f} s to {t:.3f} s "
                               "(a new playback)", now)

    def reset(self, reason: str) -> None:
        """Start over with a fresh estimator (state, buffers and counters)."""
        with self._lock:
            self._reset_locked(reason, self._now()[0])

    def _reset_locked(self, reason: str, now: float, config: Optional[EstimatorConfig] = None) -> None:
        """A fresh estimator of config (default: the parameters'); a new playback (config None)
        also forgets the NavSatFix datum taken from the first fix."""
        self.estimator = StreamingEstimator(config or self.settings.estimator)
        if config is None:
            self._datum = self.settings.datum or None
        self._last_output = None
        self._last_published_t = None
        self._last_fix.clear()
        self._reported.clear()
        for monitor in self._monitors():
            monitor.reset()
        self._started = now if now > 0 else None
        self._waiting_since = None
        self.counters["estimator_resets"] += 1
        rospy.logwarn("%s: estimator reset: %s", self.name, reason)

    def _monitors(self) -> List[SensorMonitor]:
        extra = [self.depth_monitor] if self.depth_monitor is not None else []
        return [self.dvl_monitor, self.imu_monitor, *self.fix_monitors.values(), *extra]

    def update_diagnostics(self) -> None:
        """Publish one round of /diagnostics now (DVL input, IMU input, estimator)."""
        self._diag_snapshot = self._diagnostic_snapshot()
        self.diagnostics.force_update()

    def _diagnostic_snapshot(self) -> dict:
        """Everything one diagnostics round reports, taken under the lock at one moment, so
        the three statuses agree with each other."""
        now_s, _ = self._now()
        with self._lock:
            if self._started is None and now_s > 0:
                self._started = now_s
            stats = dict(self.estimator.stats)
            pending = self.estimator.pending_count
            waited = (now_s - self._waiting_since
                      if pending and self._waiting_since is not None and now_s > 0 else 0.0)
            snap = {"stats": stats, "counters": dict(self.counters), "pending": pending,
                    "waited": waited, "last": self._last_output, "sensors": {}}
            for monitor in (self.dvl_monitor, self.imu_monitor, self.depth_monitor):
                if monitor is not None:
                    level, text = monitor.assess(now_s, self._started)
                    snap["sensors"][monitor.role] = (monitor, level, text, monitor.count, monitor.last_stamp)
            snap["fixes"] = {topic: (m.count, m.last_stamp, self._last_fix.get(topic))
                             for topic, m in self.fix_monitors.items()}
            snap["fix_tally"] = {topic: {k: tuple(v) for k, v in per.items()}
                                 for topic, per in self._fix_tally.items()}
            snap["fix_problem"] = self._last_fix_problem
            snap["estimator"] = self._estimator_status(snap)
        return snap

    def _fill_sensor_status(self, stat, role: str):
        """diagnostic_updater task "DVL input" / "IMU input" (levels: see SensorMonitor.assess)."""
        snap = self._diag_snapshot
        if snap is None:  # a round forced by someone else than update_diagnostics
            snap = self._diag_snapshot = self._diagnostic_snapshot()
        monitor, level, text, count, last_stamp = snap["sensors"][role]
        stats, counters = snap["stats"], snap["counters"]
        if role == "DVL":
            refused = counters["dvl_ahead_refused"] - self._reported.get("dvl:ahead", 0)
            self._reported["dvl:ahead"] = counters["dvl_ahead_refused"]
            if refused > 0:
                level = max(level, WARN)
                text = f"{text}; since the last report: dvl_ahead_refused +{refused}"
        if role == "depth":
            # Samples refused (impossible at conversion, non-finite, outside the depth gate)
            # since the last report make the status WARN.
            keys = {"depth_implausible_skipped": counters["depth_implausible_skipped"],
                    "depth_nonfinite_skipped": counters["depth_nonfinite_skipped"],
                    "depth_rejected": stats["depth_rejected"], "depth_gated": stats["depth_gated"],
                    "depth_recoveries": stats["depth_recoveries"]}
            new = {k: v - self._reported.get("depth:" + k, 0) for k, v in keys.items()
                   if v > self._reported.get("depth:" + k, 0)}
            self._reported.update({"depth:" + k: v for k, v in keys.items()})
            if new:
                level = max(level, WARN)
                refused = "since the last report: " + ", ".join(f"{k} +{v}" for k, v in sorted(new.items()))
                text = f"{text}; {refused}"
        if level != OK:
            self._log_throttled(f"sensor_{role}", rospy.logwarn, f"{self.name}: {role} {text}")
        stat.hardware_id = monitor.topic
        stat.summary(level, text)
        stat.add("topic", monitor.topic)
        stat.add("messages", count)
        stat.add("last_stamp_s", last_stamp if last_stamp is not None else "none")
        stat.add("timeout_s", monitor.timeout)
        if role in ("DVL", "IMU"):
            stat.add("frame_ids", ", ".join(sorted(monitor.frame_ids)) or "none yet")
        if role == "DVL":
            stat.add("type", self._dvl_type_seen or "auto (nothing received yet)")
            stat.add("invalid_samples", stats["dvl_invalid"])
            stat.add("wrong_type_messages", counters["dvl_wrong_type"])
            stat.add("ahead_refused", counters["dvl_ahead_refused"])
        elif role == "IMU":
            stat.add("no_orientation_messages", counters["imu_no_orientation"])
        else:
            stat.add("depth_received", stats["depth_received"])
            stat.add("nonfinite_skipped", counters["depth_nonfinite_skipped"])
            stat.add("implausible_skipped", counters["depth_implausible_skipped"])
            stat.add("gated", stats["depth_gated"])
            stat.add("gate_recoveries", stats["depth_recoveries"])
        return stat

    def _fill_fix_status(self, stat):
        """diagnostic_updater task "fix input": every fix topic's count and latest decisions.

        OK while fixes come or are awaited (fixes are sporadic: nothing is reported stalled);
        WARN when an estimator rejected fixes, or fix messages were skipped as invalid (an
        impossible NavSatFix, a non-finite position) or could not be converted, since the last
        report; and as long as one topic's fixes are rejected systematically
        (gridnav.fixes.systematic_rejections: the message names the topic, the counts and the
        likely cause)."""
        snap = self._diag_snapshot
        if snap is None:
            snap = self._diag_snapshot = self._diagnostic_snapshot()
        stats, counters = snap["stats"], snap["counters"]
        keys = [f"{e}_fixes_{d}" for e in ("grid", "ekf", "fusion") for d in ("accepted", "rejected")]
        rejected = {k: stats[k] - self._reported.get("fix:" + k, 0) for k in keys
                    if k.endswith("rejected") and stats[k] > self._reported.get("fix:" + k, 0)}
        self._reported.update({"fix:" + k: stats[k] for k in keys})
        skip_keys = ("fixes_invalid_skipped", "fixes_nonfinite_skipped", "fixes_convert_failed")
        rejected.update({k: counters[k] - self._reported.get("fix:" + k, 0) for k in skip_keys
                         if counters[k] > self._reported.get("fix:" + k, 0)})
        self._reported.update({"fix:" + k: counters[k] for k in skip_keys})
        if rejected:
            level = WARN
            text = "since the last report: " + ", ".join(f"{k} +{v}" for k, v in sorted(rejected.items()))
        else:
            level = OK
            text = f"{stats['fixes_received']} fixes received" if stats["fixes_received"] else "waiting for fixes"
        systematic = systematic_rejections(snap.get("fix_tally", {}))
        if systematic:
            level = WARN
            text = "; ".join(systematic) + "; " + text
            self._log_throttled("fix_systematic", rospy.logwarn, f"{self.name}: " + "; ".join(systematic))
        stat.hardware_id = ", ".join(self.settings.fix_topics)
        stat.summary(level, text)
        for topic, (count, last_stamp, last) in snap["fixes"].items():
            stat.add(f"{topic} messages", count)
            stat.add(f"{topic} last_stamp_s", last_stamp if last_stamp is not None else "none")
            if last is not None:
                stat.add(f"{topic} last_decision", ", ".join(f"{k} {v.name}" for k, v in last[1].items()))
        for key in ("fixes_received", "fixes_invalid", "fixes_late", "fixes_too_old", "reruns", *keys,
                    "grid_recoveries", "ekf_recoveries", "fusion_recoveries", "fusion_alignments"):
            stat.add(key, stats[key])
        for key in ("fixes_no_fix_skipped", "fixes_nonfinite_skipped", "fixes_invalid_skipped",
                    "fixes_convert_failed", "fixes_default_cov"):
            stat.add(key, counters[key])
        stat.add("last_problem", snap.get("fix_problem") or "none")
        datum = self._datum
        stat.add("datum", "none yet" if datum is None else f"{datum[0]:.8f}, {datum[1]:.8f}, {datum[2]:.3f}")
        return stat

    def _fill_estimator_status(self, stat):
        """diagnostic_updater task "estimator"."""
        snap = self._diag_snapshot
        if snap is None:
            snap = self._diag_snapshot = self._diagnostic_snapshot()
        level, text, values = snap["estimator"]
        if snap["waited"] > self.settings.sensor_timeout:
            self._log_throttled("outputs_stalled", rospy.logwarn, f"{self.name}: estimator {text}")
        stat.hardware_id = self.name
        stat.summary(level, text)
        for key, value in values:
            stat.add(key, value)
        return stat

    def _estimator_status(self, snap: dict) -> "tuple[int, str, list]":
        """(level, message, [(key, value)]) of the estimator (lock held).

        WARN when samples were dropped since the last report, and WARN as long as outputs are
        stalled for want of heading: DVL samples have waited more than ~sensor_timeout (ROS
        time) for a heading with no output in that time (an IMU that stopped, or sends no
        orientation), whether or not the latency bound has dropped any of them yet.
        """
        stats, counters, pending, last = snap["stats"], snap["counters"], snap["pending"], snap["last"]
        dropped_keys = ("dvl_before_heading", "dvl_no_heading", "dvl_out_of_order",
                        "imu_out_of_order", "nonfinite_rejected", "ekf_rejected", "dvl_gaps")
        new_drops = {k: stats[k] - self._reported.get(k, 0) for k in dropped_keys
                     if stats[k] > self._reported.get(k, 0)}
        self._reported.update({k: stats[k] for k in dropped_keys})
        problems = []
        if snap["waited"] > self.settings.sensor_timeout:
            problems.append(f"outputs stalled: {pending} DVL sample{'s' if pending != 1 else ''} "
                            f"waiting {snap['waited']:.1f} s for heading")
        if new_drops:
            problems.append("since the last report: "
                            + ", ".join(f"{k} +{v}" for k, v in sorted(new_drops.items())))
        if problems:
            level, text = WARN, "; ".join(problems)
        elif last is None:
            level = WARN if stats["dvl_received"] else OK
            text = "no estimate yet" + (" (DVL samples wait for heading)" if stats["dvl_received"] else "")
        else:
            level, text = OK, "estimating"
        values = [(k, v) for k, v in stats.items() if k != "gaps"]
        values += [("gaps_not_bridged", len(stats["gaps"])), ("dvl_pending", pending)]
        values += sorted(counters.items())
        values.append(("grid_modules", self.estimator.module_count))
        if last is not None:
            values += [("last_output_stamp_s", last.t), ("grid_x_m", float(last.grid_xy[0])),
                       ("grid_y_m", float(last.grid_xy[1])), ("z_m", float(last.z)),
                       ("heading_rad", float(last.heading))]
            if self.estimator.module_count > 1:
                values.append(("phase_residual", float(last.phase_residual)))
            if last.ekf_state is not None:
                values += [("ekf_x_m", float(last.ekf_state[0])), ("ekf_y_m", float(last.ekf_state[1]))]
            if last.fusion_xy is not None:
                values += [("fusion_x_m", float(last.fusion_xy[0])), ("fusion_y_m", float(last.fusion_xy[1])),
                           ("heading_offset_deg", math.degrees(last.heading_offset)),
                           ("heading_offset_std_deg", math.degrees(math.sqrt(max(last.heading_offset_var, 0.0)))),
                           ("dvl_scale", float(last.dvl_scale))]
        return level, text, values

    # ------------------------------------------------------------------------------ worker
    def _run_worker(self) -> None:
        periods = {"diag": 1.0 / self.settings.diagnostics_rate}
        if self.image_pub is not None:
            periods["image"] = 1.0 / self.settings.activity_image_rate
        due = {k: time.monotonic() for k in periods}
        while not self._stop.is_set() and not rospy.is_shutdown():
            now = time.monotonic()
            for key, period in periods.items():
                if now < due[key]:
                    continue
                due[key] = max(due[key] + period, now)  # no bursts after a stall
                try:
                    if key == "diag":
                        self.update_diagnostics()
                    else:
                        self._publish_image()
                except rospy.ROSException:  # publishing during shutdown
                    return
            self._stop.wait(max(0.0, min(due.values()) - time.monotonic()))

    def shutdown(self) -> None:
        self._stop.set()
        with self._lock:
            self.estimator.flush()
            stats = {k: v for k, v in self.estimator.stats.items() if k != "gaps"}
            counters = dict(self.counters)
        rospy.loginfo("%s: shutting down; estimator %s; node %s", self.name, stats, counters)


USAGE = """usage: gridnav_node.py [__name:=NAME] [_PARAM:=VALUE ...] [TOPIC:=REMAPPED ...]

gridnav grid-cell localization node (ROS 1). Needs a running master (roscore).
Private parameters (see ros1_node/config/gridnav.yaml for meaning, units, defaults):
  {node}
  ~frames/{{world, body, dvl_mounting, imu_mounting, dvl_frames, imu_frames}}
  ~estimator/<any gridnav.pipeline.EstimatorConfig field>
Example: gridnav_node.py _dvl_topic:=/dvl/data _publish_tf:=true _estimator/ekf:=false
"""


def main(argv: Optional[List[str]] = None) -> int:
    """Run the node; returns the exit status (2 for bad parameters)."""
    argv = list(sys.argv if argv is None else argv)
    if any(a in ("-h", "--help") for a in rospy.myargv(argv)[1:]):
        print(USAGE.format(node=", ".join("~" + n for n in NODE_PARAMETERS)))
        return 0
    rospy.init_node("gridnav", argv=argv)
    try:
        settings = NodeSettings.from_params(rospy.get_param("~", {}))
        node = GridnavNode(settings)
    except (ValueError, TypeError, RuntimeError) as err:
        rospy.logfatal("%s: bad parameter, not starting: %s (parameters stay on the parameter server after the "
                       "node exits: set the value again, or `rosparam delete %s` to start from the defaults)",
                       rospy.get_name(), err, rospy.get_name())
        rospy.signal_shutdown("bad parameter")
        return 2
    with node._lock:  # the callbacks are live: the estimator is read under the lock
        text = repr(node)
    rospy.loginfo("%s: started, %s", rospy.get_name(), text)
    rospy.spin()
    return 0
