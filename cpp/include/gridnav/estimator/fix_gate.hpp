// Which absolute fixes an estimator takes: a Mahalanobis gate, and recovery from a drift.
//
// A fix z with covariance R against an estimate x with covariance P has the innovation
// y = z - x with covariance S = P + R; its squared Mahalanobis distance d^2 = y^T S^-1 y is
// chi-square with 2 degrees of freedom when both are right.  The fix is accepted if
// d < rejection_threshold (standard deviations, robot_localization's pose0_rejection_threshold;
// default 3.717, the 99.9 % quantile: sqrt(13.82)).
//
// A gated estimate that has drifted away rejects every fix from then on.  Recovery
// (re-alignment): after recovery_count successive rejections, the estimate's own track at those
// fixes' times (x_i, as it predicted them) is fitted to the fixes by a rigid motion (rotation +
// translation, procrustes.hpp).  If the motion explains every one of them (each residual within
// the gate against its own fix covariance: a drifted or rotated estimate sees one motion in every
// fix, while outliers scatter), the estimator is re-aligned: its position becomes the fitted
// position of the latest fix, with the fit's covariance, and the fusion also turns its heading
// offset by the fitted rotation.  A track that spans no distance cannot show a rotation: then the
// innovations must agree on one translation (their weighted mean).  See docs/model.md, eqs. 68-70
// and 108.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "gridnav/estimator/procrustes.hpp"

namespace gridnav {

/// What an estimator did with a fix.  Values are the codes written to fixes.csv.
enum class FixDecision : int {
  kNotSeen = 0,    ///< the estimator does not take fixes (or the fix was not offered to it)
  kAccepted = 1,   ///< passed the gate and was applied
  kRejected = 2,   ///< failed the gate
  kRecovered = 3,  ///< failed the gate, but ended a run that a rigid motion explains: re-aligned to it
};

class FixGate {
 public:
  FixGate(double rejection_threshold, int recovery_count)
      : threshold_(rejection_threshold), recovery_count_(recovery_count) {}

  struct Result {
    FixDecision decision;
    double mahalanobis;  ///< d, standard deviations
    // kRecovered only: the re-alignment.
    Eigen::Vector2d correction = Eigen::Vector2d::Zero();    ///< fitted position of the fix - x_pred (m)
    Eigen::Matrix2d position_cov = Eigen::Matrix2d::Zero();  ///< covariance of the fitted position (m^2)
    bool rotated = false;                                    ///< the fit includes a rotation (else translation only)
    double rotation = 0.0;      ///< rad, the fitted rotation (turns the estimate's track onto the fixes)
    double rotation_var = 0.0;  ///< rad^2
  };
  /// Decides on a fix: innovation y (m), its covariance S = P + R, the fix covariance R (m^2) and
  /// the estimate's position x_pred at the fix's time (m; its track, for the re-alignment); see
  /// docs/model.md, eqs. 68, 70 and 108.
  Result decide(const Eigen::Vector2d& y, const Eigen::Matrix2d& S, const Eigen::Matrix2d& R,
                const Eigen::Vector2d& x_pred = Eigen::Vector2d::Zero());
  /// Forgets the current run of rejections.
  void clear() { rejected_.clear(); }

  double threshold() const { return threshold_; }

  /// Rejections in the current run, up to recovery_count (only those are kept).
  int consecutive_rejections() const { return static_cast<int>(rejected_.size()); }

 private:
  struct Rejected {
    Eigen::Vector2d y;
    Eigen::Matrix2d R;
    Eigen::Vector2d x;  // the estimate's position at the fix's time
  };
  double threshold_;
  int recovery_count_;
  std::vector<Rejected> rejected_;  // the current run's last recovery_count rejections
};

}  // namespace gridnav
