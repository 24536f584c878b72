"""The ROS 1 node (ros1_node/): parameters, message conversion and real-ROS runs.

Unit tests (no master): the parameter template is the node's defaults and documents every
parameter; bad parameters raise ValueError naming them; a message converted by the node equals
the bag reader's conversion of the same message (NED/FRD and mountings included); the
Odometry / Image / dynamic message classes carry the numbers they should.

Integration tests (a private rosmaster on a free loopback port, private ROS_HOME): the node,
started with roslaunch, with ``rosrun`` (after ``source scripts/env.sh``) and directly, is fed a
simulated bag by ``rosbag play`` and must publish one odometry message per DVL sample that
equals the offline replay of the same bag (``run_log(read_bag(...))``) within 1e-6 m, for the
TwistWithCovarianceStamped and the A50 DVL topic, with wall time and with use_sim_time +
``rosbag play --clock``; ``rostopic echo /tf`` decodes its TF; ``save_activity_png.py`` saves
its activity image; sensor absence / stalls are reported on /diagnostics (diagnostic_updater)
while the node keeps running, and the estimator status stays WARN while outputs wait for a
heading that does not come; bad parameters make the node exit with status 2 and a message
naming the parameter.

Skipped only when rospy / rosbag cannot be imported.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from io import BytesIO
from pathlib import Path

import numpy as np
import pytest

rospy = pytest.importorskip("rospy", reason="rospy is not importable (ROS 1 not installed)")
rosbag = pytest.importorskip("rosbag", reason="rosbag is not importable (ROS 1 not installed)")
import rosgraph  # noqa: E402  (installed with rospy)
import yaml  # noqa: E402  (a rospy dependency)
from geometry_msgs.msg import Vector3  # noqa: E402
from PIL import Image as PILImage  # noqa: E402  (pillow: a matplotlib dependency)
from scipy.spatial.transform import Rotation  # noqa: E402

from gridnav.data import PositionFixes  # noqa: E402
from gridnav.io import read_bag, rosmsg, write_bag  # noqa: E402
from gridnav.io.frames import DEFAULT_DVL_STD, FrameConfig, Mounting, yaw_from_quaternion  # noqa: E402
from gridnav.pipeline import EstimateOutput, EstimatorConfig, StreamingEstimator, run_log  # noqa: E402
from gridnav.sim import load_scenario, simulate  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
ROS_NODE = REPO / "ros1_node"
sys.path.insert(0, str(ROS_NODE / "src"))

from gridnav_ros import inputs, msg_classes, outputs  # noqa: E402
from gridnav_ros.params import NODE_PARAMETERS, NodeSettings  # noqa: E402

NODE_SCRIPT = ROS_NODE / "scripts" / "gridnav_node.py"
RECORDER = ROS_NODE / "scripts" / "record_topics.py"
SAVE_PNG = ROS_NODE / "scripts" / "save_activity_png.py"
ENV_SH = REPO / "scripts" / "env.sh"
VENV = REPO / ".venv"
#: scripts/env.sh activates REPO/.venv: the tests use it when they run in that venv (the node
#: must run the gridnav the replay runs).
IN_REPO_VENV = Path(sys.prefix).resolve() == VENV.resolve()
LAUNCH = ROS_NODE / "launch" / "gridnav.launch"
TEMPLATE = ROS_NODE / "config" / "gridnav.yaml"

#: Bag stamps start here (s): non-zero (a zero stamp means "unset" to the node and the reader)
#: and far from the wall clock, so sim time is recognisable in the node's outputs.
T0 = 1_000_000.0
#: Playback speed-up; max_latency_s is raised so that thread scheduling at this rate cannot
#: delay an IMU message past the latency bound (the same value goes to the replay).
PLAY_RATE = 4
CONFIG = EstimatorConfig(max_latency_s=2.0)


# =============================================================================================
# Unit tests: no master
# =============================================================================================

def test_template_yaml_is_the_defaults_and_documents_every_parameter():
    text = TEMPLATE.read_text()
    params = yaml.safe_load(text)
    assert NodeSettings.from_params(params).as_dict() == NodeSettings().as_dict()
    names = list(NODE_PARAMETERS) + [f.name for f in dataclasses.fields(EstimatorConfig)]
    names += ["world", "body", "dvl_mounting", "imu_mounting", "dvl_frames", "imu_frames"]
    for name in names:  # present, or commented out (gamma, covariances: None is their default)
        assert re.search(rf"^\s*#?\s*{name}:", text, re.M), f"{name} is not documented in {TEMPLATE}"
    assert set(params) == set(NODE_PARAMETERS) | {"frames", "estimator"}


@pytest.mark.parametrize("params, expected", [
    ({"publis_tf": True}, "unknown parameter(s) ['~publis_tf']"),
    ({"frames": {"imu_frames": "ned"}}, "parameter ~frames/imu_frames must be WORLD/BODY"),
    ({"frames": {"dvl_frames": "ned/frd"}}, "parameter ~frames/dvl_frames must be one of flu, frd"),
    ({"frames": {"world": "xyz"}}, "world must be one of ('enu', 'ned'), got 'xyz'"),
    ({"frames": {"dvl_mounting": "0,0,abc"}}, "'abc' is not a number"),
    ({"dvl_type": "geometry_msgs/Twist"}, "~dvl_type must be one of auto, geometry_msgs/TwistWithCovarianceStamped"),
    ({"publish_tf": True, "tf_source": "ekf", "estimator": {"ekf": False}}, "~estimator/ekf is false"),
    ({"publish_tf": "yes"}, "~publish_tf must be true or false, got 'yes'"),
    ({"sensor_timeout": 0.0}, "~sensor_timeout must be > 0 s"),
    ({"activity_image_encoding": "rgb8"}, "~activity_image_encoding must be one of ('mono8', '32FC1')"),
    ({"odom_frame": "/odom"}, "~odom_frame must be a non-empty tf2 frame id without a leading '/'"),
    ({"estimator": {"nx": 30.5}}, "~estimator/nx must be an integer, got 30.5"),
    ({"estimator": {"max_gap": 1.0}}, "unknown parameter(s) ['~estimator/max_gap']"),
    ({"estimator": {"max_gap_s": -1.0}}, "max_gap_s must be a finite number > 0"),
    ({"estimator": {"fix_delay_window_s": 1e9}}, "fix_delay_window_s must be in [0, 60] (s), got 1e+09"),
    ({"estimator": {"modules": 5, "decode_range_m": 1e12}}, "decode_range_m must be at most 1000 coarsest grid"),
    ({"datum": [47.6, -122.3, 1e300]}, "~datum: datum altitude must lie in [-2e+07, 2e+07] m"),
    ({"estimator": {"process_noise_covariance": [1.0] * 5}}, "must have 6 entries"),
    ({"fix_topics": "/usbl/pose"},
     "~fix_topics must be a list of strings (YAML, e.g. _fix_topics:=\"[/usbl/pose, /gps/fix]\"), got '/usbl/pose'"),
    ({"datum": "47.6,-122.3"}, "~datum must be a list of numbers (YAML, e.g. _datum:=\"[47.6062, -122.349]\")"),
    ({"fix_topics": ["/usbl/pose", "/dvl/twist"]}, "~dvl_topic and ~fix_topics[1] name the same topic"),
    ({"depth_topic": "/imu/data"}, "~imu_topic and ~depth_topic name the same topic"),
    ({"fix_std": 0.0}, "~fix_std must be a finite number of metres > 0, got 0.0"),
    ({"datum": [47.6]}, "~datum: datum must be 2 or 3 finite numbers LAT,LON[,ALT]"),
    ({"datum": [147.6, -122.3]}, "~datum: datum latitude must lie in [-90, 90] deg"),
    ({"water_density": 1.025}, "~water_density must be in kg/m^3 between 500 and 2000"),
    ({"atmospheric_pressure": 1013.25}, "~atmospheric_pressure is in Pa: 1013.25 looks like hPa"),
    ({"publish_tf": True, "tf_source": "fusion", "estimator": {"fusion": False}}, "~estimator/fusion is false"),
])
def test_bad_parameters_raise_a_value_error_naming_them(params, expected):
    with pytest.raises(ValueError) as err:
        NodeSettings.from_params(params)
    assert expected in str(err.value)


def test_covariance_parameters_accept_diagonal_flat_and_nested_forms():
    diag = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    flat = list(np.diag(diag).ravel())
    forms = [diag, flat, np.diag(diag).tolist()]
    filters = []
    for form in forms:
        s = NodeSettings.from_params({"estimator": {"process_noise_covariance": form,
                                                    "initial_estimate_covariance": form}})
        filters.append(s.estimator.make_ekf())
    for ekf in filters:
        ekf.reset(0.0, [0, 0, 0, 1.0, 0, 0])
        ekf.predict(2.0)
    P = [np.array(ekf.covariance) for ekf in filters]
    assert P[0][0, 0] > 0.1 + 2 * 0.1  # P0 + Q dt, plus the velocity's contribution
    np.testing.assert_array_equal(P[0], P[1])
    np.testing.assert_array_equal(P[0], P[2])


def test_mounting_parameters_accept_strings_and_lists():
    as_list = NodeSettings.from_params({"frames": {"dvl_mounting": [0, 0, math.pi], "body": "frd"}})
    as_text = NodeSettings.from_params({"frames": {"dvl_mounting": "0,0,180deg", "body": "frd"}})
    np.testing.assert_allclose(as_list.frames.dvl_mounting.matrix, np.diag([-1.0, -1.0, 1.0]), atol=1e-15)
    np.testing.assert_array_equal(as_text.frames.dvl_mounting.matrix, np.diag([-1.0, -1.0, 1.0]))
    # An aft-facing FRD DVL: its forward is the vehicle's backward, its right the vehicle's left.
    np.testing.assert_array_equal(as_text.frames.dvl_matrix @ [1.0, 2.0, 0.0], [-1.0, 2.0, 0.0])
    with pytest.raises(ValueError, match="frames/imu_mounting as a list"):
        NodeSettings.from_params({"frames": {"imu_mounting": [0.0, 1.0]}})


def test_per_sensor_frame_parameters_reach_the_conversion_chain():
    s = NodeSettings.from_params({"frames": {"dvl_frames": "frd", "imu_frames": "ned/frd"}})
    assert s.frames.dvl_frames == "frd" and s.frames.imu_frames == ("ned", "frd")
    np.testing.assert_array_equal(s.frames.dvl_matrix, np.diag([1.0, -1.0, -1.0]))
    assert yaw_from_quaternion([0, 0, 0, 1]) == 0.0
    from gridnav.io.frames import imu_orientation_to_yaw
    assert imu_orientation_to_yaw([0, 0, 0, 1], s.frames) == pytest.approx(math.pi / 2)  # NED north
    assert s.as_dict()["frames"]["imu_frames"] == "ned/frd"


class _Stat:
    """The parts of diagnostic_updater.DiagnosticStatusWrapper the node's tasks use."""

    def __init__(self):
        self.level, self.message, self.values = None, None, {}

    def summary(self, level, message):
        self.level, self.message = level, message

    def add(self, key, value):
        self.values[key] = value


