// EKF baseline (planar robot_localization omnidirectional model); see gridnav/ekf.hpp.
#include "gridnav/ekf.hpp"

#include "format.hpp"
#include "gridnav/constants.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gridnav {

namespace {

using detail::fmt;
using detail::kExactDigits;  // messages print numbers that read back as the same double

constexpr double kTwoPi = 2.0 * kPi;

// Asymmetry tolerated in a covariance, relative to its largest entry (rounding in whatever
// rotated or averaged it); the matrix is symmetrised afterwards.
constexpr double kSymmetryTolerance = 1e-9;
// Negative eigenvalue tolerated, relative to the largest variance (rounding).
constexpr double kPsdTolerance = 1e-10;

std::invalid_argument bad(const char* where, const std::string& what) {
  return std::invalid_argument(std::string(where) + ": " + what);
}

// Checks that m is a finite, symmetric positive semidefinite covariance and returns it
// symmetrised. `name` is the argument as the caller knows it.
template <int N>
Eigen::Matrix<double, N, N> checked_covariance(const Eigen::Matrix<double, N, N>& m, const char* where,
                                               const char* name) {
  if (!m.allFinite()) {
    throw bad(where, std::string(name) + " must be finite, got " + fmt(m, kExactDigits));
  }
  for (int i = 0; i < N; ++i) {
    if (m(i, i) < 0.0) {
      throw bad(where, std::string(name) + "[" + std::to_string(i) + ", " + std::to_string(i) +
                           "] = " + fmt(m(i, i), kExactDigits) + " is a variance and must be >= 0");
    }
  }
  const double scale = m.cwiseAbs().maxCoeff();
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > kSymmetryTolerance * scale) {
    throw bad(where, std::string(name) + " must be symmetric, got " + fmt(m, kExactDigits));
  }
  const Eigen::Matrix<double, N, N> sym = 0.5 * (m + m.transpose());
  // PSD up to rounding <=> sym + tol * max_diag * I admits a Cholesky factorisation (for a PSD
  // matrix the largest eigenvalue is at most N * max_diag, so the tolerance is relative).
  const double max_diag = sym.diagonal().maxCoeff();
  const bool psd = max_diag > 0.0 ? Eigen::LLT<Eigen::Matrix<double, N, N>>(
                                        sym + (kPsdTolerance * max_diag) * Eigen::Matrix<double, N, N>::Identity())
                                            .info() == Eigen::Success
                                  : sym.isZero(0.0);  // zero diagonal: PSD only if all zero
  if (!psd) {
    throw bad(where, std::string(name) + " must be positive semidefinite, got " + fmt(m, kExactDigits));
  }
  return sym;
}

void check_variance(double var, const char* where, const char* name, const char* units) {
  if (!std::isfinite(var) || var < 0.0) {
    throw bad(where,
              std::string(name) + " must be a finite variance >= 0 (" + units + "), got " + fmt(var, kExactDigits));
  }
}

void check_threshold(double v, const char* name) {
  if (std::isnan(v) || v <= 0.0) {
    throw std::invalid_argument(std::string("EkfParams: ") + name +
                                " must be > 0 (standard deviations; inf disables the gate), got " +
                                fmt(v, kExactDigits));
  }
}

std::size_t kind_index(EkfMeasurementKind kind) {
  const int k = static_cast<int>(kind);
  if (k < 0 || k > 3) throw std::invalid_argument("unknown EkfMeasurementKind " + std::to_string(k));
  return static_cast<std::size_t>(k);
}

const char* kind_name(int k) {
  switch (k) {
    case 0:
      return "dvl";
    case 1:
      return "yaw";
    case 2:
      return "yaw_rate";
    case 3:
      return "position";
    default:
      return "?";
  }
}

// Raises measurement variances below Ekf::kMinMeasurementVariance to it, as robot_localization
// does for the diagonal. A correlated 2x2 covariance is floored in its principal axes instead, so
// that a singular (perfectly correlated) DVL covariance cannot make S or the updated P singular.
Eigen::Matrix<double, 1, 1> floored_covariance(const Eigen::Matrix<double, 1, 1>& r) {
  return Eigen::Matrix<double, 1, 1>(std::max(r(0, 0), Ekf::kMinMeasurementVariance));
}

