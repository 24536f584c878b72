"""One DVL, IMU, fix or depth message -> one estimator sample, exactly as the bag reader converts it.

The node calls the bag reader's own steps on a one-message batch: the field extraction
(``rosmsg.dvl_fields`` / ``rosmsg.imu_fields``, which read rospy and rosbags messages alike),
then ``gridnav.io.bag.convert_dvl_fields`` / ``convert_imu_fields`` / ``convert_fix_fields`` /
``convert_depth_fields`` (the unknown-covariance rule, the REP-145 orientation check, the frame
chain of :mod:`gridnav.io.frames`, NavSatFix about a datum, pressure to depth).  So a live message
and the same message read from a bag by ``gridnav replay`` give the same numbers;
tests/test_ros_node.py checks this message by message, NED/FRD and mountings included.

The samples are the estimator's own types, ``gridnav.DvlSample``, ``ImuSample``, ``PositionFix``
and ``DepthSample`` (the C++ core's), which ``gridnav.data.DvlSamples.sample(i)`` and its siblings
give for a log read offline: one sample type for the reader, the node and the estimator.

Time stamps follow the reader too: the header stamp (integer ns -> float s with
``rosmsg.ns_to_seconds``), or the receive time when asked, or when the header stamp is zero.
"""
from __future__ import annotations

from typing import NamedTuple, Optional, Tuple

import numpy as np

from gridnav import DepthSample, DvlSample, ImuSample, PositionFix
from gridnav.data import DvlSamples, ImuSamples
from gridnav.io import bag as _bag
from gridnav.io import rosmsg
from gridnav.io.frames import FrameConfig


def sample_time(header_stamp, receive_ns: int, use_receive_time: bool) -> "tuple[float, bool]":
    """(t in s, fell_back): the header stamp, or receive_ns when asked or when the stamp is 0."""
    stamp_ns = rosmsg.stamp_to_ns(header_stamp)
    if use_receive_time:
        return rosmsg.ns_to_seconds(receive_ns), False
    if stamp_ns == 0 and receive_ns != 0:
        return rosmsg.ns_to_seconds(receive_ns), True
    return rosmsg.ns_to_seconds(stamp_ns), False


def convert_dvl(msg, msgtype: str, t: float, frames: FrameConfig, default_std: float) -> DvlSample:
    """A DVL message of type msgtype (one of rosmsg.DVL_TYPES) stamped t -> DvlSample (a message
    without a usable covariance gets default_std^2 I, as the reader gives it)."""
    out = _bag.convert_dvl_fields([(t, rosmsg.dvl_fields(msg, msgtype))], frames, default_std)
    return DvlSamples(t=out["t"], v_body=out["v_body"], valid=out["valid"], cov=out["cov"]).sample(0)


def convert_imu(msg, t: float, frames: FrameConfig) -> Optional[ImuSample]:
    """A sensor_msgs/Imu message stamped t -> ImuSample, or None when it has no orientation
    (REP-145 covariance[0] == -1, or not a unit quaternion), as the bag reader drops it."""
    out = _bag.convert_imu_fields([(t, rosmsg.imu_fields(msg))], frames, {})
    if out is None:
        return None
    return ImuSamples(t=out["t"], yaw=out["yaw"], yaw_rate=out["yaw_rate"], yaw_var=out["yaw_var"],
                      yaw_rate_var=out["yaw_rate_var"], roll=out["roll"], pitch=out["pitch"]).sample(0)


class FixConversion(NamedTuple):
    """A converted fix message: ``fix`` (None when skipped), ``datum`` (lat deg, lon deg, alt m)
    after the message (a valid NavSatFix sets it when none was given), ``skipped`` ("" when kept,
    "no_fix": a NavSatFix with status NO_FIX, "invalid": a NavSatFix whose latitude, longitude
    or altitude is impossible (gridnav.io.bag.navsat_problem), "nonfinite": no finite
    position), ``default_cov`` (the message had no usable covariance: fix_std^2 I was used)
    and ``reason`` (why it was skipped, "" when kept)."""

    fix: Optional[PositionFix]
    datum: Optional[Tuple[float, float, float]]
    skipped: str
    default_cov: bool
    reason: str = ""


def convert_fix(msg, msgtype: str, t: float, source: str, frames: FrameConfig, fix_std: float,
                datum) -> FixConversion:
    """A fix message (one of rosmsg.FIX_TYPES) stamped t -> PositionFix in world ENU, as read_bag
    converts it (source: the fix's name, its topic). datum: the ENU origin of NavSatFix fixes,
    or None: the first NavSatFix with a fix becomes it (returned; pass it back next time)."""
    out = _bag.convert_fix_fields([(t, rosmsg.fix_fields(msg, msgtype))], frames, fix_std, datum)
    reason = str(out["reason"][0])
    if out["no_fix"][0]:
        return FixConversion(None, out["datum"], "no_fix", False, reason)
    if not out["keep"][0]:
        kind = "nonfinite" if reason == "non-finite position" else "invalid"
        return FixConversion(None, out["datum"], kind, False, reason)
    fix = PositionFix(float(out["t"][0]), out["xyz"][0], out["cov"][0], source)
    return FixConversion(fix, out["datum"], "", bool(out["default_cov"][0]))


class ImplausibleDepth(ValueError):
    """A depth message whose value cannot be real (gridnav.io.bag.DEPTH_MAX_M deep, or
    DEPTH_MAX_ABOVE_SURFACE_M above the surface): skipped and counted, as read_bag does."""


def convert_depth(msg, msgtype: str, t: float, frames: FrameConfig, water_density: float,
                  atmospheric_pressure: float) -> Optional[DepthSample]:
    """A depth message (one of rosmsg.DEPTH_TYPES) stamped t -> DepthSample (m, positive down),
    or None when its value is not finite, as read_bag converts it. Raises ValueError for a
    FluidPressure below half the atmospheric pressure (another unit, or gauge pressure: the
    message of gridnav.io.bag.check_pressure_values), ImplausibleDepth for a depth read_bag
    refuses as impossible (a 1e12 Pa glitch, a Float64 of -1000 m)."""
    fields = rosmsg.depth_fields(msg, msgtype)
    if fields["pressure"] is not None:
        try:
            _bag.check_pressure_values(np.array([fields["pressure"]]), atmospheric_pressure, "fluid_pressure")
        except _bag.LogReadError as err:
            raise ValueError(str(err)) from None
    out = _bag.convert_depth_fields([(t, fields)], frames, water_density, atmospheric_pressure)
    if out["implausible"][0]:
        value = "" if fields["pressure"] is None else f" (fluid_pressure {fields['pressure']:.6g} Pa)"
        raise ImplausibleDepth(f"depth {out['depth'][0]:.6g} m{value} is impossible: deeper than "
                               f"{_bag.DEPTH_MAX_M:g} m or more than {_bag.DEPTH_MAX_ABOVE_SURFACE_M:g} m "
                               "above the surface, or a pressure below a quarter of an atmosphere")
    if not out["keep"][0]:
        return None
    return DepthSample(float(out["t"][0]), float(out["depth"][0]), float(out["var"][0]))