def test_fix_diagnostics_warn_on_systematic_rejection(monkeypatch):
    from types import SimpleNamespace
    from gridnav_ros import node as node_module
    from collections import defaultdict
    stats, counters = defaultdict(int), defaultdict(int)  # every counter the task reads, at 0
    logged = []
    fake = SimpleNamespace(name="gridnav", _reported={}, settings=NodeSettings(fix_topics=("/gps/fix",)), _datum=None,
                           _log_throttled=lambda key, log, text: logged.append(text))

    def status(tally):
        fake._diag_snapshot = {"stats": stats, "counters": counters, "fixes": {}, "fix_tally": tally}
        return node_module.GridnavNode._fill_fix_status(fake, _Stat())

    ok = status({"/gps/fix": {"grid": (20, 0), "ekf": (20, 0), "fusion": (20, 0)}})
    assert ok.level == node_module.OK and "systematically" not in ok.message
    bad = status({"/gps/fix": {"grid": (0, 20), "ekf": (1, 19), "fusion": (0, 20)}})
    assert bad.level == node_module.WARN
    assert "fixes from /gps/fix rejected systematically (grid 20 of 20" in bad.message
    assert "likely cause" in bad.message and logged


def test_fix_rejection_warning_names_the_gate_value():
    from types import SimpleNamespace
    from gridnav import FixDecision
    from gridnav_ros import node as node_module
    assert node_module.gate_text(3.717) == "gate 3.717 (chi-square, 2 dof, 99.9 %)"
    assert node_module.gate_text(2.0) == "gate 2 (chi-square, 2 dof, 86.5 %)"
    assert node_module.gate_text(5.0) == "gate 5 (chi-square, 2 dof, 99.9996 %)"
    assert node_module.gate_text(1e6) == "gate 1e+06 (chi-square, 2 dof, 100 %)"
    logged = []
    settings = NodeSettings.from_params({"fix_topics": ["/usbl/pose"],
                                         "estimator": {"fix_rejection_threshold": 3.0}})
    node = node_module.GridnavNode.__new__(node_module.GridnavNode)
    node.name, node._last_fix, node._fix_tally = "gridnav", {}, {}
    node.settings = settings
    node._gate_text = node_module.gate_text(settings.estimator.fix_rejection_threshold)
    node._log_throttled = lambda key, log, text: logged.append(text)
    rejected, accepted = int(FixDecision.REJECTED), int(FixDecision.ACCEPTED)
    node.estimator = SimpleNamespace(stats={}, poll_fixes=lambda: {
        "t": np.array([12.5]), "source": ["/usbl/pose"],
        "grid": np.array([rejected]), "ekf": np.array([accepted]), "fusion": np.array([accepted]),
        "grid_mahalanobis": np.array([5.234]), "ekf_mahalanobis": np.array([1.0]),
        "fusion_mahalanobis": np.array([1.0])})
    node._note_fix_decisions()
    assert logged == ["gridnav: grid rejected a fix on /usbl/pose (Mahalanobis 5.23 > gate 3 "
                      "(chi-square, 2 dof, 98.9 %))"]


@pytest.fixture(scope="module")
def sim_log():
    return simulate(load_scenario("circle", {"duration_s": 20}), seed=1).shifted(T0)


def _same(actual, desired):
    """Equal to the last bits: the reader rotates all samples in one matrix product, the node one
    row at a time, and BLAS may round a row's 3-term dot product differently (1 ulp)."""
    np.testing.assert_allclose(np.asarray(actual, float), np.asarray(desired, float), rtol=1e-15, atol=1e-18)


def test_node_conversion_equals_the_bag_reader(sim_log, tmp_path):
    """Every message converted by the node's functions equals read_bag's sample (to 1e-15)."""
    frames = FrameConfig(world="ned", body="frd", dvl_mounting="0,0,180deg", imu_mounting="0.1,-0.05,0.3")
    path = write_bag(sim_log, tmp_path / "ned.bag", frames=frames)
    bag = rosbag.Bag(str(path))
    try:
        msgs = {topic: [] for topic in ("/dvl/twist", "/dvl/data", "/imu/data")}
        for topic, msg, _ in bag.read_messages(topics=list(msgs)):
            msgs[topic].append(msg)
    finally:
        bag.close()
    for topic in ("/dvl/twist", "/dvl/data"):
        log = read_bag(path, dvl_topic=topic, imu_topic="/imu/data", frames=frames)
        samples = []
        for msg in msgs[topic]:
            t, fell_back = inputs.sample_time(msg.header.stamp, 0, False)
            samples.append(inputs.convert_dvl(msg, msg._type, t, frames, DEFAULT_DVL_STD))
            assert not fell_back
        assert len(samples) == len(log.dvl) == len(sim_log.dvl)
        np.testing.assert_array_equal([s.t for s in samples], log.dvl.t)
        _same([s.v_body for s in samples], log.dvl.v_body)
        np.testing.assert_array_equal([s.valid for s in samples], log.dvl.valid)
        _same([s.cov for s in samples], log.dvl.cov)
        assert 0 < [s.valid for s in samples].count(False) == np.count_nonzero(~sim_log.dvl.valid)
    imu = [inputs.convert_imu(m, inputs.sample_time(m.header.stamp, 0, False)[0], frames)
           for m in msgs["/imu/data"]]
    assert all(s is not None for s in imu) and len(imu) == len(log.imu)
    for name in ("t", "yaw", "yaw_rate", "yaw_var", "yaw_rate_var"):
        _same([getattr(s, name) for s in imu], getattr(log.imu, name))
    # The chain really converted: the raw NED quaternions' yaw is not the ENU yaw, and the
    # round trip through the NED/FRD bag gives back the simulated ENU heading.
    raw_yaw = np.array([yaw_from_quaternion([m.orientation.x, m.orientation.y, m.orientation.z,
                                             m.orientation.w]) for m in msgs["/imu/data"]])
    assert np.median(np.abs(np.remainder(raw_yaw - log.imu.yaw + np.pi, 2 * np.pi) - np.pi)) > 0.1
    np.testing.assert_allclose(log.imu.yaw, sim_log.imu.yaw, atol=1e-9)


def _rolling_survey(duration_s: float):
    """The start of the USBL survey (GPS at the surface, then USBL 0.3-2 s late, 10 Hz pressure)
    from T0, with a rolling and pitching vehicle so that the attitude matters."""
    log = simulate(load_scenario("survey_usbl", {"duration_s": duration_s}), seed=1).shifted(T0)
    log.imu.roll = 0.2 * np.sin(0.5 * (log.imu.t - T0))
    log.imu.pitch = -0.15 * np.cos(0.3 * (log.imu.t - T0))
    return log


@pytest.fixture(scope="module")
def survey_log():
    """2.5 min of the survey (see _rolling_survey)."""
    return _rolling_survey(150)


def _messages(path: Path, topics) -> dict:
    bag = rosbag.Bag(str(path))
    try:
        msgs = {topic: [] for topic in topics}
        for topic, msg, _ in bag.read_messages(topics=list(msgs)):
            msgs[topic].append(msg)
    finally:
        bag.close()
    return msgs


def test_node_converts_fixes_depth_and_attitude_as_the_bag_reader(survey_log, tmp_path):
    """Fix (PoseWithCovarianceStamped in NED, NavSatFix about the first fix), pressure and IMU
    roll/pitch messages converted by the node's functions equal read_bag's samples."""
    frames = FrameConfig(world="ned", body="frd")
    path = write_bag(survey_log, tmp_path / "survey.bag", frames=frames)
    fix_topics = ["/usbl/pose", "/gps/fix"]
    msgs = _messages(path, fix_topics + ["/pressure", "/imu/data"])
    log = read_bag(path, frames=frames, fix_topics=fix_topics, depth_topic="/pressure")
    datum, converted = None, []
    for topic in fix_topics:  # the GPS fixes come first in time: the datum is the first of them
        for msg in msgs[topic]:
            t = inputs.sample_time(msg.header.stamp, 0, False)[0]
            conv = inputs.convert_fix(msg, msg._type, t, topic, frames, 2.0, datum)
            datum = conv.datum
            assert conv.skipped == "" and conv.fix is not None
            converted.append(conv.fix)
    assert datum == pytest.approx(tuple(log.report["datum"][k] for k in ("lat_deg", "lon_deg", "alt_m")))
    order = np.argsort([f.t for f in converted], kind="stable")
    converted = [converted[i] for i in order]
    assert len(converted) == len(log.fixes) and {f.source for f in converted} == set(fix_topics)
    np.testing.assert_array_equal([f.t for f in converted], log.fixes.t)
    assert [f.source for f in converted] == list(log.fixes.source)
    _same([f.position for f in converted], log.fixes.xyz)
    _same([f.cov for f in converted], log.fixes.cov)
    depth = [inputs.convert_depth(m, m._type, inputs.sample_time(m.header.stamp, 0, False)[0], frames,
                                  1025.0, 101325.0) for m in msgs["/pressure"]]
    assert len(depth) == len(log.depth) > 1000
    _same([d.t for d in depth], log.depth.t)
    _same([d.depth for d in depth], log.depth.depth)
    _same([d.var for d in depth], log.depth.var)
    imu = [inputs.convert_imu(m, inputs.sample_time(m.header.stamp, 0, False)[0], frames) for m in msgs["/imu/data"]]
    for name in ("roll", "pitch", "yaw"):
        _same([getattr(s, name) for s in imu], getattr(log.imu, name))
    np.testing.assert_allclose([s.roll for s in imu], survey_log.imu.roll, atol=1e-9)
    # A pressure in hPa is refused with the reader's explanation; a NaN depth is skipped.
    msg = msgs["/pressure"][0]
    msg.fluid_pressure = 1013.0
    with pytest.raises(ValueError, match="publishes another unit"):
        inputs.convert_depth(msg, msg._type, T0, frames, 1025.0, 101325.0)
    msg.fluid_pressure = float("nan")
    assert inputs.convert_depth(msg, msg._type, T0, frames, 1025.0, 101325.0) is None
    gps = msgs["/gps/fix"][0]
    gps.status.status = -1  # NO_FIX
    assert inputs.convert_fix(gps, gps._type, T0, "/gps/fix", frames, 2.0, None).skipped == "no_fix"


