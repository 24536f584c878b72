// Weighted 2-D Procrustes (Umeyama 1991): the rigid motion (rotation over the whole circle,
// translation, optionally a scale) that maps one track onto another.
//
// Given points q_i (a dead-reckoned track at the fixes' times) and z_i (the fixes, covariance
// R_i), find c, theta, t minimising sum_i r_i^T R_i^-1 r_i with r_i = z_i - (c R(theta) q_i + t).
// The closed form of Umeyama (1991), with the scalar weights w_i = 2 / tr R_i, gives the global
// minimum over the whole circle; two Gauss-Newton steps with the full R_i^-1 refine it and give
// the information matrix, whose inverse, scaled by the residuals' chi-square per degree of
// freedom (when that exceeds 1), is the fit's covariance.  See docs/model.md, eqs. 105-106.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace gridnav {

struct RigidFit {
  bool ok = false;     ///< false: fewer than 2 points, or the track spans no distance
  double angle = 0.0;  ///< theta, rad in (-pi, pi]
  double scale = 1.0;  ///< c (1 when the scale is not fitted)
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();  ///< t, m
  /// Covariance of (t_x, t_y, theta, c); the c row and column are zero when c is not fitted.
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();
  double chi2 = 0.0;                ///< sum_i r_i^T R_i^-1 r_i at the solution
  int dof = 0;                      ///< 2 n - parameters
  double variance_factor = 1.0;     ///< max(1, chi2 / dof): applied to the covariance
  std::vector<double> residual_d2;  ///< r_i^T R_i^-1 r_i of each point

  /// The mapped point c R(theta) q + t.
  Eigen::Vector2d map(const Eigen::Vector2d& q) const;
  /// Covariance of (map(q), theta, c) from that of the parameters (4x4, in this order).
  Eigen::Matrix4d mapped_covariance(const Eigen::Vector2d& q) const;
};

/// The fit of `to` (covariances `cov`) by a rigid motion (and, with `with_scale`, a scale) of
/// `from`.  Throws std::invalid_argument if the sizes differ.
RigidFit fit_rigid_2d(const std::vector<Eigen::Vector2d>& from, const std::vector<Eigen::Vector2d>& to,
                      const std::vector<Eigen::Matrix2d>& cov, bool with_scale);

}  // namespace gridnav
