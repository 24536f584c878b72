// What the streaming estimator produces for each processed DVL sample.
#pragma once

#include <Eigen/Core>

#include "gridnav/ekf.hpp"
#include "gridnav/estimator/fix_gate.hpp"
#include "gridnav/estimator/samples.hpp"

namespace gridnav {

/// The estimates after one processed DVL sample.  Positions in m, world ENU.
struct EstimateOutput {
  double t = 0.0;                                     ///< the DVL sample's stamp, s
  bool valid = true;                                  ///< its velocity was valid (and used)
  double heading = 0.0;                               ///< rad, ENU: the heading interpolated at t
  double heading_var = 0.0;                           ///< rad^2: the heading variance used (reported, else the default)
  bool in_gap = false;                                ///< inside a DVL gap: positions held, covariances growing
  Eigen::Vector3d v_body = Eigen::Vector3d::Zero();   ///< m/s FLU, as received
  Eigen::Matrix3d dvl_cov = Eigen::Matrix3d::Zero();  ///< (m/s)^2 FLU, as received (NaN: unknown)
  Eigen::Vector2d grid_xy = Eigen::Vector2d::Zero();  ///< grid-cell estimate
  Eigen::Vector2d dr_xy = Eigen::Vector2d::Zero();    ///< dead reckoning of the same velocities
  /// m^2, published with the grid estimate: the dead-reckoning covariance of its inputs (the
  /// network has no uncertainty of its own), reduced by the fixes it took.
  Eigen::Matrix2d grid_cov = Eigen::Matrix2d::Zero();
  /// m^2: the dead-reckoning covariance (the grid estimate's until its first fix).
  Eigen::Matrix2d dr_cov = Eigen::Matrix2d::Zero();
  bool has_ekf = false;                                  ///< the EKF runs (ekf_state / ekf_cov set)
  Vector6d ekf_state = Vector6d::Zero();                 ///< [x, y, yaw, vx, vy, vyaw]
  Matrix6d ekf_cov = Matrix6d::Zero();                   ///< its covariance (grown over a gap)
  bool has_fusion = false;                               ///< the grid-Kalman fusion runs
  Eigen::Vector2d fusion_xy = Eigen::Vector2d::Zero();   ///< its position, m ENU
  Eigen::Matrix2d fusion_cov = Eigen::Matrix2d::Zero();  ///< m^2
  double heading_offset = 0.0;                           ///< rad: the fusion's estimate of true heading - IMU yaw
  double heading_offset_var = 0.0;                       ///< rad^2
  double dvl_scale = 0.0;                                ///< the fusion's relative DVL scale error estimate
  double dvl_scale_var = 0.0;
  double z = 0.0;      ///< m, up (world ENU): depth and vertical velocity, every estimator
  double z_var = 0.0;  ///< m^2
  int revision = 0;    ///< 0; n > 0: produced again by the n-th re-run for a late sample
  /// With several grid modules: the largest phase residual of the decode (sheet units; 0 otherwise).
  double phase_residual = 0.0;
  /// The interval this sample closed, as the grid-cell network and dead reckoning integrated it:
  /// duration (s, 0 when nothing was integrated: the first sample, a gap) and world velocity (m/s).
  double interval_dt = 0.0;
  Eigen::Vector2d interval_velocity = Eigen::Vector2d::Zero();
  /// Activity of EstimatorParams::record_cells (flat indices iy * nx + ix) of the grid-cell
  /// estimate's network after this sample, normalized as activity() (empty when none are recorded).
  Eigen::VectorXd cell_activity;
};

/// What every estimator did with one position fix.
struct FixRecord {
  PositionFix fix;
  FixDecision grid = FixDecision::kNotSeen, ekf = FixDecision::kNotSeen, fusion = FixDecision::kNotSeen;
  double grid_mahalanobis = 0.0, ekf_mahalanobis = 0.0, fusion_mahalanobis = 0.0;  ///< d, std devs
  bool late = false;  ///< came after its measurement time had been processed
  int revision = 0;   ///< as EstimateOutput::revision
};

}  // namespace gridnav