def test_zero_stamp_falls_back_to_receive_time_and_receive_time_mode():
    stamp = rospy.Time(0, 0)
    assert inputs.sample_time(stamp, 5_000_000_123, False) == (5.000000123, True)
    stamp = rospy.Time(7, 250_000_000)
    assert inputs.sample_time(stamp, 9_000_000_000, False) == (7.25, False)
    assert inputs.sample_time(stamp, 9_000_000_000, True) == (9.0, False)


def test_two_frame_ids_on_one_sensor_topic_are_a_warn_naming_both():
    from gridnav_ros.node import OK, WARN, SensorMonitor
    monitor = SensorMonitor("IMU", "/imu/data", timeout=5.0)
    for k in range(10):
        monitor.received(100.0 + 0.01 * k, 50.0 + 0.01 * k, "imu_link")
    assert monitor.assess(100.1, 99.0)[0] == OK
    monitor.received(100.1, 50.1, "/imu2_link")
    level, text = monitor.assess(100.1, 99.0)
    assert level == WARN
    assert "2 sources on /imu/data" in text and "'imu_link' (10 messages), 'imu2_link' (1 messages)" in text
    monitor.reset()
    monitor.received(101.0, 51.0, "imu2_link")
    assert monitor.assess(101.0, 99.0)[0] == OK


def test_sensor_rate_is_over_a_recent_window():
    from gridnav_ros.node import OK, RATE_WINDOW_S, SensorMonitor
    monitor = SensorMonitor("DVL", "/dvl/twist", timeout=2.0)
    for k in range(100):  # 10 s at 10 Hz, then 10 s at 1 Hz
        monitor.received(100.0 + 0.1 * k, 50.0 + 0.1 * k, "dvl_link", wall=1000.0 + 0.1 * k)
    for k in range(1, 11):
        monitor.received(109.9 + k, 59.9 + k, "dvl_link", wall=1009.9 + k)
    assert RATE_WINDOW_S < 10.0
    assert monitor.assess(119.95, 99.0, wall=1019.95) == (OK, "receiving (1.0 Hz)")


def test_sensor_stopped_under_a_stopped_clock_is_stalled():
    """A finished `rosbag play --clock`: ROS time stands still at the last message, the wall
    clock goes on; "receiving (5.0 Hz)" must not stay."""
    from gridnav_ros.node import OK, WARN, SensorMonitor
    monitor = SensorMonitor("DVL", "/dvl/twist", timeout=1.0)
    for k in range(50):  # 10 s at 5 Hz
        monitor.received(100.0 + 0.2 * k, 50.0 + 0.2 * k, "dvl_link", wall=1000.0 + 0.2 * k)
    end, wall_end = 100.0 + 0.2 * 49, 1000.0 + 0.2 * 49
    assert monitor.assess(end, 99.0, wall=wall_end + 0.1) == (OK, "receiving (5.0 Hz)")
    assert monitor.assess(end, 99.0, wall=wall_end + 0.9)[0] == OK  # within the timeout
    level, text = monitor.assess(end, 99.0, wall=wall_end + 3.0)
    assert level == WARN and text.startswith("stalled: no message on /dvl/twist for 3.0 s (wall clock)")
    assert "bag paused or finished" in text
    # A slow playback (ROS time advancing, 0.1x): wall gaps beyond the timeout are not a stall.
    slow = SensorMonitor("DVL", "/dvl/twist", timeout=1.0)
    for k in range(10):
        slow.received(100.0 + 0.2 * k, 50.0 + 0.2 * k, wall=1000.0 + 2.0 * k)
        slow.assess(100.0 + 0.2 * k + 0.1, 99.0, wall=1000.0 + 2.0 * k + 1.0)
    assert slow.assess(100.0 + 0.2 * 9 + 0.15, 99.0, wall=1000.0 + 2.0 * 9 + 1.5)[0] == OK
    # ROS time going on without messages: stalled by ROS time, as before.
    level, text = monitor.assess(end + 1.5, 99.0, wall=wall_end + 1.5)
    assert level == WARN and text == "stalled: last message on /dvl/twist 1.5 s ago"


def _output(valid=True, dvl_cov=None, **extra):
    return EstimateOutput(
        t=T0 + 1.5, valid=valid, heading=math.pi / 2, v_body=np.array([0.3, -0.1, 0.02]),
        heading_var=3e-4, dvl_cov=dvl_cov, z=-3.5, z_var=0.0025, **extra,
        grid_xy=np.array([1.25, -2.5]), dr_xy=np.array([1.0, -2.0]),
        grid_cov=np.array([[0.04, 0.01], [0.01, 0.09]]),
        ekf_state=np.array([1.5, -2.25, 0.5, 0.31, -0.09, 0.02]),
        ekf_cov=np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) + 0.1 * (np.ones((6, 6)) - np.eye(6)))


def test_grid_odometry_carries_the_estimate_and_its_covariance():
    dvl_cov = np.diag([0.0004, 0.0009, 0.0016])
    msg = outputs.grid_odometry(_output(dvl_cov=dvl_cov), "odom", "base_link")
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    assert msg.header.stamp.to_nsec() == rosmsg.seconds_to_ns(T0 + 1.5)
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    assert (p.x, p.y, p.z) == (1.25, -2.5, -3.5)  # z from the vertical channel (depth 3.5 m)
    assert math.isclose(2 * math.atan2(q.z, q.w), math.pi / 2, abs_tol=1e-12) and q.x == q.y == 0
    P = np.array(msg.pose.covariance).reshape(6, 6)
    np.testing.assert_array_equal(P[:2, :2], [[0.04, 0.01], [0.01, 0.09]])
    assert P[5, 5] == 3e-4 and P[2, 2] == 0.0025 and P[3, 3] == P[4, 4] == outputs.UNKNOWN_VARIANCE
    assert np.count_nonzero(P - np.diag(np.diag(P))) == 2  # only the x-y cross terms
    assert (msg.twist.twist.linear.x, msg.twist.twist.linear.y) == (0.3, -0.1)
    Tw = np.array(msg.twist.covariance).reshape(6, 6)
    np.testing.assert_array_equal(Tw[:3, :3], dvl_cov)
    np.testing.assert_array_equal(np.diag(Tw)[3:], [outputs.UNKNOWN_VARIANCE] * 3)
    # An invalid sample: position held, twist unknown (zero with the unknown variance).
    bad = outputs.grid_odometry(_output(valid=False, dvl_cov=dvl_cov), "odom", "base_link")
    assert bad.twist.twist.linear.x == 0.0 and bad.twist.covariance[0] == outputs.UNKNOWN_VARIANCE
    assert bad.pose.pose.position.x == 1.25


def test_ekf_odometry_maps_state_and_covariance():
    out = _output()
    msg = outputs.ekf_odometry(out, "odom", "base_link")
    assert (msg.pose.pose.position.x, msg.pose.pose.position.y) == (1.5, -2.25)
    q = msg.pose.pose.orientation
    assert math.isclose(2 * math.atan2(q.z, q.w), 0.5, abs_tol=1e-12)
    assert (msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.angular.z) == (0.31, -0.09, 0.02)
    P = np.array(msg.pose.covariance).reshape(6, 6)
    T = np.array(msg.twist.covariance).reshape(6, 6)
    idx = [0, 1, 5]
    np.testing.assert_array_equal(P[np.ix_(idx, idx)], out.ekf_cov[:3, :3])
    np.testing.assert_array_equal(T[np.ix_(idx, idx)], out.ekf_cov[3:, 3:])
    assert T[2, 2] == outputs.UNKNOWN_VARIANCE and P[0, 2] == 0.0
    assert msg.pose.pose.position.z == -3.5 and P[2, 2] == 0.0025  # the shared vertical channel
    tf = outputs.transform(msg)
    assert (tf.header.frame_id, tf.child_frame_id) == ("odom", "base_link")
    assert (tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z) == (1.5, -2.25, -3.5)


def test_fusion_odometry_carries_the_fusion_and_its_heading():
    """~fusion/odom: the fusion's position and covariance, heading = IMU yaw + heading offset
    (wrapped), its variance the sum; z and the twist as the grid estimate's."""
    out = _output(dvl_cov=np.diag([0.0004, 0.0009, 0.0016]), fusion_xy=np.array([2.0, -1.0]),
                  fusion_cov=np.array([[0.5, 0.1], [0.1, 0.7]]), heading_offset=math.pi / 2 + 0.25,
                  heading_offset_var=0.01)
    msg = outputs.fusion_odometry(out, "odom", "base_link")
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    assert (p.x, p.y, p.z) == (2.0, -1.0, -3.5)
    assert math.isclose(2 * math.atan2(q.z, q.w), -math.pi + 0.25, abs_tol=1e-12)  # pi + 0.25 wrapped
    P = np.array(msg.pose.covariance).reshape(6, 6)
    np.testing.assert_array_equal(P[:2, :2], [[0.5, 0.1], [0.1, 0.7]])
    assert math.isclose(P[5, 5], 3e-4 + 0.01) and P[2, 2] == 0.0025
    grid = outputs.grid_odometry(out, "odom", "base_link")
    assert msg.twist == grid.twist and msg.header == grid.header


def test_activity_image_encodings():
    est = StreamingEstimator(EstimatorConfig(nx=20, ny=16, ekf=False))
    a = est.activity_grid()
    mono = outputs.activity_image(a, T0, "mono8")
    assert (mono.height, mono.width, mono.step, mono.encoding) == (16, 20, 20, "mono8")
    pixels = np.frombuffer(mono.data, dtype=np.uint8).reshape(16, 20)
    assert pixels.max() == 255
    np.testing.assert_array_equal(pixels, np.rint(a / a.max() * 255.0))
    assert pixels.min() < 50  # a bump, not a flat sheet
    raw = outputs.activity_image(a, T0, "32FC1")
    assert (raw.step, raw.is_bigendian) == (80, 0)
    np.testing.assert_allclose(np.frombuffer(raw.data, dtype="<f4").reshape(16, 20), a, rtol=1e-6)
    assert math.isclose(float(np.frombuffer(raw.data, dtype="<f4").sum()), 1.0, rel_tol=1e-5)


