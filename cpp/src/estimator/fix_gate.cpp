// See gridnav/estimator/fix_gate.hpp.
#include "gridnav/estimator/fix_gate.hpp"

#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace gridnav {

namespace {
double mahalanobis2(const Eigen::Vector2d& y, const Eigen::Matrix2d& S) {
  const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
  if (!(det > 0.0) || !std::isfinite(det)) return std::numeric_limits<double>::infinity();
  return y.dot(S.inverse() * y);
}
}  // namespace

FixGate::Result FixGate::decide(const Eigen::Vector2d& y, const Eigen::Matrix2d& S, const Eigen::Matrix2d& R,
                                const Eigen::Vector2d& x_pred) {
  const double d2 = mahalanobis2(y, S);
  const Result accepted{FixDecision::kAccepted, std::sqrt(d2)};
  if (d2 < threshold_ * threshold_) {
    rejected_.clear();
    return accepted;
  }
  rejected_.push_back({y, R, x_pred});
  if (recovery_count_ > 0 && static_cast<int>(rejected_.size()) > recovery_count_)
    rejected_.erase(rejected_.begin());  // only the last recovery_count matter
  if (recovery_count_ == 0) rejected_.clear();
  if (recovery_count_ > 0 && static_cast<int>(rejected_.size()) >= recovery_count_) {
    const double gate2 = threshold_ * threshold_;
    std::vector<Eigen::Vector2d> track, fixes;
    std::vector<Eigen::Matrix2d> covs;
    for (const Rejected& r : rejected_) {
      track.push_back(r.x);
      fixes.push_back(r.x + r.y);
      covs.push_back(r.R);
    }
    // A rigid motion of the track that explains every fix of the run (eq. 108).
    const RigidFit fit = fit_rigid_2d(track, fixes, covs, false);
    if (fit.ok) {
      bool consistent = true;
      for (double r2 : fit.residual_d2) consistent = consistent && r2 < gate2;
      if (consistent) {
        Result out{FixDecision::kRecovered, std::sqrt(d2)};
        out.correction = fit.map(x_pred) - x_pred;
        out.position_cov = fit.mapped_covariance(x_pred).topLeftCorner<2, 2>();
        out.rotated = true;
        out.rotation = fit.angle;
        out.rotation_var = fit.covariance(2, 2);
        rejected_.clear();
        return out;
      }
      return Result{FixDecision::kRejected, std::sqrt(d2)};
    }
    // No spread of the track: one translation (eq. 70), the innovations' weighted mean.
    Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
    Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
    for (const Rejected& r : rejected_) {
      const Eigen::Matrix2d Wi = r.R.inverse();
      info += Wi;
      weighted += Wi * r.y;
    }
    const Eigen::Matrix2d mean_cov = info.inverse();
    const Eigen::Vector2d mean = mean_cov * weighted;
    bool consistent = true;
    for (const Rejected& r : rejected_) consistent = consistent && mahalanobis2(r.y - mean, r.R) < gate2;
    if (consistent) {
      Result out{FixDecision::kRecovered, std::sqrt(d2)};
      out.correction = mean;
      out.position_cov = 0.5 * (mean_cov + mean_cov.transpose());
      rejected_.clear();
      return out;
    }
  }
  return Result{FixDecision::kRejected, std::sqrt(d2)};
}

}  // namespace gridnav
