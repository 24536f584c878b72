"""Estimates -> ROS messages: nav_msgs/Odometry, TF, sensor_msgs/Image (diagnostics: node.py,
through diagnostic_updater).

Odometry (REP-103/105): ``header.frame_id`` = the odom frame (world ENU), ``child_frame_id`` =
base_link (body FLU); pose in the odom frame, twist in base_link.  Covariances are 6x6
row-major over (x, y, z, roll, pitch, yaw) and (vx, vy, vz, wx, wy, wz):

- grid estimate (``~grid/odom``): pose x, y block = ``EstimateOutput.grid_cov`` (the
  dead-reckoning covariance of the velocity and heading the network integrated; the network
  has no uncertainty of its own); yaw = the IMU heading used, with ``EstimateOutput.heading_var``
  (the IMU's reported variance, else ``estimator.default_yaw_std**2``); twist linear = the DVL
  body velocity with its body-frame covariance ``EstimateOutput.dvl_cov``.  Not estimated (roll,
  pitch, angular rates; and the twist of an invalid DVL
  sample, published as zero): variance :data:`UNKNOWN_VARIANCE`, no cross terms.
- EKF (``~ekf/odom``): state [x, y, yaw, vx, vy, vyaw] and its 6x6 covariance P: P's x, y, yaw
  block -> pose (x, y, yaw) entries, P's vx, vy, vyaw block -> twist (vx, vy, wz) entries;
  the pose-twist cross terms of P have no place in Odometry and are dropped.  Other entries
  as above.
- grid-Kalman fusion (``~fusion/odom``): pose x, y = ``EstimateOutput.fusion_xy`` with
  ``fusion_cov``; yaw = the IMU heading plus the fusion's heading offset (its estimate of the
  true heading), variance heading_var + heading_offset_var; twist as the grid estimate's.
- z, in every odometry: ``EstimateOutput.z`` (m, up; from depth and the vertical velocity) with
  variance ``z_var`` (:data:`UNKNOWN_VARIANCE` while it is not finite).
"""
from __future__ import annotations

import math

import numpy as np
import rospy
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image

from gridnav.io import rosmsg
from gridnav.io.frames import quat_from_rpy
from gridnav.pipeline import EstimateOutput

#: Variance (m^2, rad^2, (m/s)^2, (rad/s)^2) written for quantities the estimate does not have,
#: robot_localization's convention for "unmeasured" (a large value, not 0 = certain, not -1).
UNKNOWN_VARIANCE = 1e6

POSE_INDEX = (0, 1, 5)    # EKF x, y, yaw -> pose covariance rows/cols (x, y, yaw)
TWIST_INDEX = (0, 1, 5)   # EKF vx, vy, vyaw -> twist covariance rows/cols (vx, vy, wz)
#: header.frame_id of ~activity: a fixed name for the network sheet, which is not a tf frame
#: (image row iy, column ix of the ny x nx sheet; nothing in the tf tree refers to it).
ACTIVITY_FRAME_ID = "gridnav_sheet"


def ros_time(t: float) -> rospy.Time:
    """rospy.Time of t seconds, via integer ns (the inverse of rosmsg.ns_to_seconds)."""
    sec, nsec = divmod(rosmsg.seconds_to_ns(t), 1_000_000_000)
    return rospy.Time(sec, nsec)


def _unknown_cov6() -> np.ndarray:
    return np.eye(6) * UNKNOWN_VARIANCE


def _set_z(msg: Odometry, pose_cov: np.ndarray, out: EstimateOutput) -> None:
    """Pose z and its variance from the vertical channel (every estimator shares it)."""
    if math.isfinite(out.z):
        msg.pose.pose.position.z = float(out.z)
        pose_cov[2, 2] = out.z_var if math.isfinite(out.z_var) and out.z_var >= 0 else UNKNOWN_VARIANCE


def _set_quaternion(q_msg, yaw: float) -> None:
    q = quat_from_rpy(0.0, 0.0, yaw)
    q_msg.x, q_msg.y, q_msg.z, q_msg.w = (float(v) for v in q)


def grid_odometry(out: EstimateOutput, odom_frame: str, base_link_frame: str) -> Odometry:
    """Odometry of the grid-cell estimate after one DVL sample (see the module docstring)."""
    return _horizontal_odometry(out, out.grid_xy, out.grid_cov, out.heading, out.heading_var,
                                odom_frame, base_link_frame)


def fusion_odometry(out: EstimateOutput, odom_frame: str, base_link_frame: str) -> Odometry:
    """Odometry of the grid-Kalman fusion after one DVL sample (out.fusion_xy must be set)."""
    heading = math.remainder(out.heading + out.heading_offset, 2.0 * math.pi)
    heading_var = out.heading_var + out.heading_offset_var
    return _horizontal_odometry(out, out.fusion_xy, out.fusion_cov, heading, heading_var,
                                odom_frame, base_link_frame)


