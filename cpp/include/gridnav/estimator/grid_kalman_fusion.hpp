// Grid-Kalman fusion: an error-state Kalman filter around a grid-cell network (the paper's
// future work: "combining the grid cell approach together with Kalman filter techniques").
//
// The network stays the path integrator: its own bump, fed with the DVL velocity corrected by
// the filter's estimates, gives the nominal position.  The filter's error state is
//     delta = [delta_p (2, m), delta_psi (heading offset: IMU yaw against true east/north, rad),
//              delta_s (relative DVL scale error)],
// the offset and scale estimates psi_o, s correct every interval's displacement,
//     d_nominal = (1 + s) R(psi_o) d_measured,
// and the error propagates as delta_p += J d_nominal delta_psi + R(psi_o) d_measured delta_s
// (+ the DVL and heading white noise of the interval), with random walks on psi_o and s.
// A fix z (covariance R) measures delta_p: after the gate (FixGate), the update's position
// correction re-anchors the bump through place cells (PathIntegrator::shift, as the grid-cell
// estimate does) and psi_o, s absorb theirs; the error state is then reset to zero (the usual
// error-state reset).  A large prior on psi_o (heading_offset_std, 30 deg by default) means a
// user who does not know the offset sets nothing: it becomes observable as the vehicle moves.
// The start without a heading prior (align, the default): until aligned, fixes correct the
// position only, and the fusion collects them with its dead-reckoned track (the uncorrected
// integral of the DVL velocity); once a weighted 2-D Procrustes fit (procrustes.hpp, Umeyama
// 1991: rotation over the whole circle, translation, optionally scale) of that track to the
// fixes gives the rotation within align_heading_std, psi_o (and s) start from the fit, the
// position from the fitted track and P from the fit's covariance; then it runs as above.  The
// offset may wander: its random walk q_psi is adapted by covariance matching on the innovations
// of the last fixes (never below heading_offset_random_walk^2, never above
// heading_offset_random_walk_max^2).  A run of rejected fixes that a rigid motion of the track
// explains (FixGate) re-aligns the fusion: position and heading offset from that fit.
// Until its first fix the nominal equals the grid-cell estimate (same inputs, no correction):
// the fusion then copies that network and goes on with its own (so it costs nothing without
// fixes).  Depth and z are the shared vertical channel's.  Water current is not estimated: a
// bottom-tracking DVL measures the velocity over ground, which does not depend on it.
// See docs/model.md, eqs. 77-82 and 104-109.
#pragma once

#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "gridnav/estimator/fix_gate.hpp"
#include "gridnav/estimator/grid_cell_estimate.hpp"
#include "gridnav/estimator/velocity_integrator.hpp"

namespace gridnav {

/// Priors, random walks and the start of the fusion (see docs/model.md, eqs. 79, 82 and 104-109).
struct FusionParams {
  double heading_offset_std = 30.0 * (kPi / 180.0);         ///< rad, prior std of psi_o (align = false)
  double heading_offset_random_walk = 0.1 * (kPi / 180.0);  ///< rad/sqrt(s): AHRS bias drift (the floor)
  /// rad/sqrt(s): the most the adapted random walk of psi_o may reach (= the floor: not adapted)
  double heading_offset_random_walk_max = 3.0 * (kPi / 180.0);
  bool align = true;                               ///< start by aligning the track to the fixes
  double align_heading_std = 5.0 * (kPi / 180.0);  ///< rad: aligned once the fit's rotation std is below
  bool align_scale = false;                        ///< the alignment fits a scale too
  double dvl_scale_std = 0.01;                     ///< prior std of s (relative)
  double dvl_scale_random_walk = 0.0;              ///< 1/sqrt(s)
  double initial_position_std = 0.0;               ///< m, prior std of delta_p per axis
};

/// One entry of the fusion's history (GridKalmanFusion::record_history): an interval's (or a
/// gap's) prediction, a fix's update, or a reset: a state set by other means than a Kalman update
/// (a re-alignment or recovery, the alignment, a position-only update before it), across which the
/// smoother does not pass information.  x: the total state after the step, [position (m, ENU),
/// heading offset psi_o (rad), DVL scale s]; P its covariance.  A prediction's F and Q are the
/// error state's transition and process noise (eq. 79; a gap: F = I, Q its unknown motion); an
/// update has F = I, Q = 0.  t (s): stamped by the caller (stamp_history), NaN until then.
/// The offline smoother (gridnav.smoother, RtsSmoother) runs over this history.
struct FusionHistoryStep {
  enum class Kind { kPredict = 0, kUpdate = 1, kReset = 2 };
  Kind kind = Kind::kPredict;
  double t = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix<double, 4, 4> F = Eigen::Matrix<double, 4, 4>::Identity();
  Eigen::Matrix<double, 4, 4> Q = Eigen::Matrix<double, 4, 4>::Zero();
  Eigen::Matrix<double, 4, 1> x = Eigen::Matrix<double, 4, 1>::Zero();
  Eigen::Matrix<double, 4, 4> P = Eigen::Matrix<double, 4, 4>::Zero();
};

class GridKalmanFusion {
 public:
  using Vector4d = Eigen::Matrix<double, 4, 1>;
  using Matrix4d = Eigen::Matrix<double, 4, 4>;

