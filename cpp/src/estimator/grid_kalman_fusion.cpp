// See gridnav/estimator/grid_kalman_fusion.hpp.
#include "gridnav/estimator/grid_kalman_fusion.hpp"

#include <cmath>

#include <Eigen/LU>

namespace gridnav {

namespace {
Eigen::Matrix2d rotation(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix2d R;
  R << c, -s, s, c;
  return R;
}
const Eigen::Matrix2d kJ = (Eigen::Matrix2d() << 0.0, -1.0, 1.0, 0.0).finished();  // d R / d angle = J R
}  // namespace

GridKalmanFusion::GridKalmanFusion(const FusionParams& params) : params_(params) {
  P_.setZero();
  P_(0, 0) = P_(1, 1) = params.initial_position_std * params.initial_position_std;
  P_(2, 2) = params.heading_offset_std * params.heading_offset_std;
  P_(3, 3) = params.dvl_scale_std * params.dvl_scale_std;
}

void GridKalmanFusion::apply(const VelocityInterval& iv, double heading_var, GridCellEstimate& mirror) {
  const Eigen::Matrix2d R_offset = rotation(heading_offset_);
  const Eigen::Vector2d d_measured = iv.dt * iv.v_world;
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
  Q(2, 2) = params_.heading_offset_random_walk * params_.heading_offset_random_walk * iv.dt;
  Q(3, 3) = params_.dvl_scale_random_walk * params_.dvl_scale_random_walk * iv.dt;
  const Matrix4d P_new = (F * P_).eval() * F.transpose() + Q;
  P_ = 0.5 * (P_new + P_new.transpose());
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

FixGate::Result GridKalmanFusion::apply_fix(const Eigen::Vector2d& z, const Eigen::Matrix2d& R, double ahead_time,
                                            FixGate& gate, const GridCellEstimate& mirror, double open_gap_variance) {
  if (!own_) own_.emplace(mirror);        // from here on the fusion moves its own bump
  add_unknown_motion(open_gap_variance);  // the caller restarts the gap's growth at this fix
  const Eigen::Vector2d y = z - (own_->position() + ahead_time * velocity_);
  const Eigen::Matrix2d S = P_.topLeftCorner<2, 2>() + R;
  const FixGate::Result result = gate.decide(y, S, R);
  if (result.decision == FixDecision::kAccepted) {
    // H = [I 0 0]: K = P H^T S^-1, Joseph form.
    const Eigen::Matrix<double, 4, 2> PHt = P_.leftCols<2>();
    const Eigen::Matrix<double, 4, 2> K = PHt * S.inverse();
    const Vector4d delta = K * y;
    Matrix4d A = Matrix4d::Identity();
    A.leftCols<2>() -= K;
    const Matrix4d P_new = (A * P_).eval() * A.transpose() + (K * R).eval() * K.transpose();
    P_ = 0.5 * (P_new + P_new.transpose());
    own_->move(delta.head<2>());  // every module, not only the finest
    heading_offset_ += delta(2);
    scale_ += delta(3);
    // The error state is reset to zero; its covariance is kept (the reset's Jacobian is ~I).
    record(FusionHistoryStep::Kind::kUpdate, own_->position(), Matrix4d::Identity(), Matrix4d::Zero());
  } else if (result.decision == FixDecision::kRecovered) {
    own_->move(y);
    P_.topRows<2>().setZero();
    P_.leftCols<2>().setZero();
    P_.topLeftCorner<2, 2>() = R;
    record(FusionHistoryStep::Kind::kUpdate, own_->position(), Matrix4d::Identity(), Matrix4d::Zero());
  }
  return result;
}

}  // namespace gridnav