def test_activity_image_of_several_modules_puts_them_side_by_side():
    est = StreamingEstimator(EstimatorConfig(nx=20, ny=16, ekf=False, fusion=False, modules=3))
    sheets = [est.activity_grid(m) for m in range(est.module_count)]
    assert len(sheets) == 3 and not np.allclose(sheets[0], sheets[1])
    mono = outputs.activity_image(sheets, T0, "mono8")
    # A one-pixel separator column between modules: width 3 * 20 + 2.
    assert (mono.height, mono.width, mono.step) == (16, 62, 62)
    pixels = np.frombuffer(mono.data, dtype=np.uint8).reshape(16, 62)
    for m, a in enumerate(sheets):  # each module scaled to its own peak
        np.testing.assert_array_equal(pixels[:, 21 * m:21 * m + 20], np.rint(a / a.max() * 255.0))
    assert (pixels[:, [20, 41]] == 255).all()
    raw = outputs.activity_image(sheets, T0, "32FC1")
    assert (raw.width, raw.step) == (62, 248)
    values = np.frombuffer(raw.data, dtype="<f4").reshape(16, 62)
    for m, a in enumerate(sheets):
        np.testing.assert_allclose(values[:, 21 * m:21 * m + 20], a, rtol=1e-6)
    assert (values[:, [20, 41]] == outputs.SEPARATOR_32FC1).all() and outputs.SEPARATOR_32FC1 < 0
    # save_activity_png.py draws the 32FC1 separators white, as mono8 has them.
    import importlib.util
    spec = importlib.util.spec_from_file_location("save_activity_png", SAVE_PNG)
    saver = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(saver)
    saved = saver.sheet_pixels(raw)
    assert saved.shape == (16, 62) and (saved[:, [20, 41]] == 255).all()
    assert saved[:, :20].max() > 200 and saved[:, :20].min() < 50  # one peak over all modules


def test_dynamic_message_classes_match_the_real_definitions():
    a50 = msg_classes.a50_dvl_class()
    assert (a50._type, a50._md5sum) == (rosmsg.A50_DVL_TYPE, rosmsg.A50_DVL_MD5)
    tf = msg_classes.tf_message_class()
    assert (tf._type, tf._md5sum) == ("tf2_msgs/TFMessage", msg_classes.TF_MESSAGE_MD5)
    # A message read through AnyMsg: class from the connection header, fork definitions too.
    msg = a50(velocity=Vector3(0.5, -0.25, 0.0), fom=0.01, velocity_valid=True)
    buf = BytesIO()
    msg.serialize(buf)
    header = {"type": a50._type, "md5sum": a50._md5sum, "message_definition": a50._full_text}
    back = msg_classes.class_from_connection(header)()
    back.deserialize(buf.getvalue())
    assert (back.velocity.x, back.velocity.y, back.fom, back.velocity_valid) == (0.5, -0.25, 0.01, True)
    fork_text = a50._full_text.replace("string form", "string form\nfloat64 temperature", 1)
    fork = msg_classes.class_from_connection({"type": a50._type, "md5sum": "0" * 32,
                                              "message_definition": fork_text})
    assert "temperature" in fork.__slots__ and fork._md5sum != a50._md5sum


def _launch_config(argv, monkeypatch):
    """gridnav.launch as roslaunch reads it with these arguments (roslaunch.config.ROSLaunchConfig)."""
    import roslaunch.config
    import roslaunch.xmlloader
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(ROS_NODE))
    config = roslaunch.config.ROSLaunchConfig()
    roslaunch.xmlloader.XmlLoader().load(str(LAUNCH), config, argv=["roslaunch"] + argv, verbose=False)
    return config


def _launch_node(argv, monkeypatch):
    """The node entry of gridnav.launch as roslaunch reads it with these arguments."""
    (node,) = _launch_config(argv, monkeypatch).nodes
    return node


def _launch_settings(argv, monkeypatch) -> NodeSettings:
    """The node's settings from the private parameters gridnav.launch sets with these arguments."""
    params: dict = {}
    for name, param in _launch_config(argv, monkeypatch).params.items():
        if name.startswith("/gridnav/"):
            *sections, key = name[len("/gridnav/"):].split("/")
            target = params
            for section in sections:
                target = target.setdefault(section, {})
            target[key] = param.value
    return NodeSettings.from_params(params)


def test_launch_file_arguments_for_fixes_depth_and_datum(monkeypatch):
    default = _launch_settings([], monkeypatch)
    assert (default.fix_topics, default.depth_topic, default.datum) == ((), "", ())
    both = _launch_settings(["fix_topics:=/usbl/pose,/gps/fix", "depth_topic:=/bar30/pressure",
                             "datum:=47.6062,-122.349"], monkeypatch)
    assert both.fix_topics == ("/usbl/pose", "/gps/fix")
    assert both.depth_topic == "/bar30/pressure"
    assert both.datum == (47.6062, -122.349, 0.0)  # altitude 0 when not given
    one = _launch_settings(["fix_topics:=/gps/fix", "datum:=[47.6062, -122.349, 12.5]"], monkeypatch)
    assert one.fix_topics == ("/gps/fix",) and one.datum == (47.6062, -122.349, 12.5)
    listed = _launch_settings(["fix_topics:=[/usbl/pose, /gps/fix]"], monkeypatch)
    assert listed.fix_topics == ("/usbl/pose", "/gps/fix")


def test_launch_file_respawn_option(monkeypatch):
    default = _launch_node([], monkeypatch)
    assert (default.package, default.type, default.name) == ("gridnav_ros", "gridnav_node.py", "gridnav")
    assert (default.required, default.respawn) == (True, False)
    respawning = _launch_node(["respawn:=true", "respawn_delay:=5"], monkeypatch)
    # roslaunch refuses required + respawn, so respawn drops required.
    assert (respawning.required, respawning.respawn, respawning.respawn_delay) == (False, True, 5.0)
    assert _launch_node(["respawn:=false"], monkeypatch).required is True


def _readme_mounting_example():
    """(tf arguments x y z yaw pitch roll, our mounting string) of ros1_node/README.md's example."""
    text = (ROS_NODE / "README.md").read_text()
    tf = re.findall(r"static_transform_publisher((?:\s+\S+){6})\s+base_link\s+dvl_link\s*$", text, re.M)
    ours = re.findall(r'^\s*dvl_mounting:\s*"([^"]+)"', text, re.M)
    assert len(tf) == 1 and len(ours) == 1, (tf, ours)
    return [float(v) for v in tf[0].split()], ours[0]


def test_readme_mounting_example_is_tfs_yaw_pitch_roll():
    """The README's static_transform_publisher line and our mounting string are one rotation."""
    (x, y, z, yaw, pitch, roll), text = _readme_mounting_example()
    # tf (static_transform_publisher, tf::Quaternion::setEulerZYX / setRPY): intrinsic z-y'-x''
    # rotations by yaw, pitch, roll, computed here by scipy on its own.
    tf_rotation = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
    mounting = Mounting.parse(text)
    np.testing.assert_allclose(mounting.matrix, tf_rotation, rtol=0, atol=1e-15)
    assert all(abs(a) > 0.01 for a in (yaw, pitch, roll))  # every angle matters, so the order does
    wrong_order = Mounting.parse(",".join(str(a) for a in (yaw, pitch, roll))).matrix
    assert np.max(np.abs(wrong_order - tf_rotation)) > 0.1
    # As the DVL sees it: the frame's x axis (tf child) in base_link is the matrix's first column.
    np.testing.assert_allclose(mounting.matrix @ [1.0, 0.0, 0.0], tf_rotation[:, 0], atol=1e-15)
    # The same rotation from the node's parameter parser.
    settings = NodeSettings.from_params({"frames": {"dvl_mounting": text}})
    np.testing.assert_array_equal(settings.frames.dvl_mounting.matrix, mounting.matrix)


def _bash(script: str, env: dict, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", script], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.skipif(not IN_REPO_VENV, reason="scripts/env.sh activates .venv; the tests run elsewhere")
def test_env_sh_activates_the_venv_and_finds_the_package(tmp_path):
    base = {"PATH": "/usr/local/bin:/usr/bin:/bin", "HOME": str(tmp_path), "ROS_PACKAGE_PATH": "/opt/elsewhere",
            "ROS_MASTER_URI": f"http://127.0.0.1:{_free_port()}"}  # nothing listens there
    done = _bash(f"""set -e
        env | sort > {tmp_path}/before
        source scripts/env.sh
        source scripts/env.sh   # twice: changes nothing more
        env | sort > {tmp_path}/after
        command -v python3
        python3 -c "import gridnav, rospy"
        rospack find gridnav_ros
        rosrun gridnav_ros gridnav_node.py --help
        rosrun gridnav_ros save_activity_png.py --help""", base)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == str(VENV / "bin" / "python3")
    assert lines[1] == str(ROS_NODE)
    assert "~dvl_topic" in done.stdout and "--count" in done.stdout
    def read(name):
        return dict(line.split("=", 1) for line in (tmp_path / name).read_text().splitlines() if "=" in line)
    before, after = read("before"), read("after")
    changed = {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)} - {"_", "SHLVL", "OLDPWD"}
    # The venv's activate sets PATH, VIRTUAL_ENV(_PROMPT) and the prompt; we add ROS_PACKAGE_PATH.
    assert changed <= {"PATH", "VIRTUAL_ENV", "VIRTUAL_ENV_PROMPT", "PS1", "ROS_PACKAGE_PATH"}, changed
    assert after["ROS_PACKAGE_PATH"] == f"{ROS_NODE}:/opt/elsewhere"
    assert after["PATH"] == f"{VENV / 'bin'}:{base['PATH']}"
    # Run instead of sourced: it says so and fails.
    ran = subprocess.run(["bash", str(ENV_SH)], env=base, capture_output=True, text=True, timeout=30)
    assert ran.returncode == 1 and "source it" in ran.stderr


# =============================================================================================
# Integration: a private ROS graph
# =============================================================================================