Eigen::Matrix2d floored_covariance(const Eigen::Matrix2d& r) {
  Eigen::Matrix2d out = r;
  if (r(0, 1) == 0.0) {
    for (int i = 0; i < 2; ++i) out(i, i) = std::max(r(i, i), Ekf::kMinMeasurementVariance);
    return out;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig;
  eig.computeDirect(r);
  if (eig.eigenvalues().minCoeff() >= Ekf::kMinMeasurementVariance) return out;
  const Eigen::Vector2d lambda = eig.eigenvalues().cwiseMax(Ekf::kMinMeasurementVariance);
  out = eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
  return 0.5 * (out + out.transpose());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Parameters

Matrix6d EkfParams::default_process_noise_covariance() {
  Vector6d d;
  d << 0.05, 0.05, 0.06, 0.025, 0.025, 0.02;
  return d.asDiagonal();
}

Matrix6d EkfParams::default_initial_estimate_covariance() { return Matrix6d::Identity() * 1e-9; }

EkfParams::EkfParams()
    : process_noise_covariance(default_process_noise_covariance()),
      initial_estimate_covariance(default_initial_estimate_covariance()) {}

void EkfParams::validate() const {
  checked_covariance<6>(process_noise_covariance, "EkfParams", "process_noise_covariance");
  checked_covariance<6>(initial_estimate_covariance, "EkfParams", "initial_estimate_covariance");
  // Upper bounds: beyond them the covariance overflows or swamps every measurement, and the
  // filter silently ignores its inputs.
  for (int i = 0; i < 6; ++i) {
    if (process_noise_covariance(i, i) > kMaxProcessNoise)
      throw bad("EkfParams", "process_noise_covariance[" + std::to_string(i) + ", " + std::to_string(i) +
                                 "] = " + fmt(process_noise_covariance(i, i), kExactDigits) +
                                 " must be <= " + fmt(kMaxProcessNoise) + " (state units^2 per s)");
    if (initial_estimate_covariance(i, i) > kMaxInitialCovariance)
      throw bad("EkfParams", "initial_estimate_covariance[" + std::to_string(i) + ", " + std::to_string(i) +
                                 "] = " + fmt(initial_estimate_covariance(i, i), kExactDigits) +
                                 " must be <= " + fmt(kMaxInitialCovariance) + " (state units^2)");
  }
  if (initial_state && !initial_state->allFinite()) {
    throw std::invalid_argument("EkfParams: initial_state must be finite, got " +
                                fmt(initial_state->transpose(), kExactDigits));
  }
  check_threshold(dvl_rejection_threshold, "dvl_rejection_threshold");
  check_threshold(yaw_rejection_threshold, "yaw_rejection_threshold");
  check_threshold(yaw_rate_rejection_threshold, "yaw_rate_rejection_threshold");
  check_threshold(position_rejection_threshold, "position_rejection_threshold");
}

// ---------------------------------------------------------------------------------------------
// Model

double Ekf::wrap_angle(double angle) {
  // remainder() is exact and lands in [-pi, pi]; move the -pi end to +pi.
  double w = std::remainder(angle, kTwoPi);
  if (w <= -kPi) w += kTwoPi;
  return w;
}

Vector6d Ekf::transition(const Vector6d& x, double dt) {
  const double c = std::cos(x(kEkfYaw));
  const double s = std::sin(x(kEkfYaw));
  Vector6d out = x;
  out(kEkfX) += (x(kEkfVx) * c - x(kEkfVy) * s) * dt;
  out(kEkfY) += (x(kEkfVx) * s + x(kEkfVy) * c) * dt;
  out(kEkfYaw) = wrap_angle(x(kEkfYaw) + x(kEkfVyaw) * dt);
  return out;
}

Matrix6d Ekf::transition_jacobian(const Vector6d& x, double dt) {
  const double c = std::cos(x(kEkfYaw));
  const double s = std::sin(x(kEkfYaw));
  const double u = x(kEkfVx);
  const double v = x(kEkfVy);
  Matrix6d F = Matrix6d::Identity();
  F(kEkfX, kEkfYaw) = (-u * s - v * c) * dt;
  F(kEkfX, kEkfVx) = c * dt;
  F(kEkfX, kEkfVy) = -s * dt;
  F(kEkfY, kEkfYaw) = (u * c - v * s) * dt;
  F(kEkfY, kEkfVx) = s * dt;
  F(kEkfY, kEkfVy) = c * dt;
  F(kEkfYaw, kEkfVyaw) = dt;
  return F;
}

void Ekf::predict_into(double dt, const Matrix6d& Q, Vector6d& x, Matrix6d& P) {
  if (dt == 0.0) return;
  const Matrix6d F = transition_jacobian(x, dt);
  const Vector6d x_new = transition(x, dt);
  // F P F^T with F = I plus the entries of rows x, y and yaw (see transition_jacobian): row
  // operations give A = F P, column operations A F^T; a tenth of the dense product's work.
  Matrix6d A = P;
  A.row(kEkfX) +=
      F(kEkfX, kEkfYaw) * P.row(kEkfYaw) + F(kEkfX, kEkfVx) * P.row(kEkfVx) + F(kEkfX, kEkfVy) * P.row(kEkfVy);
  A.row(kEkfY) +=
      F(kEkfY, kEkfYaw) * P.row(kEkfYaw) + F(kEkfY, kEkfVx) * P.row(kEkfVx) + F(kEkfY, kEkfVy) * P.row(kEkfVy);
  A.row(kEkfYaw) += F(kEkfYaw, kEkfVyaw) * P.row(kEkfVyaw);
  Matrix6d P_new = A;
  P_new.col(kEkfX) +=
      F(kEkfX, kEkfYaw) * A.col(kEkfYaw) + F(kEkfX, kEkfVx) * A.col(kEkfVx) + F(kEkfX, kEkfVy) * A.col(kEkfVy);
  P_new.col(kEkfY) +=
      F(kEkfY, kEkfYaw) * A.col(kEkfYaw) + F(kEkfY, kEkfVx) * A.col(kEkfVx) + F(kEkfY, kEkfVy) * A.col(kEkfVy);
  P_new.col(kEkfYaw) += F(kEkfYaw, kEkfVyaw) * A.col(kEkfVyaw);
  P_new.noalias() += dt * Q;
  P_new = 0.5 * (P_new + P_new.transpose()).eval();
  if (!x_new.allFinite() || !P_new.allFinite()) {
    throw std::runtime_error("Ekf: prediction over dt = " + fmt(dt, kExactDigits) + " s overflows (state " +
                             fmt(x.transpose(), kExactDigits) + ")");
  }
  x = x_new;
  P = P_new;
}

// ---------------------------------------------------------------------------------------------
// Filter

Ekf::Ekf(const EkfParams& params) : params_(params) {
  params_.validate();
  params_.process_noise_covariance =
      0.5 * (params_.process_noise_covariance + params_.process_noise_covariance.transpose()).eval();
  params_.initial_estimate_covariance =
      0.5 * (params_.initial_estimate_covariance + params_.initial_estimate_covariance.transpose()).eval();
  if (params_.initial_state) (*params_.initial_state)(kEkfYaw) = wrap_angle((*params_.initial_state)(kEkfYaw));
  clear();
}

void Ekf::clear() {
  x_ = params_.initial_state.value_or(Vector6d::Zero());
  P_ = params_.initial_estimate_covariance;
  t_ = std::numeric_limits<double>::quiet_NaN();
  initialized_ = false;
  accepted_.fill(0);
  rejected_.fill(0);
}

void Ekf::reset(double t) { reset(t, params_.initial_state.value_or(Vector6d::Zero())); }

void Ekf::reset(double t, const Vector6d& x0) {
  if (!std::isfinite(t)) throw bad("reset", "t must be finite (s), got " + fmt(t, kExactDigits));
  if (!x0.allFinite()) {
    throw bad("reset", "state must be finite, got " + fmt(x0.transpose(), kExactDigits));
  }
  x_ = x0;
  x_(kEkfYaw) = wrap_angle(x0(kEkfYaw));
  P_ = params_.initial_estimate_covariance;
  t_ = t;
  initialized_ = true;
}

void Ekf::check_time(const char* where, double t) const {
  if (!std::isfinite(t)) throw bad(where, "t must be finite (s), got " + fmt(t, kExactDigits));
  if (initialized_ && t < t_) {
    throw bad(where, "t = " + fmt(t, kExactDigits) + " s is earlier than the filter time " + fmt(t_, kExactDigits) +
                         " s; measurements must be given in time order (equal times are allowed)");
  }
}

void Ekf::predict(double t) {
  if (!initialized_) {
    throw std::logic_error("predict: the filter is not initialised; call reset(t, state) or give it a measurement");
  }
  check_time("predict", t);
  predict_into(t - t_, params_.process_noise_covariance, x_, P_);
  t_ = t;
}

void Ekf::restart_motion(double t, double yaw, double yaw_var, const Eigen::Matrix2d& added_position_cov,
                         double velocity_var) {
  constexpr const char* where = "restart_motion";
  if (!initialized_) throw std::logic_error("restart_motion: the filter is not initialised");
  check_time(where, t);
  if (!std::isfinite(yaw)) throw bad(where, "yaw must be finite (rad, world ENU), got " + fmt(yaw, kExactDigits));
  check_variance(yaw_var, where, "yaw_var", "rad^2");
  check_variance(velocity_var, where, "velocity_var", "(m/s)^2");
  const Eigen::Matrix2d added = checked_covariance<2>(added_position_cov, where, "added_position_cov");
  Matrix6d P = Matrix6d::Zero();
  P.topLeftCorner<2, 2>() = P_.topLeftCorner<2, 2>() + added;
  P(kEkfYaw, kEkfYaw) = yaw_var;
  P(kEkfVx, kEkfVx) = P(kEkfVy, kEkfVy) = velocity_var;
  P(kEkfVyaw, kEkfVyaw) = P_(kEkfVyaw, kEkfVyaw) + params_.process_noise_covariance(kEkfVyaw, kEkfVyaw) * (t - t_);
  if (!P.allFinite()) throw std::runtime_error("restart_motion: the grown covariance overflows");
  x_(kEkfYaw) = wrap_angle(yaw);
  x_(kEkfVx) = x_(kEkfVy) = x_(kEkfVyaw) = 0.0;
  P_ = P;
  t_ = t;
}

template <int M>
bool Ekf::apply_update(const char* where, double t, const std::array<int, M>& indices,
                       const Eigen::Matrix<double, M, 1>& z, const Eigen::Matrix<double, M, M>& R_in, double threshold,
                       EkfMeasurementKind kind) {
  using VecM = Eigen::Matrix<double, M, 1>;
  using MatM = Eigen::Matrix<double, M, M>;
  const std::size_t k = kind_index(kind);

  const MatM R = floored_covariance(R_in);

  if (!initialized_ && !params_.initial_state) {
    // robot_localization's first-measurement initialisation (see header).
    Vector6d x = Vector6d::Zero();
    Matrix6d P = params_.initial_estimate_covariance;
    for (int i = 0; i < M; ++i) {
      x(indices[i]) = z(i);
      P.row(indices[i]).setZero();
      P.col(indices[i]).setZero();
    }
    for (int i = 0; i < M; ++i)
      for (int j = 0; j < M; ++j) P(indices[i], indices[j]) = R(i, j);
    x(kEkfYaw) = wrap_angle(x(kEkfYaw));
    x_ = x;
    P_ = P;
    t_ = t;
    initialized_ = true;
    ++accepted_[k];
    return true;
  }

  // Work on copies so that a failure leaves the filter as it was.
  // Uninitialised here means initial_state is set: start from it at t (no prediction).
  Vector6d x = initialized_ ? x_ : *params_.initial_state;
  Matrix6d P = initialized_ ? P_ : params_.initial_estimate_covariance;
  if (initialized_) predict_into(t - t_, params_.process_noise_covariance, x, P);

  VecM y;
  MatM S;
  Eigen::Matrix<double, 6, M> PHt;
  for (int i = 0; i < M; ++i) {
    y(i) = z(i) - x(indices[i]);
    if (indices[i] == kEkfYaw) y(i) = wrap_angle(y(i));
    PHt.col(i) = P.col(indices[i]);
    for (int j = 0; j < M; ++j) S(i, j) = P(indices[i], indices[j]) + R(i, j);
  }
  const Eigen::LLT<MatM> llt(S);
  if (llt.info() != Eigen::Success || !S.allFinite()) {
    throw std::runtime_error(std::string(where) +
                             ": innovation covariance H P H^T + R is not positive definite: " + fmt(S, kExactDigits));
  }
  // S is 1 x 1 or 2 x 2: its closed-form inverse is exact enough once the factorization has shown
  // it positive definite, and far cheaper than the general triangular solves.
  const MatM S_inv = S.inverse();
  const double d2 = y.dot(S_inv * y);
  if (!std::isfinite(d2)) {
    throw std::runtime_error(std::string(where) + ": Mahalanobis distance overflows (innovation " +
                             fmt(y.transpose(), kExactDigits) + ")");
  }

  bool accepted = d2 < threshold * threshold;  // robot_localization: reject if d^2 >= n_sigma^2
  if (accepted) {
    const Eigen::Matrix<double, 6, M> K = PHt * S_inv;
    x.noalias() += K * y;
    x(kEkfYaw) = wrap_angle(x(kEkfYaw));
    // Joseph form (I - K H) P (I - K H)^T + K R K^T, with H selecting the measured entries:
    // Y = (I - K H) P = P - K (rows of P), then Y (I - K H)^T = Y - (columns of Y) K^T.
    Matrix6d Y = P;
    for (int i = 0; i < M; ++i) Y.noalias() -= K.col(i) * P.row(indices[i]);
    Matrix6d P_new = Y;
    for (int i = 0; i < M; ++i) P_new.noalias() -= Y.col(indices[i]) * K.col(i).transpose();
    P_new.noalias() += K * R * K.transpose();
    P = 0.5 * (P_new + P_new.transpose());
    if (!x.allFinite() || !P.allFinite()) {
      throw std::runtime_error(std::string(where) + ": update overflows (innovation " +
                               fmt(y.transpose(), kExactDigits) + ")");
    }
  }

  x_ = x;
  P_ = P;
  t_ = t;
  initialized_ = true;
  ++(accepted ? accepted_ : rejected_)[k];
  return accepted;
}

bool Ekf::update_body_velocity(double t, const Eigen::Vector2d& v_body, const Eigen::Matrix2d& cov) {
  constexpr const char* where = "update_body_velocity";
  check_time(where, t);
  if (!v_body.allFinite()) {
    throw bad(where, "v_body must be finite (m/s, body FLU), got " + fmt(v_body.transpose(), kExactDigits));
  }
  const Eigen::Matrix2d R = checked_covariance<2>(cov, where, "cov");
  return apply_update<2>(where, t, {kEkfVx, kEkfVy}, v_body, R, params_.dvl_rejection_threshold,
                         EkfMeasurementKind::kBodyVelocity);
}

bool Ekf::update_yaw(double t, double yaw, double var) {
  constexpr const char* where = "update_yaw";
  check_time(where, t);
  if (!std::isfinite(yaw)) {
    throw bad(where, "yaw must be finite (rad, world ENU), got " + fmt(yaw, kExactDigits));
  }
  check_variance(var, where, "var", "rad^2");
  return apply_update<1>(where, t, {kEkfYaw}, Eigen::Matrix<double, 1, 1>(wrap_angle(yaw)),
                         Eigen::Matrix<double, 1, 1>(var), params_.yaw_rejection_threshold, EkfMeasurementKind::kYaw);
}

bool Ekf::update_yaw_rate(double t, double rate, double var) {
  constexpr const char* where = "update_yaw_rate";
  check_time(where, t);
  if (!std::isfinite(rate)) {
    throw bad(where, "rate must be finite (rad/s), got " + fmt(rate, kExactDigits));
  }
  check_variance(var, where, "var", "(rad/s)^2");
  return apply_update<1>(where, t, {kEkfVyaw}, Eigen::Matrix<double, 1, 1>(rate), Eigen::Matrix<double, 1, 1>(var),
                         params_.yaw_rate_rejection_threshold, EkfMeasurementKind::kYawRate);
}

bool Ekf::update_position(double t, const Eigen::Vector2d& xy, const Eigen::Matrix2d& cov) {
  constexpr const char* where = "update_position";
  check_time(where, t);
  if (!xy.allFinite()) throw bad(where, "xy must be finite (m, world ENU), got " + fmt(xy.transpose(), kExactDigits));
  const Eigen::Matrix2d R = checked_covariance<2>(cov, where, "cov");
  return apply_update<2>(where, t, {kEkfX, kEkfY}, xy, R, params_.position_rejection_threshold,
                         EkfMeasurementKind::kPosition);
}

void Ekf::reset_position(const Eigen::Vector2d& xy, const Eigen::Matrix2d& cov) {
  constexpr const char* where = "reset_position";
  if (!initialized_) throw std::logic_error("reset_position: the filter is not initialised");
  if (!xy.allFinite()) throw bad(where, "xy must be finite (m, world ENU), got " + fmt(xy.transpose(), kExactDigits));
  const Eigen::Matrix2d R = checked_covariance<2>(cov, where, "cov");
  x_.head<2>() = xy;
  P_.topRows<2>().setZero();
  P_.leftCols<2>().setZero();
  P_.topLeftCorner<2, 2>() = R;
}

void Ekf::zero_velocity(double velocity_var) {
  check_variance(velocity_var, "zero_velocity", "velocity_var", "(m/s)^2");
  for (int i : {static_cast<int>(kEkfVx), static_cast<int>(kEkfVy), static_cast<int>(kEkfVyaw)}) {
    const double keep = P_(i, i);
    x_(i) = 0.0;
    P_.row(i).setZero();
    P_.col(i).setZero();
    P_(i, i) = i == kEkfVyaw ? keep : velocity_var;
  }
}

EkfBatchStates Ekf::run(const Eigen::Ref<const Eigen::VectorXd>& times, const Eigen::Ref<const EkfBatchKinds>& kinds,
                        const Eigen::Ref<const EkfBatchValues>& values,
                        const Eigen::Ref<const EkfBatchVariances>& variances, EkfBatchCovariances* covariances_out) {
  const Eigen::Index n = times.size();
  auto rows_must_match = [n](const char* name, Eigen::Index rows) {
    if (rows != n) {
      throw std::invalid_argument("run: " + std::string(name) + " has " + std::to_string(rows) +
                                  " rows but times has " + std::to_string(n));
    }
  };
  rows_must_match("kinds", kinds.size());
  rows_must_match("values", values.rows());
  rows_must_match("variances", variances.rows());

  Ekf work(*this);
  EkfBatchStates states(n, 6);
  if (covariances_out) covariances_out->resize(n, 36);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int kind = kinds(i);
    try {
      switch (kind) {
        case 0: {
          Eigen::Matrix2d cov;
          cov << variances(i, 0), variances(i, 1), variances(i, 1), variances(i, 2);
          work.update_body_velocity(times(i), values.row(i).transpose(), cov);
          break;
        }
        case 1:
          work.update_yaw(times(i), values(i, 0), variances(i, 0));
          break;
        case 2:
          work.update_yaw_rate(times(i), values(i, 0), variances(i, 0));
          break;
        case 3: {
          Eigen::Matrix2d cov;
          cov << variances(i, 0), variances(i, 1), variances(i, 1), variances(i, 2);
          work.update_position(times(i), values.row(i).transpose(), cov);
          break;
        }
        default:
          throw std::invalid_argument("kinds[" + std::to_string(i) + "] = " + std::to_string(kind) +
                                      " is not one of 0 (dvl), 1 (yaw), 2 (yaw_rate), 3 (position)");
      }
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("run: row " + std::to_string(i) + " (kind " + kind_name(kind) + ", times[" +
                                  std::to_string(i) + "] = " + fmt(times(i), kExactDigits) + "): " + e.what());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error("run: row " + std::to_string(i) + " (kind " + kind_name(kind) + "): " + e.what());
    }
    states.row(i) = work.x_.transpose();
    if (covariances_out) {
      Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>>(covariances_out->row(i).data()) = work.P_;
    }
  }
  *this = work;
  return states;
}

std::size_t Ekf::accepted_count(EkfMeasurementKind kind) const { return accepted_[kind_index(kind)]; }

std::size_t Ekf::rejected_count(EkfMeasurementKind kind) const { return rejected_[kind_index(kind)]; }

}  // namespace gridnav