def _horizontal_odometry(out: EstimateOutput, xy, cov_xy, heading: float, heading_var: float,
                         odom_frame: str, base_link_frame: str) -> Odometry:
    msg = Odometry()
    msg.header.stamp = ros_time(out.t)
    msg.header.frame_id = odom_frame
    msg.child_frame_id = base_link_frame
    x, y = (float(v) for v in xy)
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    _set_quaternion(msg.pose.pose.orientation, heading)
    pose_cov = _unknown_cov6()
    pose_cov[:2, :2] = cov_xy
    pose_cov[5, 5] = heading_var if math.isfinite(heading_var) else UNKNOWN_VARIANCE
    _set_z(msg, pose_cov, out)
    msg.pose.covariance = pose_cov.ravel().tolist()
    twist_cov = _unknown_cov6()
    v = np.asarray(out.v_body, float)
    if out.valid and np.all(np.isfinite(v)):
        msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z = \
            (float(c) for c in v[:3])
        dvl_cov_body = np.asarray(out.dvl_cov, float)
        if np.all(np.isfinite(dvl_cov_body)):
            twist_cov[:3, :3] = dvl_cov_body
    msg.twist.covariance = twist_cov.ravel().tolist()
    return msg


def ekf_odometry(out: EstimateOutput, odom_frame: str, base_link_frame: str) -> Odometry:
    """Odometry of the EKF state after one DVL sample (out.ekf_state must be set)."""
    state = np.asarray(out.ekf_state, float)
    P = np.asarray(out.ekf_cov, float)
    msg = Odometry()
    msg.header.stamp = ros_time(out.t)
    msg.header.frame_id = odom_frame
    msg.child_frame_id = base_link_frame
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(state[0]), float(state[1])
    _set_quaternion(msg.pose.pose.orientation, float(state[2]))
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = float(state[3]), float(state[4])
    msg.twist.twist.angular.z = float(state[5])
    pose_cov = _unknown_cov6()
    twist_cov = _unknown_cov6()
    for a, pa in enumerate(POSE_INDEX):
        for b, pb in enumerate(POSE_INDEX):
            pose_cov[pa, pb] = P[a, b]
    _set_z(msg, pose_cov, out)
    for a, ta in enumerate(TWIST_INDEX):
        for b, tb in enumerate(TWIST_INDEX):
            twist_cov[ta, tb] = P[3 + a, 3 + b]
    msg.pose.covariance = pose_cov.ravel().tolist()
    msg.twist.covariance = twist_cov.ravel().tolist()
    return msg


def transform(odom: Odometry) -> TransformStamped:
    """odom frame -> base_link transform carrying an Odometry message's pose."""
    tf = TransformStamped()
    tf.header.stamp = odom.header.stamp
    tf.header.frame_id = odom.header.frame_id
    tf.child_frame_id = odom.child_frame_id
    p = odom.pose.pose.position
    tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z = p.x, p.y, p.z
    tf.transform.rotation = odom.pose.pose.orientation
    return tf


#: Value of the one-pixel separator column between module sheets: white in mono8, and in
#: 32FC1 a value no activity takes (activity is >= 0).
SEPARATOR_MONO8 = 1.0  # before the 0..1 -> 0..255 scaling
SEPARATOR_32FC1 = -1.0


def activity_image(activity, t: float, encoding: str) -> Image:
    """sensor_msgs/Image of the network activity: one (ny, nx) sheet (image row iy, column ix),
    or a list of M module sheets side by side with a one-pixel separator column between them
    (height ny, width M * nx + M - 1; module m in columns m * (nx + 1) to m * (nx + 1) + nx - 1,
    in the order of the estimator's modules; the separators are 255 in mono8, -1.0 in 32FC1).

    "mono8": each sheet scaled so its maximum is 255 (all zero if a sheet is silent);
    "32FC1": the activity itself (non-negative, each sheet sums to 1), little-endian float32.
    """
    if encoding not in ("mono8", "32FC1"):
        raise ValueError(f"encoding must be 'mono8' or '32FC1', got {encoding!r}")
    sheets = [np.asarray(activity, dtype=float)] if not isinstance(activity, (list, tuple)) \
        else [np.asarray(a, dtype=float) for a in activity]
    if encoding == "mono8":
        sheets = [_peak_scaled(a) for a in sheets]
    separator = np.full((sheets[0].shape[0], 1), SEPARATOR_MONO8 if encoding == "mono8" else SEPARATOR_32FC1)
    columns = [sheets[0]]
    for sheet in sheets[1:]:
        columns += [separator, sheet]
    a = np.concatenate(columns, axis=1)
    ny, nx = a.shape
    img = Image()
    img.header.stamp = ros_time(t) if t > 0 else rospy.Time(0)
    img.header.frame_id = ACTIVITY_FRAME_ID
    img.height, img.width = ny, nx
    img.is_bigendian = 0
    img.encoding = encoding
    if encoding == "mono8":
        img.data = np.clip(np.rint(a * 255.0), 0, 255).astype(np.uint8).tobytes()
        img.step = nx
    else:  # 32FC1
        img.data = a.astype("<f4").tobytes()
        img.step = 4 * nx
    return img


def _peak_scaled(a: np.ndarray) -> np.ndarray:
    """a / max(a), or zeros when the sheet is silent (or not finite)."""
    peak = float(np.max(a)) if a.size else 0.0
    return np.zeros_like(a) if not (peak > 0 and math.isfinite(peak)) else a / peak
