// Typed sensor samples consumed by the streaming estimator (see streaming_estimator.hpp).
//
// Frames follow ROS REP-103: world ENU (x east, y north, yaw counter-clockwise from east), body
// FLU (x forward, y left, z up).  Readers convert NED / FRD logs before building samples.  NaN
// marks a quantity the source does not provide; the estimator then uses its configured default.
// New sample kinds (position fixes, depth) are added here beside these, each consumed by its own
// part of the estimator, so that adding one never changes how these two are handled.
#pragma once

#include <limits>
#include <string>

#include <Eigen/Core>

namespace gridnav {

/// Marks a value the sensor did not report.
inline constexpr double kNotReported = std::numeric_limits<double>::quiet_NaN();

/// One DVL bottom-track velocity.
struct DvlSample {
  double t = 0.0;                                    ///< stamp, s
  Eigen::Vector3d v_body = Eigen::Vector3d::Zero();  ///< m/s, body FLU (forward, left, up)
  bool valid = true;                                 ///< false: flagged by the DVL, never integrated
  /// (m/s)^2, body FLU.  Unusable (any NaN, a non-positive horizontal variance or a singular
  /// horizontal block): the estimator uses default_dvl_std^2 I for the horizontal part (docs/model.md, eq. 43).
  Eigen::Matrix3d cov = Eigen::Matrix3d::Constant(kNotReported);
};

/// One AHRS attitude sample: heading, optionally roll and pitch and the gyro's yaw rate.
/// Attitude as ZYX Euler angles of body FLU in world ENU: R_world_body = Rz(yaw) Ry(pitch) Rx(roll).
/// See docs/model.md, eqs. 41 and 44.
struct ImuSample {
  double t = 0.0;                      ///< stamp, s
  double yaw = 0.0;                    ///< rad, world ENU, counter-clockwise from east; any value
  double yaw_rate = kNotReported;      ///< rad/s about body z (up); NaN: not provided
  double yaw_var = kNotReported;       ///< rad^2; NaN or <= 0: the estimator's default_yaw_std^2
  double yaw_rate_var = kNotReported;  ///< (rad/s)^2; NaN or <= 0: default_yaw_rate_std^2
  double roll = kNotReported;          ///< rad about body x; NaN: not provided (yaw-only rotation)
  double pitch = kNotReported;         ///< rad about body y (FLU: positive nose down); NaN: not provided
};

/// An absolute position fix (USBL, GPS converted to local ENU, a visual marker ...), stamped at
/// the time it was measured (not when it arrived).  See docs/model.md, eqs. 68 and 86-88.
struct PositionFix {
  double t = 0.0;                                                      ///< measurement time, s
  Eigen::Vector3d position = Eigen::Vector3d::Constant(kNotReported);  ///< m, world ENU; z NaN: none
  /// m^2, world ENU; the horizontal block must be positive definite; the z entries are used only
  /// where z is given.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Constant(kNotReported);
  std::string source;  ///< where it came from (a topic or file name), for reports
};

/// A depth measurement (pressure sensor), positive down: z = -depth in world ENU (see docs/model.md, eq. 84).
struct DepthSample {
  double t = 0.0;             ///< stamp, s
  double depth = 0.0;         ///< m below the surface
  double var = kNotReported;  ///< m^2; NaN or <= 0: the estimator's default_depth_std^2
};

}  // namespace gridnav
