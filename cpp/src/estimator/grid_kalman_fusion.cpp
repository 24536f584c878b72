// See gridnav/estimator/grid_kalman_fusion.hpp.
#include "gridnav/estimator/grid_kalman_fusion.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

#include "gridnav/estimator/procrustes.hpp"

namespace gridnav {

namespace {
Eigen::Matrix2d rotation(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}
const Eigen::Matrix2d kJ = (Eigen::Matrix2d() << 0.0, -1.0, 1.0, 0.0).finished();  // d R / d angle = J R
constexpr std::size_t kMatchingWindow = 10;  // fixes in the covariance matching of q_psi (eq. 109)
constexpr std::size_t kMaxPairs = 200;       // fixes kept for the alignment (the newest)
// A re-alignment turns psi_o only by a rotation known better than this (rad).
constexpr double kRealignRotationStd = 30.0 * kPi / 180.0;
}  // namespace

GridKalmanFusion::GridKalmanFusion(const FusionParams& params)
    : params_(params),
      aligned_(!params.align),
      q_psi_(params.heading_offset_random_walk * params.heading_offset_random_walk) {
  P_.setZero();
  P_(0, 0) = P_(1, 1) = params.initial_position_std * params.initial_position_std;
  P_(2, 2) = params.heading_offset_std * params.heading_offset_std;
  P_(3, 3) = params.dvl_scale_std * params.dvl_scale_std;
}

void GridKalmanFusion::apply(const VelocityInterval& iv, double heading_var, GridCellEstimate& mirror) {
  const Eigen::Matrix2d R_offset = rotation(heading_offset_);
  const Eigen::Vector2d d_measured = iv.dt * iv.v_world;
  raw_ += d_measured;
  raw_velocity_ = iv.v_world;
  if (!aligned_ && own_) travel_ += d_measured.norm();
  const Eigen::Vector2d v_nominal = (1.0 + scale_) * (R_offset * iv.v_world);
  const Eigen::Vector2d d_nominal = iv.dt * v_nominal;
  // delta_p += J d_nominal delta_psi + R(psi_o) d_measured delta_s
  Matrix4d F = Matrix4d::Identity();
  F.block<2, 1>(0, 2) = kJ * d_nominal;
  F.block<2, 1>(0, 3) = R_offset * d_measured;
  // White noise of the interval: the DVL sample's (rotated to the world) and the heading's.  A
  // held velocity's error is the same over every interval it is held for: the j-th held interval
  // adds (2 j + 1) dt^2 C, so that after k of them the position variance is (k dt)^2 C, as
  // DeadReckoningCovariance has it (the correlation with the error state is not modelled).
  Eigen::Matrix2d R1;
  R1 << iv.cos1, -iv.sin1, iv.sin1, iv.cos1;
  const Eigen::Matrix2d R_world = (1.0 + scale_) * (R_offset * R1);
  double coherence = 1.0;
  if (iv.kind == VelocityInterval::Kind::kBetweenSamples) {
    held_intervals_ = 0;
  } else {
    ++held_intervals_;
    coherence = 2.0 * held_intervals_ + 1.0;
  }
  const Eigen::Matrix2d R0 = (Eigen::Matrix2d() << iv.cos0, -iv.sin0, iv.sin0, iv.cos0).finished();
  // The heading sensitivity of the nominal displacement: J (1 + s) R(psi_o) (dt/2)(R0 v0 + R1 v1).
  const Eigen::Vector2d g = kJ * ((1.0 + scale_) * (R_offset * ((0.5 * iv.dt) * (R0 * iv.v0_body + R1 * iv.v1_body))));
  Matrix4d Q = Matrix4d::Zero();
  const Eigen::Matrix2d C = iv.kind == VelocityInterval::Kind::kBetweenSamples ? iv.cov1 : iv.cov0;
  Q.topLeftCorner<2, 2>() =
      (coherence * iv.dt * iv.dt) * ((R_world * C).eval() * R_world.transpose()) + (g * g.transpose()) * heading_var;
  Q(2, 2) = q_psi_ * iv.dt;
  Q(3, 3) = params_.dvl_scale_random_walk * params_.dvl_scale_random_walk * iv.dt;
  const Matrix4d P_new = (F * P_).eval() * F.transpose() + Q;
  P_ = 0.5 * (P_new + P_new.transpose());
  if (aligned_) {  // the sensitivity of P to q_psi (eq. 109)
    const Matrix4d M_new = (F * M_).eval() * F.transpose();
    M_ = 0.5 * (M_new + M_new.transpose());
    M_(2, 2) += iv.dt;
  }
  velocity_ = v_nominal;
  if (own_) {
    own_->apply(v_nominal, iv, heading_var);
  }
  // without an own network the nominal is the mirror's, which moved by itself
  record(FusionHistoryStep::Kind::kPredict, position(mirror), F, Q);
}

void GridKalmanFusion::add_unknown_motion(double variance_m2) {
  P_(0, 0) += variance_m2;
  P_(1, 1) += variance_m2;
  if (recording_ && variance_m2 > 0.0 && !history_.empty()) {  // a prediction with F = I (position held)
    Matrix4d Q = Matrix4d::Zero();
    Q(0, 0) = Q(1, 1) = variance_m2;
    record(FusionHistoryStep::Kind::kPredict, history_.back().x.head<2>(), Matrix4d::Identity(), Q);
  }
}

void GridKalmanFusion::match_innovation(const Eigen::Vector2d& y, const Eigen::Matrix2d& S, double gate2) {
  // Covariance matching (eq. 109): E[y^T S^-1 y] = 2 + tr(S^-1 M_pp) (q_true - q_psi).
  if (!(params_.heading_offset_random_walk_max > params_.heading_offset_random_walk)) return;
  const Eigen::Matrix2d S_inv = S.inverse();
  const double a = (S_inv * M_.topLeftCorner<2, 2>()).trace();
  const double eps = std::min(y.dot(S_inv * y), gate2);  // a rejected fix counts as at the gate
  if (!(a > 0.0) || !std::isfinite(a) || !std::isfinite(eps)) return;
  matching_.push_back({a, eps - 2.0 + a * q_psi_});
  if (matching_.size() > kMatchingWindow) matching_.pop_front();
  double aa = 0.0, ab = 0.0;
  for (const Matching& m : matching_) {
    aa += m.a * m.a;
    ab += m.a * m.b;
  }
  const double lo = params_.heading_offset_random_walk * params_.heading_offset_random_walk;
  const double hi = params_.heading_offset_random_walk_max * params_.heading_offset_random_walk_max;
  // The estimate less one standard error (y^T S^-1 y has variance 4): noise alone, clamped at the
  // floor, would otherwise raise q_psi on average.
  if (aa > 0.0) q_psi_ = std::clamp(ab / aa - 2.0 / std::sqrt(aa), lo, hi);
}

void GridKalmanFusion::try_alignment() {
  if (pairs_.size() < 2) return;
  std::vector<Eigen::Vector2d> q, z;
  std::vector<Eigen::Matrix2d> R;
  for (const Pair& p : pairs_) {
    q.push_back(p.q);
    z.push_back(p.z);
    R.push_back(p.R);
  }
  const RigidFit fit = fit_rigid_2d(q, z, R, params_.align_scale);
  if (!fit.ok || !(std::sqrt(fit.covariance(2, 2)) <= params_.align_heading_std)) return;
  // Aligned (eq. 107): psi_o (and s) from the fit, the position from the fitted track, P from the fit.
  const Eigen::Matrix4d C = fit.mapped_covariance(raw_);
  heading_offset_ = fit.angle;
  if (params_.align_scale) scale_ = fit.scale - 1.0;
  own_->move(fit.map(raw_) - own_->position());
  const double scale_var = P_(3, 3);
  P_.setZero();
  P_.topLeftCorner<3, 3>() = C.topLeftCorner<3, 3>();
  P_(3, 3) = params_.align_scale ? C(3, 3) : scale_var;
  if (params_.align_scale) {
    P_.block<3, 1>(0, 3) = C.block<3, 1>(0, 3);
    P_.block<1, 3>(3, 0) = C.block<1, 3>(3, 0);
  }
  velocity_ = (1.0 + scale_) * (rotation(heading_offset_) * raw_velocity_);
  aligned_ = true;
  ++alignments_;
  travel_ = 0.0;
  pairs_.clear();
  M_.setZero();
}

FixGate::Result GridKalmanFusion::apply_fix(const Eigen::Vector2d& z, const Eigen::Matrix2d& R, double ahead_time,
                                            FixGate& gate, const GridCellEstimate& mirror, double open_gap_variance) {
  if (!own_) own_.emplace(mirror);        // from here on the fusion moves its own bump
  add_unknown_motion(open_gap_variance);  // the caller restarts the gap's growth at this fix
  const Eigen::Vector2d x_pred = own_->position() + ahead_time * velocity_;
  const Eigen::Vector2d y = z - x_pred;
  const double gate2 = gate.threshold() * gate.threshold();
  if (!aligned_) {
    // Before the alignment (eq. 104): the position only, with the unknown rotation of the travel.
    const double travel = travel_ + ahead_time * raw_velocity_.norm();
    const Eigen::Matrix2d Ppp = P_.topLeftCorner<2, 2>() + Eigen::Matrix2d::Identity() * (travel * travel);
    const Eigen::Matrix2d S = Ppp + R;
    const FixGate::Result result = gate.decide(y, S, R, x_pred);
    if (result.decision == FixDecision::kRejected) return result;
    Eigen::Matrix2d P_after;
    if (result.decision == FixDecision::kAccepted) {
      const Eigen::Matrix2d K = Ppp * S.inverse();
      const Eigen::Matrix2d I_K = Eigen::Matrix2d::Identity() - K;
      P_after = (I_K * Ppp).eval() * I_K.transpose() + (K * R).eval() * K.transpose();
      own_->move(K * y);
    } else {
      own_->move(result.correction);
      P_after = result.position_cov;
    }
    P_.topRows<2>().setZero();
    P_.leftCols<2>().setZero();
    P_.topLeftCorner<2, 2>() = 0.5 * (P_after + P_after.transpose());
    travel_ = 0.0;
    pairs_.push_back({raw_ + ahead_time * raw_velocity_, z, R});
    if (pairs_.size() > kMaxPairs) pairs_.erase(pairs_.begin());
    try_alignment();
    // The position-only update, or the alignment that replaced the state (eqs. 104-106).
    record(FusionHistoryStep::Kind::kReset, own_->position(), Matrix4d::Identity(), Matrix4d::Zero());
    return result;
  }
  const Eigen::Matrix2d S = P_.topLeftCorner<2, 2>() + R;
  const FixGate::Result result = gate.decide(y, S, R, x_pred);
  if (result.decision != FixDecision::kRecovered) match_innovation(y, S, gate2);
  if (result.decision == FixDecision::kAccepted) {
    // H = [I 0 0]: K = P H^T S^-1, Joseph form.
    const Eigen::Matrix<double, 4, 2> PHt = P_.leftCols<2>();
    const Eigen::Matrix<double, 4, 2> K = PHt * S.inverse();
    const Vector4d delta = K * y;
    Matrix4d A = Matrix4d::Identity();
    A.leftCols<2>() -= K;
    const Matrix4d P_new = (A * P_).eval() * A.transpose() + (K * R).eval() * K.transpose();
    P_ = 0.5 * (P_new + P_new.transpose());
    const Matrix4d M_new = (A * M_).eval() * A.transpose();
    M_ = 0.5 * (M_new + M_new.transpose());
    own_->move(delta.head<2>());  // every module, not only the finest
    heading_offset_ += delta(2);
    scale_ += delta(3);
    // The error state is reset to zero; its covariance is kept (the reset's Jacobian is ~I).
    record(FusionHistoryStep::Kind::kUpdate, own_->position(), Matrix4d::Identity(), Matrix4d::Zero());
  } else if (result.decision == FixDecision::kRecovered) {
    // Re-aligned (eq. 108): the position from the rigid fit of the run, psi_o turned by its rotation.
    own_->move(result.correction);
    P_.topRows<2>().setZero();
    P_.leftCols<2>().setZero();
    P_.topLeftCorner<2, 2>() = result.position_cov;
    if (result.rotated && result.rotation_var < kRealignRotationStd * kRealignRotationStd) {
      heading_offset_ = std::remainder(heading_offset_ + result.rotation, 2.0 * kPi);
      velocity_ = rotation(result.rotation) * velocity_;
      P_.row(2).setZero();
      P_.col(2).setZero();
      P_(2, 2) = result.rotation_var;
    }
    M_.setZero();
    record(FusionHistoryStep::Kind::kReset, own_->position(), Matrix4d::Identity(), Matrix4d::Zero());
  }
  return result;
}

}  // namespace gridnav