def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc: subprocess.Popen) -> None:
    """SIGINT to the process group, then SIGKILL after 8 s."""
    if proc.poll() is not None:
        return
    for sig, wait in ((signal.SIGINT, 8.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


class RosGraph:
    """A rosmaster on a free loopback port, a private ROS_HOME, and every process started on it."""

    def __init__(self, workdir: Path) -> None:
        for tool in ("rosmaster", "rosbag", "roslaunch"):
            assert shutil.which(tool), f"{tool} not found on PATH (install ROS 1: rosmaster, rosbag, roslaunch)"
        self.dir = workdir
        self.port = _free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        home = workdir / "ros_home"
        home.mkdir(parents=True, exist_ok=True)
        env = {k: v for k, v in os.environ.items() if not k.startswith("ROS_")}
        env.update(ROS_MASTER_URI=self.uri, ROS_IP="127.0.0.1", ROS_HOME=str(home),
                   ROS_PACKAGE_PATH=str(ROS_NODE), PYTHONUNBUFFERED="1",
                   # roslaunch starts the node with `#!/usr/bin/env python3`: this interpreter.
                   PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
        self.env = env
        self.procs = {}

    def start(self, name: str, cmd, env: "dict | None" = None) -> subprocess.Popen:
        log = open(self.dir / f"{name}.log", "w")
        proc = subprocess.Popen([str(c) for c in cmd], cwd=REPO, env=env or self.env, stdin=subprocess.DEVNULL,
                                stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        log.close()
        self.procs[name] = proc
        return proc

    def log(self, name: str) -> str:
        return (self.dir / f"{name}.log").read_text(errors="replace")

    def rosrun(self, name: str, package: str, executable: str, args) -> subprocess.Popen:
        """Start `rosrun package executable args` as a user would: after `source scripts/env.sh`
        in a shell whose PATH has no venv and with no ROS_PACKAGE_PATH (when the tests run in
        .venv, the venv env.sh activates), else with this graph's PATH and ROS_PACKAGE_PATH."""
        if not IN_REPO_VENV:
            return self.start(name, ["rosrun", package, executable] + list(args))
        env = {k: v for k, v in self.env.items() if k != "ROS_PACKAGE_PATH"}
        env["PATH"] = "/usr/local/bin:/usr/bin:/bin"
        script = f'source {ENV_SH} && exec rosrun {package} {executable} "$@"'
        return self.start(name, ["bash", "-c", script, "rosrun"] + list(args), env=env)

    def logs(self) -> str:
        parts = []
        for name in self.procs:
            text = (self.dir / f"{name}.log").read_text(errors="replace")
            parts.append(f"----- {name} (exit {self.procs[name].poll()}) -----\n{text[-3000:]}")
        return "\n".join(parts)

    def wait_until(self, predicate, timeout: float, what: str):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = predicate()
            if value:
                return value
            time.sleep(0.05)
        raise AssertionError(f"timed out after {timeout} s waiting for {what}\n{self.logs()}")

    @property
    def master(self):
        return rosgraph.Master("/gridnav_test", master_uri=self.uri)

    def system_state(self):
        try:
            return self.master.getSystemState()
        except Exception:  # connection refused until the master is up
            return None

    def subscribers(self, topic: str) -> set:
        state = self.system_state() or ([], [], [])
        return {node for t, nodes in state[1] if t == topic for node in nodes}

    def start_master(self) -> None:
        self.start("master", ["rosmaster", "--core", "-p", self.port, "-w", 3])
        self.wait_until(self.system_state, 20.0, f"the master at {self.uri}")

    def stop(self) -> None:
        for name in reversed(list(self.procs)):
            _stop(self.procs[name])


@pytest.fixture
def ros_graph(tmp_path):
    graph = RosGraph(tmp_path)
    try:
        graph.start_master()
        yield graph
    finally:
        graph.stop()


def _records(path: Path) -> list:
    out = []
    if not path.exists():
        return out
    for line in path.read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:  # the line being written
            break
    return out


def _statuses(records: list, node: str, task: str) -> list:
    """[(receive_wall_s, stamp_ns, level, message, {key: value})] of one diagnostic_updater task
    of a node ("DVL input", "IMU input", "estimator"), in arrival order."""
    found = []
    for r in records:
        if r["topic"] != "/diagnostics":
            continue
        for st in r["msg"]["status"]:
            if st["name"] == f"{node}: {task}":
                found.append((r["receive_wall_s"], r["msg"]["header"]["stamp"], st["level"], st["message"],
                              {kv["key"]: kv["value"] for kv in st["values"]}))
    return found


def _dvl_status(records: list, node: str) -> list:
    """[(stamp_ns, level, message)] of a node's "DVL input" diagnostics, in arrival order."""
    return [(stamp, level, text) for _, stamp, level, text, _ in _statuses(records, node, "DVL input")]


def _check_diagnostics_layout(records: list, node: str, dvl_topic: str) -> None:
    """Every full round of a node's /diagnostics: the three statuses, hardware ids and keys."""
    rounds = [r["msg"]["status"] for r in records if r["topic"] == "/diagnostics"
              and len(r["msg"]["status"]) == 3 and r["msg"]["status"][0]["name"].startswith(f"{node}: ")]
    assert len(rounds) >= 3
    for statuses in rounds:
        assert [st["name"] for st in statuses] == [f"{node}: DVL input", f"{node}: IMU input", f"{node}: estimator"]
        assert [st["hardware_id"] for st in statuses] == [dvl_topic, "/imu/data", f"/{node}"]
        assert [kv["key"] for kv in statuses[0]["values"]] == [
            "topic", "messages", "last_stamp_s", "timeout_s", "frame_ids", "type", "invalid_samples",
            "wrong_type_messages", "ahead_refused"]
        assert [kv["key"] for kv in statuses[1]["values"]] == [
            "topic", "messages", "last_stamp_s", "timeout_s", "frame_ids", "no_orientation_messages"]
        keys = [kv["key"] for kv in statuses[2]["values"]]
        assert {"dvl_received", "dvl_no_heading", "dvl_pending", "outputs_published"} <= set(keys)
        assert all(st["level"] in (0, 1, 2) for st in statuses)


def _estimator_values(records: list, node: str) -> dict:
    found = _statuses(records, node, "estimator")
    return found[-1][4] if found else {}


@pytest.fixture(scope="module")
def played_bag(sim_log, tmp_path_factory):
    """The bag, and the offline replay (and expected grid covariances) for each DVL topic."""
    path = write_bag(sim_log, tmp_path_factory.mktemp("bag") / "circle.bag")
    expected = {}
    for topic in ("/dvl/twist", "/dvl/data"):
        log = read_bag(path, dvl_topic=topic, imu_topic="/imu/data")
        res = run_log(log, CONFIG)
        expected[topic] = (res, res.grid_cov)
    return path, expected


#: node name -> the DVL topic it subscribes.
NODES = {"gridnav_twist": "/dvl/twist", "gridnav_a50": "/dvl/data"}


def _check_outputs(records: list, node: str, res, grid_cov: np.ndarray, resets: int, graph: RosGraph) -> None:
    """One playback's outputs of one node equal the offline replay res."""
    grid = [r["msg"] for r in records if r["topic"] == f"/{node}/grid/odom"]
    ekf = [r["msg"] for r in records if r["topic"] == f"/{node}/ekf/odom"]
    # One output per DVL sample the replay processed, the invalid ones included.
    n_bag = res.stats["reader"]["messages"][res.stats["reader"]["dvl_topic"]]
    assert len(grid) == len(ekf) == len(res.t) == n_bag, graph.logs()
    assert np.count_nonzero(~res.valid) > 0
    stamps = np.array([m["header"]["stamp"] for m in grid])
    np.testing.assert_array_equal(stamps, [rosmsg.seconds_to_ns(t) for t in res.t])
    xy = np.array([[m["pose"]["pose"]["position"]["x"], m["pose"]["pose"]["position"]["y"]] for m in grid])
    exy = np.array([[m["pose"]["pose"]["position"]["x"], m["pose"]["pose"]["position"]["y"]] for m in ekf])
    eyaw = np.array([2 * math.atan2(m["pose"]["pose"]["orientation"]["z"], m["pose"]["pose"]["orientation"]["w"])
                     for m in ekf])
    assert np.max(np.abs(xy[-1] - res.grid_xy[-1])) <= 1e-6
    assert np.max(np.abs(xy - res.grid_xy)) <= 1e-6
    assert np.max(np.abs(exy - res.ekf_xy)) <= 1e-6
    assert np.max(np.abs(np.remainder(eyaw - res.ekf_yaw + math.pi, 2 * math.pi) - math.pi)) <= 1e-9
    assert np.hypot(*res.grid_xy[-1]) > 1.0  # the vehicle went somewhere
    cov = np.array([np.array(m["pose"]["covariance"]).reshape(6, 6)[:2, :2] for m in grid])
    np.testing.assert_allclose(cov, grid_cov, rtol=1e-12, atol=0)
    assert cov[-1, 0, 0] > cov[10, 0, 0] > 0  # dead-reckoning uncertainty grows
    values = _estimator_values(records, node)
    for key in ("dvl_received", "dvl_processed", "dvl_invalid", "imu_received"):
        assert values.get(key) == str(res.stats[key]), (key, values)
    assert values.get("estimator_resets") == str(resets), values


def _grid_counts(out: Path) -> dict:
    records = _records(out)
    return {n: sum(r["topic"] == f"/{n}/grid/odom" for r in records) for n in NODES}


def _play(graph: RosGraph, name: str, bag: Path, sim_time: bool) -> None:
    # --topics takes every argument after it: the bag goes first.
    cmd = (["rosbag", "play", "-q", "--wait-for-subscribers", "-d", "1", "-r", PLAY_RATE, "--queue", 1000]
           + (["--clock"] if sim_time else []) + [bag, "--topics", "/dvl/twist", "/dvl/data", "/imu/data"])
    player = graph.start(name, cmd)
    graph.wait_until(lambda: player.poll() is not None, 90.0, f"{name} (rosbag play) to finish")
    assert player.returncode == 0, graph.logs()


def _play_session(graph: RosGraph, bag: Path, expected: dict, sim_time: bool) -> None:
    """Two nodes on one bag: roslaunch + twist topic, typed; and the A50 topic, auto type, started
    with rosrun (wall time) or as the script itself (sim time).

    Wall time: ``rostopic echo -n 1 /tf`` prints one of the node's transforms, and
    save_activity_png.py saves two activity images after the playback.  Under sim time the bag
    is played twice: the second playback resets the estimators (stamps jump back) and must give
    the same outputs again.
    """
    if sim_time:
        graph.master.setParam("/use_sim_time", True)
    overrides = graph.dir / "overrides.yaml"
    overrides.write_text(yaml.safe_dump({"estimator": {"max_latency_s": CONFIG.max_latency_s},
                                         "sensor_timeout": 0.5, "diagnostics_rate": 5.0,
                                         "tf_source": "ekf"}))
    graph.start("node_twist", ["roslaunch", LAUNCH, "node_name:=gridnav_twist", "publish_tf:=true",
                               "dvl_type:=geometry_msgs/TwistWithCovarianceStamped",
                               f"extra_config:={overrides}"])
    a50_args = ["__name:=gridnav_a50", "_dvl_topic:=/dvl/data", f"_estimator/max_latency_s:={CONFIG.max_latency_s}",
                "_sensor_timeout:=0.5", "_diagnostics_rate:=5.0", "_activity_image_encoding:=32FC1"]
    if sim_time:
        graph.start("node_a50", [sys.executable, NODE_SCRIPT] + a50_args)
    else:  # as the users' guide has it: source scripts/env.sh, then rosrun
        graph.rosrun("node_a50", "gridnav_ros", "gridnav_node.py", a50_args)
    graph.wait_until(lambda: {"/gridnav_twist", "/gridnav_a50"} <= graph.subscribers("/imu/data")
                     and "/gridnav_twist" in graph.subscribers("/dvl/twist")
                     and "/gridnav_a50" in graph.subscribers("/dvl/data"), 30.0, "the nodes' subscriptions")
    out, ready = graph.dir / "record.jsonl", graph.dir / "record.ready"
    graph.start("recorder", [sys.executable, RECORDER, "--out", out, "--ready", ready,
                             "/gridnav_twist/grid/odom", "/gridnav_twist/ekf/odom", "/tf",
                             "/gridnav_a50/grid/odom", "/gridnav_a50/ekf/odom", "/gridnav_a50/activity",
                             "/diagnostics=2"])
    graph.wait_until(ready.exists, 30.0, "the recorder's connections")

    # Before any data: no ROS time yet under use_sim_time (WARN), else an absent DVL (ERROR).
    before = (1, "no ROS time yet") if sim_time else (2, "no message on")
    for node in NODES:
        graph.wait_until(lambda: any(lv == before[0] and before[1] in text
                                     for _, lv, text in _dvl_status(_records(out), node)),
                         15.0, f"{node} reporting {before}")

    if not sim_time:  # rostopic decodes /tf (tf2_msgs installed): one message, then it exits
        echo = graph.start("echo_tf", ["rostopic", "echo", "-n", "1", "/tf"])
        graph.wait_until(lambda: any(n.startswith("/rostopic_") for n in graph.subscribers("/tf")), 30.0,
                         "rostopic echo's subscription to /tf")

    n_out = {n: len(expected[topic][0].t) for n, topic in NODES.items()}
    _play(graph, "play", bag, sim_time)
    graph.wait_until(lambda: all(_grid_counts(out)[n] >= k for n, k in n_out.items()), 20.0, "all outputs")
    # The bag ended: the sensors are now reported stalled (wall time: by ROS time; sim time:
    # ROS time stands still at the bag's end, so by the wall clock).
    for node in NODES:
        stall = "(bag paused or finished?)" if sim_time else "s ago"
        graph.wait_until(lambda: any(lv == 1 and text.startswith("stalled") and text.endswith(stall)
                                     for _, lv, text in _dvl_status(_records(out), node)),
                         15.0, f"{node} reporting a stalled DVL")
    if not sim_time:
        graph.wait_until(lambda: echo.poll() is not None, 20.0, "rostopic echo -n 1 /tf to exit")
        png = graph.dir / "sheet.png"
        saver = graph.start("save_png", [sys.executable, SAVE_PNG, "--topic", "/gridnav_a50/activity",
                                         "--out", png, "--count", 2, "--scale", 2, "--timeout", 30])
        graph.wait_until(lambda: saver.poll() is not None, 40.0, "save_activity_png.py to finish")
        assert saver.returncode == 0, graph.logs()
    time.sleep(0.5)  # a last diagnostics round with the final counters
    records = _records(out)

    for node, topic in NODES.items():
        res, grid_cov = expected[topic]
        _check_outputs(records, node, res, grid_cov, 0, graph)
        _check_diagnostics_layout(records, node, topic)
        assert graph.procs[f"node_{node.split('_')[1]}"].poll() is None, f"{node} exited\n{graph.logs()}"
    # TF from the EKF of the twist node, one transform per output.
    tfs = [r["msg"]["transforms"][0] for r in records if r["topic"] == "/tf"]
    res = expected["/dvl/twist"][0]
    assert len(tfs) == len(res.t)
    assert {(t["header"]["frame_id"], t["child_frame_id"]) for t in tfs} == {("odom", "base_link")}
    last = tfs[-1]["transform"]["translation"]
    assert abs(last["x"] - res.ekf_xy[-1, 0]) <= 1e-6 and abs(last["y"] - res.ekf_xy[-1, 1]) <= 1e-6
    if not sim_time:
        _check_rostopic_echo_tf(graph, tfs)
        _check_saved_pngs(graph, records, graph.dir / "sheet.png", scale=2)
    # The activity image (32FC1) at a low rate: a normalized 30 x 30 sheet.
    images = [r["msg"] for r in records if r["topic"] == "/gridnav_a50/activity"]
    assert images, graph.logs()
    img = images[-1]
    assert (img["height"], img["width"], img["encoding"], img["step"]) == (30, 30, "32FC1", 120)
    sheet = np.frombuffer(bytes(img["data"]), dtype="<f4")
    assert math.isclose(float(sheet.sum()), 1.0, rel_tol=1e-5) and sheet.max() > 2.0 / sheet.size

    if sim_time:
        # The nodes ran on the bag's clock (about 1e6 s), not the wall clock.
        start_ns, end_ns = rosmsg.seconds_to_ns(res.t[0]), rosmsg.seconds_to_ns(res.t[-1]) + 10**9
        for node in NODES:
            stamps = [s for s, _, _ in _dvl_status(records, node) if s > 0]
            assert stamps and all(start_ns <= s <= end_ns for s in stamps), (node, stamps[:3])
        # A second playback: one reset per node, then the same outputs as the replay again.
        _play(graph, "play_again", bag, sim_time)
        graph.wait_until(lambda: all(_grid_counts(out)[n] >= 2 * k for n, k in n_out.items()), 20.0,
                         "the second playback's outputs")
        time.sleep(0.5)
        again = _records(out)[len(records):]
        for node, topic in NODES.items():
            res, grid_cov = expected[topic]
            _check_outputs(again, node, res, grid_cov, 1, graph)


def _check_rostopic_echo_tf(graph: RosGraph, tfs: list) -> None:
    """`rostopic echo -n 1 /tf` printed one of the transforms the node published."""
    assert graph.procs["echo_tf"].returncode == 0, graph.logs()
    text = graph.log("echo_tf")
    assert "Cannot load message class" not in text, text
    echoed = yaml.safe_load(text.split("\n---")[0])["transforms"]
    assert len(echoed) == 1, text
    tf = echoed[0]
    assert (tf["header"]["frame_id"], tf["child_frame_id"]) == ("odom", "base_link")
    stamp = tf["header"]["stamp"]["secs"] * 10**9 + tf["header"]["stamp"]["nsecs"]
    same = [t for t in tfs if t["header"]["stamp"] == stamp]
    assert same, (stamp, text)
    for axis in "xyz":
        assert tf["transform"]["translation"][axis] == same[0]["transform"]["translation"][axis]
    for axis in "xyzw":
        assert tf["transform"]["rotation"][axis] == same[0]["transform"]["rotation"][axis]


_SAVED = re.compile(r"^saved (\S+) \((\d+) x (\d+) (\S+), stamp (\d+)\.(\d{9}) s, scale (\d+)\)$", re.M)


def _check_saved_pngs(graph: RosGraph, records: list, out: Path, scale: int) -> None:
    """save_activity_png.py wrote out_000.png, out_001.png: each the activity image of that stamp
    (32FC1 scaled to a peak of 255), every cell scale x scale pixels."""
    saved = _SAVED.findall(graph.log("save_png"))
    paths = [out.with_name(f"{out.stem}_{i:03d}.png") for i in range(2)]
    assert [Path(m[0]) for m in saved] == paths, graph.log("save_png")
    images = [r["msg"] for r in records if r["topic"] == "/gridnav_a50/activity"]
    for (path, width, height, encoding, secs, nsecs, k), file in zip(saved, paths):
        assert (int(width), int(height), encoding, int(k)) == (30, 30, "32FC1", scale)
        stamp = int(secs) * 10**9 + int(nsecs)
        assert stamp > 0  # after the playback: the last output's stamp
        same = [m for m in images if m["header"]["stamp"] == stamp]
        assert same, (stamp, [m["header"]["stamp"] for m in images][-5:])
        sheet = np.frombuffer(bytes(same[-1]["data"]), dtype="<f4").reshape(30, 30).astype(float)
        expected = np.rint(sheet / sheet.max() * 255.0).astype(np.uint8)
        with PILImage.open(file) as png:
            assert (png.format, png.mode, png.size) == ("PNG", "L", (30 * scale, 30 * scale))
            pixels = np.asarray(png)
        np.testing.assert_array_equal(pixels, np.kron(expected, np.ones((scale, scale), np.uint8)))
        assert pixels.max() == 255 and pixels.min() < 50  # a bump


@pytest.mark.parametrize("sim_time", [False, True], ids=["wall_time", "sim_time"])
def test_node_matches_offline_replay(ros_graph, played_bag, sim_time):
    bag, expected = played_bag
    _play_session(ros_graph, bag, expected, sim_time)


#: rostopic pub messages, stamped when sent (-s): a level IMU and a DVL moving forward.
IMU_PUB = ["rostopic", "pub", "-s", "-r", "20", "/imu/data", "sensor_msgs/Imu",
           "{header: {stamp: now, frame_id: imu}, orientation: {w: 1.0}, "
           "orientation_covariance: [0, 0, 0, 0, 0, 0, 0, 0, 0.0003]}"]
DVL_PUB = ["rostopic", "pub", "-s", "-r", "2", "/dvl/twist", "geometry_msgs/TwistWithCovarianceStamped",
           "{header: {stamp: now, frame_id: dvl}, twist: {twist: {linear: {x: 0.2}}}}"]


def test_estimator_status_stays_warn_while_outputs_wait_for_heading(ros_graph):
    """The IMU stops while the DVL goes on: no output can be made, DVL samples pile up (a long
    max_latency_s drops none of them), and every estimator status says WARN until the IMU is
    back; then outputs and OK resume.  Live messages from rostopic pub, node started by rosrun."""
    g = ros_graph
    g.rosrun("node", "gridnav_ros", "gridnav_node.py",
             ["__name:=gridnav", "_diagnostics_rate:=10.0", "_sensor_timeout:=0.5", "_activity_image_rate:=0",
              "_estimator/max_latency_s:=30.0", "_estimator/ekf:=false"])
    g.wait_until(lambda: "/gridnav" in g.subscribers("/imu/data") and "/gridnav" in g.subscribers("/dvl/twist"),
                 30.0, "the node's subscriptions")
    out, ready = g.dir / "record.jsonl", g.dir / "record.ready"
    g.start("recorder", [sys.executable, RECORDER, "--out", out, "--ready", ready, "/gridnav/grid/odom",
                         "/diagnostics"])
    g.wait_until(ready.exists, 30.0, "the recorder's connections")
    imu = g.start("imu_pub", IMU_PUB)
    g.start("dvl_pub", DVL_PUB)

    def estimator(since=0.0):
        return [(wall, level, text, values) for wall, _, level, text, values
                in _statuses(_records(out), "gridnav", "estimator") if wall > since]

    def outputs(since=0.0):
        return [r for r in _records(out) if r["topic"] == "/gridnav/grid/odom" and r["receive_wall_s"] > since]

    g.wait_until(lambda: len(outputs()) >= 3
                 and any(lv == 0 and text == "estimating" for _, lv, text, _ in estimator()),
                 30.0, "outputs and an OK estimator status")
    _stop(imu)
    stopped = time.time()
    time.sleep(3.5)  # 7 DVL samples at 2 Hz, none of which can get a heading
    # From sensor_timeout (0.5 s) after the first sample left waiting (<= 0.5 s after the stop),
    # with 1 s to spare for a loaded machine.
    stall = estimator(since=stopped + 2.0)
    assert len(stall) >= 8, g.logs()
    assert all(lv == 1 and "outputs stalled" in text and "waiting" in text and "for heading" in text
               for _, lv, text, _ in stall), [(lv, text) for _, lv, text, _ in stall]
    assert all(v["dvl_no_heading"] == "0" and v["dvl_before_heading"] == "0" for *_, v in stall)  # nothing dropped
    pending = [int(v["dvl_pending"]) for *_, v in stall]
    assert pending == sorted(pending) and pending[-1] >= 4, pending
    assert not outputs(since=stopped + 1.0), "outputs without heading"

    g.start("imu_pub_again", IMU_PUB)
    back = time.time()
    g.wait_until(lambda: outputs(since=back) and any(lv == 0 and text == "estimating"
                                                     for _, lv, text, _ in estimator(since=back)),
                 30.0, "outputs and OK again once the IMU is back")
    # The samples that waited across the IMU gap (longer than max_imu_gap_s) were dropped, counted.
    assert int(estimator()[-1][3]["dvl_no_heading"]) >= 4
    assert g.procs["node"].poll() is None, g.logs()


def test_bad_parameters_stop_the_node_with_a_clear_message(ros_graph):
    cases = {
        "bad_world": (["_frames/world:=xyz"], "parameter ~frames: world must be one of ('enu', 'ned'), got 'xyz'"),
        "bad_nx": (["_estimator/nx:=31"], "nx must be an even integer >= 4"),
        "bad_name": (["_publis_tf:=true"], "unknown parameter(s) ['~publis_tf']"),
    }
    procs = {name: ros_graph.start(name, [sys.executable, NODE_SCRIPT, f"__name:={name}"] + args)
             for name, (args, _) in cases.items()}
    for name, (_, expected) in cases.items():
        ros_graph.wait_until(lambda: procs[name].poll() is not None, 60.0, f"{name} to exit")
        text = (ros_graph.dir / f"{name}.log").read_text()
        assert procs[name].returncode == 2, ros_graph.logs()
        assert "FATAL" in text and f"/{name}: bad parameter, not starting" in text and expected in text, text


def test_help_needs_no_master():
    env = {k: v for k, v in os.environ.items() if not k.startswith("ROS_")}
    env["ROS_MASTER_URI"] = f"http://127.0.0.1:{_free_port()}"  # nothing listens there
    done = subprocess.run([sys.executable, NODE_SCRIPT, "--help"], env=env, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert "~dvl_topic" in done.stdout and "~estimator/" in done.stdout


#: The survey nodes: name -> extra private parameters (the second runs three grid modules).
SURVEY_NODES = {"gridnav_fixes": [], "gridnav_modules": ["_estimator/modules:=3"]}
SURVEY_FIX_TOPICS = ["/usbl/pose", "/gps/fix"]
SURVEY_PLAY_RATE = 5


def _xy(msgs: list) -> np.ndarray:
    return np.array([[m["pose"]["pose"]["position"]["x"], m["pose"]["pose"]["position"]["y"]] for m in msgs])


def _in_flight(res, log, margin: float = 1.0) -> np.ndarray:
    """Rows of res whose stamp lies between a fix's measurement and its arrival (+ margin, s of
    log time): there the node has published before the fix came, the replay (every fix at its
    measurement time) after it.  The margin (0.2 s of wall time at 5x) covers the delivery
    jitter between topics: rospy delivers each topic on its own connection and thread, so a fix
    recorded before an IMU message may still reach the estimator after it.  Depth samples are
    recorded at their stamps, between DVL stamps: never late."""
    t = res.t
    late = np.zeros(len(t), dtype=bool)
    for a, b in zip(log.fixes.t, log.fixes.arrival):
        late |= (t >= a) & (t <= b + margin)
    return late


@pytest.fixture(scope="module")
def survey_bag(tmp_path_factory):
    """A 100 s piece of the survey as a bag (GPS at the surface, then USBL, pressure), and the
    offline replay of each survey node's configuration."""
    log = _rolling_survey(100)
    # The pressure sensor ticks between DVL pings (unsynchronized sensors): a depth sample
    # stamped with a DVL sample's own stamp races it through the node's two callback threads.
    log.depth.t = log.depth.t + 0.05
    # No fix in the last 6 s: every fix has arrived well before the data ends, so the outputs
    # from then on must equal the replay's (every re-run reproduced the on-time result).
    f = log.fixes
    keep = f.arrival < log.dvl.t[-1] - 6.0
    log.fixes = PositionFixes(t=f.t[keep], xyz=f.xyz[keep], cov=f.cov[keep], arrival=f.arrival[keep],
                              source=[src for src, k in zip(f.source, keep) if k])
    path = write_bag(log, tmp_path_factory.mktemp("survey") / "survey.bag")
    read = read_bag(path, dvl_topic="/dvl/twist", imu_topic="/imu/data", fix_topics=SURVEY_FIX_TOPICS,
                    depth_topic="/pressure")
    expected = {"gridnav_fixes": run_log(read, CONFIG),
                "gridnav_modules": run_log(read, dataclasses.replace(CONFIG, modules=3))}
    return path, read, expected


def test_node_with_fixes_and_depth_matches_offline_replay_and_takes_an_initial_pose(
        ros_graph, survey_bag, played_bag):
    """Two nodes with USBL and GPS fixes and pressure depth (one with three grid modules) on a
    bag played at 5x: every output equals `gridnav replay`'s except where a late fix or depth
    sample was still on its way (the node published before it came, see node.py), the last
    ones included; z from depth and ~fusion/odom too; the fix diagnostics count what replay
    counted.  Then an /initialpose restarts one node, and the circle bag played after it gives
    the replay started at that pose."""
    graph = ros_graph
    bag, log, expected = survey_bag
    common = ["_dvl_topic:=/dvl/twist", f"_fix_topics:=[{', '.join(SURVEY_FIX_TOPICS)}]", "_depth_topic:=/pressure",
              f"_estimator/max_latency_s:={CONFIG.max_latency_s}", "_diagnostics_rate:=5.0",
              "_activity_image_encoding:=32FC1", "_activity_image_rate:=5.0"]
    for node, extra in SURVEY_NODES.items():
        graph.start(node, [sys.executable, NODE_SCRIPT, f"__name:={node}"] + common + extra)
    inputs_ = ["/imu/data", "/dvl/twist", "/pressure"] + SURVEY_FIX_TOPICS
    graph.wait_until(lambda: all({f"/{n}" for n in SURVEY_NODES} <= graph.subscribers(t) for t in inputs_)
                     and {f"/{n}" for n in SURVEY_NODES} <= graph.subscribers("/initialpose"),
                     30.0, "the nodes' subscriptions")
    out, ready = graph.dir / "record.jsonl", graph.dir / "record.ready"
    topics = [f"/{n}/{e}/odom" for n in SURVEY_NODES for e in ("grid", "ekf", "fusion")]
    graph.start("recorder", [sys.executable, RECORDER, "--out", out, "--ready", ready, *topics,
                             "/gridnav_modules/activity", "/diagnostics=2"])
    graph.wait_until(ready.exists, 30.0, "the recorder's connections")
    cmd = ["rosbag", "play", "-q", "--wait-for-subscribers", "-d", "1", "-r", SURVEY_PLAY_RATE, "--queue", 10000,
           bag, "--topics", *inputs_]
    player = graph.start("play", cmd)
    graph.wait_until(lambda: player.poll() is not None, 120.0, "rosbag play to finish")
    assert player.returncode == 0, graph.logs()

    def count(topic):
        return sum(r["topic"] == topic for r in _records(out))

    graph.wait_until(lambda: all(count(f"/{n}/grid/odom") >= len(expected[n].t) for n in SURVEY_NODES), 20.0,
                     "all outputs")
    time.sleep(0.5)  # a last diagnostics round
    records = _records(out)
    for node in SURVEY_NODES:
        res = expected[node]
        msgs = {e: [r["msg"] for r in records if r["topic"] == f"/{node}/{e}/odom"] for e in ("grid", "ekf", "fusion")}
        assert all(len(m) == len(res.t) for m in msgs.values()), (node, {e: len(m) for e, m in msgs.items()},
                                                                   len(res.t), graph.logs())
        stamps = np.array([m["header"]["stamp"] for m in msgs["grid"]])
        np.testing.assert_array_equal(stamps, [rosmsg.seconds_to_ns(t) for t in res.t])
        settled = ~_in_flight(res, log)
        assert np.all(settled[-20:]) and np.count_nonzero(~settled) > 0.5 * len(res.t)
        for key, ref in (("grid", res.grid_xy), ("ekf", res.ekf_xy), ("fusion", res.fusion_xy)):
            xy = _xy(msgs[key])
            bad = np.nonzero(settled & (np.max(np.abs(xy - ref), axis=1) > 1e-6))[0]
            assert bad.size == 0, (node, key, bad, res.t[bad] - res.t[0], np.abs(xy - ref)[bad])
        z = np.array([m["pose"]["pose"]["position"]["z"] for m in msgs["grid"]])
        assert np.max(np.abs(z[settled] - res.z[settled])) <= 1e-6
        # Floating 0.1 m deep; the roll and pitch added to the log (not flown by the simulator)
        # tilt the DVL velocity into a vertical one that the depth keeps within 0.2 m.
        assert abs(res.z[-1] + log.depth.depth[-1]) < 0.2 and res.z[-1] < -0.05
        for key in ("ekf", "fusion"):
            np.testing.assert_array_equal([m["pose"]["pose"]["position"]["z"] for m in msgs[key]], z)
        zvar = np.array([m["pose"]["covariance"][14] for m in msgs["grid"]])
        np.testing.assert_allclose(zvar[settled], res.z_var[settled], rtol=1e-9, atol=1e-15)
        assert np.max(np.hypot(*(res.grid_xy - res.dr_xy).T)) > 0.05  # the fixes moved the estimate
        values = _estimator_values(records, node)
        fixes = _statuses(records, node, "fix input")[-1]
        depth = _statuses(records, node, "depth input")[-1]
        assert fixes[4]["fixes_received"] == str(len(log.fixes)), fixes
        for key in ("grid_fixes_accepted", "ekf_fixes_accepted", "fusion_fixes_accepted", "grid_fixes_rejected"):
            assert fixes[4][key] == str(res.stats[key]), (key, fixes[4], res.stats[key])
        assert int(fixes[4]["reruns"]) > 0 and int(values["outputs_revised"]) > 0  # late USBL fixes re-ran
        assert fixes[4]["datum"] == "{:.8f}, {:.8f}, {:.3f}".format(
            *(log.report["datum"][k] for k in ("lat_deg", "lon_deg", "alt_m")))
        assert "/usbl/pose last_decision" in fixes[4]
        assert any(st[2] == 0 and st[3].startswith("receiving") for st in _statuses(records, node, "depth input"))
        assert depth[2] == 1 and "stalled" in depth[3], depth  # after the playback (wall time goes on)
        assert depth[4]["depth_received"] == str(len(log.depth))
        assert values["grid_modules"] == str(res.stats.get("modules", 3 if node == "gridnav_modules" else 1))
    modules = _estimator_values(records, "gridnav_modules")
    assert float(modules["phase_residual"]) < CONFIG.phase_tolerance
    image = [r["msg"] for r in records if r["topic"] == "/gridnav_modules/activity"][-1]
    # three 30 x 30 modules side by side, a one-pixel separator column (-1.0) between them
    assert (image["height"], image["width"]) == (30, 92)
    pixels = np.frombuffer(bytes(image["data"]), dtype="<f4").reshape(30, 92)
    assert (pixels[:, [30, 61]] == outputs.SEPARATOR_32FC1).all()
    sheets = np.stack([pixels[:, 31 * m:31 * m + 30] for m in range(3)], axis=1)
    np.testing.assert_allclose(sheets.sum(axis=(0, 2)), 1.0, rtol=1e-5)

    # An initial pose (rviz's 2D Pose Estimate) restarts gridnav_fixes there; the circle bag then
    # gives the replay started at that pose (x, y, std from the covariance, z).
    pose = ("{header: {frame_id: odom}, pose: {pose: {position: {x: 10.0, y: 20.0, z: -5.0}, "
            "orientation: {w: 1.0}}, covariance: [0.25, 0, 0, 0, 0, 0, 0, 0.16, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, "
            "0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.07]}}")
    pub = graph.start("initialpose", ["rostopic", "pub", "-1", "/initialpose",
                                      "geometry_msgs/PoseWithCovarianceStamped", pose])
    graph.wait_until(lambda: pub.poll() is not None, 30.0, "rostopic pub -1 /initialpose")
    graph.wait_until(lambda: all(_estimator_values(_records(out), n).get("initial_poses") == "1"
                                 for n in SURVEY_NODES), 10.0, "the initial pose to be taken")
    n_before = {n: count(f"/{n}/grid/odom") for n in SURVEY_NODES}
    circle_bag, circle_expected = played_bag
    circle = circle_expected["/dvl/twist"][0]
    circle_log = read_bag(circle_bag, dvl_topic="/dvl/twist", imu_topic="/imu/data")
    at_pose = dataclasses.replace(CONFIG, initial_position=(10.0, 20.0), initial_position_std=0.5, initial_z=-5.0)
    replays = {"gridnav_fixes": run_log(circle_log, at_pose),
               "gridnav_modules": run_log(circle_log, dataclasses.replace(at_pose, modules=3))}
    player = graph.start("play_circle", ["rosbag", "play", "-q", "--wait-for-subscribers", "-d", "1", "-r", PLAY_RATE,
                                         "--queue", 1000, circle_bag, "--topics", "/dvl/twist", "/imu/data"])
    graph.wait_until(lambda: player.poll() is not None, 90.0, "rosbag play of the circle to finish")
    assert player.returncode == 0, graph.logs()
    graph.wait_until(lambda: all(count(f"/{n}/grid/odom") >= n_before[n] + len(circle.t) for n in SURVEY_NODES),
                     20.0, "circle outputs")
    for node, replay in replays.items():
        grid = [r["msg"] for r in _records(out) if r["topic"] == f"/{node}/grid/odom"][n_before[node]:]
        xy = _xy(grid)
        assert len(grid) == len(replay.t) and np.max(np.abs(xy - replay.grid_xy)) <= 1e-6, node
        np.testing.assert_allclose(xy - [10.0, 20.0], circle.grid_xy, atol=0.01)  # the same path, moved
        cov0 = np.array(grid[0]["pose"]["covariance"]).reshape(6, 6)
        assert cov0[0, 0] >= 0.25 and grid[0]["pose"]["pose"]["position"]["z"] == pytest.approx(-5.0, abs=0.01)
        assert _estimator_values(_records(out), node)["estimator_resets"] == "1"


#: A live session of hostile inputs (issue 15, items 3, 7 and 11), published by one rospy script.
HOSTILE_PUB = r'''
import math, sys, time
import rospy
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistWithCovarianceStamped
from sensor_msgs.msg import FluidPressure, Imu, NavSatFix
rospy.init_node("hostile_pub", anonymous=True)
pubs = {"imu": rospy.Publisher("/imu/data", Imu, queue_size=100),
        "dvl": rospy.Publisher("/dvl/twist", TwistWithCovarianceStamped, queue_size=100),
        "gps": rospy.Publisher("/gps/fix", NavSatFix, queue_size=100),
        "p": rospy.Publisher("/pressure", FluidPressure, queue_size=100),
        "pose": rospy.Publisher("/initialpose", PoseWithCovarianceStamped, queue_size=10)}
deadline = time.time() + 30
while any(p.get_num_connections() == 0 for p in pubs.values()) and time.time() < deadline:
    time.sleep(0.05)
time.sleep(0.5)
def stamp(msg, ahead=0.0):
    msg.header.stamp = rospy.Time.from_sec(rospy.get_time() + ahead)
    return msg
def fix(lat, lon):
    m = NavSatFix(latitude=lat, longitude=lon, altitude=float("nan"))
    m.header.frame_id = "gps"
    return stamp(m)
def pose(x, var):
    m = PoseWithCovarianceStamped()
    m.pose.pose.position.x, m.pose.pose.orientation.w = x, 1.0
    m.pose.covariance = [var if i in (0, 7) else 0.0 for i in range(36)]
    return stamp(m)
rate = rospy.Rate(20)
for i in range(120):
    imu = Imu()
    imu.orientation.w = 1.0
    imu.orientation_covariance[8] = 3e-4
    pubs["imu"].publish(stamp(imu))
    if i % 4 == 0:
        dvl = TwistWithCovarianceStamped()
        dvl.twist.twist.linear.x = 0.2
        pubs["dvl"].publish(stamp(dvl))
        pubs["p"].publish(stamp(FluidPressure(fluid_pressure=1e12 if i == 40 else 101325.0 + 1025 * 9.80665 * 2.0)))
    if i == 30:
        dvl = TwistWithCovarianceStamped()
        pubs["dvl"].publish(stamp(dvl, ahead=1e5))
    if i == 10:
        pubs["gps"].publish(fix(47.6, 1e6))           # the first fix: impossible
    if i in (20, 60):
        pubs["gps"].publish(fix(47.6 + 1e-6 * i, -122.3))
    if i == 70:
        pubs["pose"].publish(pose(1e300, 0.25))
    if i == 75:
        pubs["pose"].publish(pose(1.0, float("nan")))
    rate.sleep()
time.sleep(1.0)
'''


def test_node_refuses_a_bad_datum_impossible_depth_a_dvl_far_ahead_and_a_bad_initial_pose(ros_graph):
    """Live: a first NavSatFix at longitude 1e6 is skipped (fix input WARN) and the next valid fix
    is the datum, so later fixes convert; a 1e12 Pa pressure is refused (depth input WARN) and z
    stays at the 2 m depth; a DVL sample stamped 1e5 s ahead is refused (DVL input WARN) instead
    of waiting for good; initial poses at x = 1e300 or with a NaN covariance are refused."""
    g = ros_graph
    g.start("node", [sys.executable, NODE_SCRIPT, "__name:=gridnav", "_diagnostics_rate:=10.0",
                     "_sensor_timeout:=0.5", "_activity_image_rate:=0", "_estimator/ekf:=false",
                     "_fix_topics:=[/gps/fix]", "_depth_topic:=/pressure", "_estimator/nx:=16", "_estimator/ny:=16"])
    inputs_ = ["/imu/data", "/dvl/twist", "/gps/fix", "/pressure", "/initialpose"]
    g.wait_until(lambda: all("/gridnav" in g.subscribers(t) for t in inputs_), 30.0, "the node's subscriptions")
    out, ready = g.dir / "record.jsonl", g.dir / "record.ready"
    g.start("recorder", [sys.executable, RECORDER, "--out", out, "--ready", ready, "/gridnav/grid/odom",
                         "/diagnostics"])
    g.wait_until(ready.exists, 30.0, "the recorder's connections")
    script = g.dir / "hostile_pub.py"
    script.write_text(HOSTILE_PUB)
    pub = g.start("hostile_pub", [sys.executable, script])
    g.wait_until(lambda: pub.poll() is not None, 60.0, "the publisher to finish")
    assert pub.returncode == 0, g.logs()
    time.sleep(0.5)
    records = _records(out)
    fixes = _statuses(records, "gridnav", "fix input")
    assert any(lv == 1 and "fixes_invalid_skipped +1" in text for _, _, lv, text, _ in fixes), fixes
    last = fixes[-1][4]
    assert last["fixes_invalid_skipped"] == "1" and last["fixes_received"] == "2", last
    assert last["datum"].startswith("47.60002000, -122.30000000"), last
    assert "longitude 1e+06 outside [-180, 180] deg" in last["last_problem"], last
    depth = _statuses(records, "gridnav", "depth input")
    assert any(lv == 1 and "depth_implausible_skipped +1" in text for _, _, lv, text, _ in depth), depth
    assert depth[-1][4]["implausible_skipped"] == "1"
    dvl = _statuses(records, "gridnav", "DVL input")
    assert any(lv == 1 and "dvl_ahead_refused +1" in text for _, _, lv, text, _ in dvl), dvl
    estimator = _statuses(records, "gridnav", "estimator")
    assert not any("outputs stalled" in text for _, _, _, text, _ in estimator), estimator
    values = estimator[-1][4]
    assert values["initial_poses_rejected"] == "2" and values["initial_poses"] == "0", values
    assert values["estimator_resets"] == "0", values
    odom = [r["msg"]["pose"]["pose"]["position"] for r in records if r["topic"] == "/gridnav/grid/odom"]
    assert len(odom) >= 20
    assert max(abs(p["x"]) for p in odom) < 10.0
    assert all(abs(p["z"] + 2.0) < 0.05 for p in odom[3:]), [p["z"] for p in odom]
    log = g.log("node")
    assert "initial pose on /initialpose ignored" in log and "1e+300" in log and "variances" in log
    assert g.procs["node"].poll() is None, g.logs()
