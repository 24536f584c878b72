// The EKF's structured products (sparse F P F^T, Joseph form by rank-M updates, closed-form
// S^-1) against the dense textbook formulas they replace.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "gridnav/ekf.hpp"

namespace {

using gridnav::Ekf;
using gridnav::Matrix6d;
using gridnav::Vector6d;

Matrix6d random_covariance(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix6d A;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) A(i, j) = n(rng);
  return A * A.transpose() * 0.1 + Matrix6d::Identity() * 1e-3;
}

Vector6d random_state(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector6d x;
  for (int i = 0; i < 6; ++i) x(i) = n(rng);
  return x;
}

double relative_error(const Matrix6d& got, const Matrix6d& want) {
  return (got - want).cwiseAbs().maxCoeff() / want.cwiseAbs().maxCoeff();
}

TEST(EkfStructured, PredictionEqualsDenseFPFt) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    gridnav::EkfParams params;
    params.initial_estimate_covariance = random_covariance(rng);
    params.process_noise_covariance = random_covariance(rng);
    Ekf ekf(params);
    const Vector6d x0 = random_state(rng);
    ekf.reset(1.0, x0);
    const double dt = 0.05 + 0.3 * trial / 50.0;
    ekf.predict(1.0 + dt);
    const Matrix6d F = Ekf::transition_jacobian(x0, dt);
    const Matrix6d want = F * params.initial_estimate_covariance * F.transpose() + dt * params.process_noise_covariance;
    EXPECT_LT(relative_error(ekf.covariance(), 0.5 * (want + want.transpose())), 1e-14) << trial;
    EXPECT_LT((ekf.state() - Ekf::transition(x0, dt)).cwiseAbs().maxCoeff(), 1e-15);
  }
}

// Dense Joseph-form update of the entries `idx` with measurement z, covariance R.
template <int M>
void dense_update(Vector6d& x, Matrix6d& P, const std::array<int, M>& idx, const Eigen::Matrix<double, M, 1>& z,
                  const Eigen::Matrix<double, M, M>& R) {
  Eigen::Matrix<double, M, 6> H = Eigen::Matrix<double, M, 6>::Zero();
  for (int i = 0; i < M; ++i) H(i, idx[i]) = 1.0;
  const Eigen::Matrix<double, M, M> S = H * P * H.transpose() + R;
  const Eigen::Matrix<double, 6, M> K = P * H.transpose() * S.inverse();
  Eigen::Matrix<double, M, 1> y = z - H * x;
  x += K * y;
  x(gridnav::kEkfYaw) = Ekf::wrap_angle(x(gridnav::kEkfYaw));  // as the filter keeps it
  const Matrix6d A = Matrix6d::Identity() - K * H;
  P = A * P * A.transpose() + K * R * K.transpose();
  P = 0.5 * (P + P.transpose()).eval();
}

TEST(EkfStructured, UpdatesEqualTheDenseJosephForm) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    gridnav::EkfParams params;
    params.initial_estimate_covariance = random_covariance(rng);
    Vector6d x0 = random_state(rng);
    x0(gridnav::kEkfYaw) = 0.3;  // away from the wrap, so the innovation needs no wrapping
    // Velocity (2 x 2) update.
    {
      Ekf ekf(params);
      ekf.reset(2.0, x0);
      Eigen::Matrix2d R;
      R << 0.02, 0.005, 0.005, 0.03;
      const Eigen::Vector2d z(0.4, -0.1);
      ASSERT_TRUE(ekf.update_body_velocity(2.0, z, R));
      Vector6d x = x0;
      Matrix6d P = params.initial_estimate_covariance;
      dense_update<2>(x, P, {gridnav::kEkfVx, gridnav::kEkfVy}, z, R);
      EXPECT_LT((ekf.state() - x).cwiseAbs().maxCoeff(), 1e-13) << trial;
      EXPECT_LT(relative_error(ekf.covariance(), P), 1e-12) << trial;
    }
    // Yaw-rate (1 x 1) update.
    {
      Ekf ekf(params);
      ekf.reset(2.0, x0);
      ASSERT_TRUE(ekf.update_yaw_rate(2.0, 0.05, 1e-4));
      Vector6d x = x0;
      Matrix6d P = params.initial_estimate_covariance;
      dense_update<1>(x, P, {gridnav::kEkfVyaw}, Eigen::Matrix<double, 1, 1>(0.05), Eigen::Matrix<double, 1, 1>(1e-4));
      EXPECT_LT((ekf.state() - x).cwiseAbs().maxCoeff(), 1e-13) << trial;
      EXPECT_LT(relative_error(ekf.covariance(), P), 1e-12) << trial;
    }
  }
}

}  // namespace
