// Uncertainty of a position integrated from DVL velocity and AHRS heading.
//
// The grid-cell network carries no uncertainty of its own, so the grid estimate publishes the
// covariance of the dead reckoning of the same inputs (see docs/model.md, eqs. 51-58):
//  * DVL noise, per sample: each valid sample's velocity error e_k (body, covariance C_k) moves
//    the position by M_k e_k, where M_k = sum over the intervals that use the sample (its two
//    trapezoid halves, and every interval it is held over) of (dt/2) R(psi).  A held velocity's
//    error is the same in every interval it is held over, so it adds up coherently:
//        P_dvl = sum_k M_k C_k M_k^T.
//  * Heading noise, per interval: g = dt/2 (dR(psi0)/dpsi v0 + dR(psi1)/dpsi v1), the
//    sensitivity of the interval's displacement to its heading, adds g g^T sigma_psi^2.
//  * Constant errors that grow with distance from the start: a heading offset (AHRS bias, DVL
//    mounting yaw) through G = sum g, and a DVL scale error through S = sum of displacements.
//  * Unknown motion over gaps: (gap_speed_std tau)^2 I for a gap of tau seconds.
//        P = P_dvl + P_heading + P_gaps + sigma_b^2 G G^T + sigma_s^2 S S^T.
#pragma once

#include <Eigen/Core>

#include "gridnav/estimator/velocity_integrator.hpp"

namespace gridnav {

class DeadReckoningCovariance {
 public:
  /// Adds one interval; heading_var in rad^2 (> 0).  See docs/model.md, eqs. 52-55.
  void add(const VelocityInterval& interval, double heading_var);
  /// The held sample will not be used again (a gap began): its contribution is final.
  void end_sample();
  /// Adds the unknown motion of a gap: variance_m2 (m^2) on each axis.
  void add_unknown_motion(double variance_m2);
  /// After an absolute fix: the covariance is P (m^2) from here on; the constant-error
  /// sensitivities restart from zero (the error they model since the fix is new, an
  /// approximation that forgets their correlation across the fix).  See docs/model.md, eq. 58.
  void reset(const Eigen::Matrix2d& P);
  /// (2, 2) m^2, world ENU.  heading_bias_std in rad, dvl_scale_std relative.  See docs/model.md, eq. 56.
  Eigen::Matrix2d covariance(double heading_bias_std, double dvl_scale_std) const;

  /// P_dvl + P_heading + P_gaps: the errors that do not depend on the constant offsets.
  Eigen::Matrix2d white() const;
  /// G: d position / d constant heading offset (m/rad).
  const Eigen::Vector2d& heading_sensitivity() const { return d_heading_; }
  /// S: d position / d relative DVL scale error (m).
  const Eigen::Vector2d& scale_sensitivity() const { return d_scale_; }

 private:
  void begin_sample(const Eigen::Matrix2d& cov);

  Eigen::Matrix2d committed_ = Eigen::Matrix2d::Zero();       // P_dvl of samples no longer used, P_heading, P_gaps
  bool has_current_ = false;                                  // a sample is in use (held or at the end)
  Eigen::Matrix2d current_weight_ = Eigen::Matrix2d::Zero();  // its M_k so far
  Eigen::Matrix2d current_cov_ = Eigen::Matrix2d::Zero();     // its C_k
  Eigen::Vector2d d_heading_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d d_scale_ = Eigen::Vector2d::Zero();
};

}  // namespace gridnav