  explicit GridKalmanFusion(const FusionParams& params);

  /// One integrated interval (as the grid-cell estimate gets it).  mirror: the grid-cell
  /// estimate, which the nominal equals until the first fix.  See docs/model.md, eqs. 77-79.
  void apply(const VelocityInterval& interval, double heading_var, GridCellEstimate& mirror);
  /// The unknown motion of a gap: variance (m^2) on each position axis.
  void add_unknown_motion(double variance_m2);
  /// A fix z (m, ENU), covariance R (m^2), measured `ahead_time` s after the last interval
  /// (see docs/model.md, eqs. 80-81 and 87).
  /// open_gap_variance (m^2 per axis): the unknown motion of a gap still open, folded into P here.
  FixGate::Result apply_fix(const Eigen::Vector2d& z, const Eigen::Matrix2d& R, double ahead_time, FixGate& gate,
                            const GridCellEstimate& mirror, double open_gap_variance = 0.0);

  /// Nominal position (m, ENU).
  Eigen::Vector2d position(const GridCellEstimate& mirror) const { return own_ ? own_->position() : mirror.position(); }
  /// Before the alignment, after the first fix: with the unknown rotation of the travel since the
  /// last fix (eq. 104).
  Eigen::Matrix2d position_covariance() const {
    return P_.topLeftCorner<2, 2>() + Eigen::Matrix2d::Identity() * (travel_ * travel_);
  }
  /// The start is done (always true with align = false).
  bool aligned() const { return aligned_; }
  /// Times the fusion aligned itself at the start (0 or 1).
  int alignments() const { return alignments_; }
  /// The random walk of psi_o in use (rad/sqrt(s)).
  double heading_offset_random_walk() const { return std::sqrt(q_psi_); }
  double heading_offset() const { return heading_offset_; }
  double heading_offset_var() const { return P_(2, 2); }
  double dvl_scale() const { return scale_; }
  double dvl_scale_var() const { return P_(3, 3); }
  const Matrix4d& covariance() const { return P_; }
  /// The corrected world velocity of the last interval (m/s), for motion compensation.
  const Eigen::Vector2d& velocity() const { return velocity_; }
  void stop() {
    velocity_.setZero();
    raw_velocity_.setZero();
  }
  bool has_own_network() const { return own_.has_value(); }
  const GridCellEstimate* own() const { return own_ ? &*own_ : nullptr; }

  /// History recorder (off by default; off, it costs one test per step): every prediction and
  /// update from here on is appended to history().  A copy of the fusion (a checkpoint) copies it.
  void record_history(bool on) { recording_ = on; }
  bool recording_history() const { return recording_; }
  const std::vector<FusionHistoryStep>& history() const { return history_; }
  /// Stamps the steps recorded since the last call with t (s).
  void stamp_history(double t) {
    for (std::size_t i = history_.size(); i-- > stamped_;) history_[i].t = t;
    stamped_ = history_.size();
  }

 private:
  /// Appends a step (when recording) with the state as it is now; position: the nominal's.
  void record(FusionHistoryStep::Kind kind, const Eigen::Vector2d& position, const Matrix4d& F, const Matrix4d& Q) {
    if (!recording_) return;
    FusionHistoryStep step;
    step.kind = kind;
    step.F = F, step.Q = Q, step.P = P_;
    step.x << position, heading_offset_, scale_;
    history_.push_back(step);
  }
  struct Pair {  // a fix before the alignment, with the dead-reckoned track at its time
    Eigen::Vector2d q, z;
    Eigen::Matrix2d R;
  };
  struct Matching {  // one fix's covariance matching equation a q = b (eq. 109)
    double a, b;
  };
  void try_alignment();
  void match_innovation(const Eigen::Vector2d& y, const Eigen::Matrix2d& S, double gate2);

  FusionParams params_;
  std::optional<GridCellEstimate> own_;
  Matrix4d P_;
  double heading_offset_ = 0.0, scale_ = 0.0;
  Eigen::Vector2d velocity_ = Eigen::Vector2d::Zero();
  int held_intervals_ = 0;  // intervals the current DVL sample has been held over
  bool recording_ = false;
  std::vector<FusionHistoryStep> history_;
  std::size_t stamped_ = 0;  // history_[0, stamped_) carry their time
  bool aligned_ = true;
  int alignments_ = 0;
  Eigen::Vector2d raw_ = Eigen::Vector2d::Zero();           // uncorrected dead reckoning (m)
  Eigen::Vector2d raw_velocity_ = Eigen::Vector2d::Zero();  // its last interval's velocity (m/s)
  double travel_ = 0.0;  // m travelled since the last fix before the alignment (after the first)
  std::vector<Pair> pairs_;
  Matrix4d M_ = Matrix4d::Zero();  // d P / d q_psi (eq. 109)
  double q_psi_ = 0.0;             // rad^2/s in use
  std::deque<Matching> matching_;
};

}  // namespace gridnav
