// The fixed-interval RTS smoother against a brute-force batch least-squares solution of a
// linear-Gaussian case, and the fusion's history recorder it runs on.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>

#include "gridnav/estimator/grid_kalman_fusion.hpp"
#include "gridnav/estimator/rts_smoother.hpp"
#include "gridnav/estimator/streaming_estimator.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using gridnav::RtsSmoother;

// x_k+1 = F x_k + w (Q), y_k = H x_k + v (R), x_0 ~ N(m0, P0); a measurement at every k but 3.
struct LinearCase {
  int n = 3, m = 1, N = 9;
  MatrixXd F, Q, H, R, P0;
  VectorXd m0;
  std::vector<VectorXd> y;
  std::vector<bool> measured;
  LinearCase() {
    F = MatrixXd::Identity(n, n);
    F(0, 1) = 0.5, F(1, 2) = 0.5, F(0, 2) = 0.125, F(2, 2) = 0.9;
    Q = MatrixXd::Identity(n, n) * 0.01;
    Q(0, 1) = Q(1, 0) = 0.004;
    H = MatrixXd::Zero(m, n);
    H(0, 0) = 1.0;
    R = MatrixXd::Identity(m, m) * 0.25;
    P0 = MatrixXd::Identity(n, n);
    P0(0, 0) = 2.0;
    m0 = VectorXd::Zero(n);
    m0 << 1.0, -0.5, 0.2;
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int k = 0; k < N; ++k) {
      VectorXd yk(m);
      yk(0) = 0.3 * k + g(rng);
      y.push_back(yk);
      measured.push_back(k != 3);
    }
  }
};

TEST(RtsSmoother, EqualsBatchLeastSquaresOnALinearGaussianCase) {
  const LinearCase c;
  const int n = c.n, N = c.N;
  // Forward Kalman filter, recorded into the smoother.
  RtsSmoother smoother(n);
  VectorXd x = c.m0;
  MatrixXd P = c.P0;
  for (int k = 0; k < N; ++k) {
    VectorXd x_pred = x;
    MatrixXd P_pred = P;
    if (k > 0) {
      x_pred = c.F * x;
      P_pred = c.F * P * c.F.transpose() + c.Q;
    }
    x = x_pred, P = P_pred;
    if (c.measured[static_cast<std::size_t>(k)]) {
      const MatrixXd S = c.H * P * c.H.transpose() + c.R;
      const MatrixXd K = P * c.H.transpose() * S.inverse();
      x = x + K * (c.y[static_cast<std::size_t>(k)] - c.H * x);
      P = (MatrixXd::Identity(n, n) - K * c.H) * P;
    }
    if (k == 0)
      smoother.start(x, P);
    else
      smoother.push(c.F, x_pred, P_pred, x, P);
  }
  smoother.smooth();
  ASSERT_EQ(smoother.size(), static_cast<std::size_t>(N));

  // Batch: minimise |x_0 - m0|^2_P0^-1 + sum |x_k+1 - F x_k|^2_Q^-1 + sum |y_k - H x_k|^2_R^-1
  // over the stacked states; its information matrix's inverse is the joint posterior covariance.
  const int D = n * N;
  MatrixXd A = MatrixXd::Zero(D, D);
  VectorXd b = VectorXd::Zero(D);
  const MatrixXd P0i = c.P0.inverse(), Qi = c.Q.inverse(), Ri = c.R.inverse();
  A.block(0, 0, n, n) += P0i;
  b.segment(0, n) += P0i * c.m0;
  for (int k = 0; k + 1 < N; ++k) {
    // r = x_k+1 - F x_k = [ -F  I ] [x_k; x_k+1]
    MatrixXd G(n, 2 * n);
    G << -c.F, MatrixXd::Identity(n, n);
    A.block(k * n, k * n, 2 * n, 2 * n) += G.transpose() * Qi * G;
  }
  for (int k = 0; k < N; ++k) {
    if (!c.measured[static_cast<std::size_t>(k)]) continue;
    A.block(k * n, k * n, n, n) += c.H.transpose() * Ri * c.H;
    b.segment(k * n, n) += c.H.transpose() * Ri * c.y[static_cast<std::size_t>(k)];
  }
  const VectorXd xs = A.ldlt().solve(b);
  const MatrixXd Ps = A.inverse();
  for (int k = 0; k < N; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    EXPECT_LT((smoother.smoothed_states()[kk] - xs.segment(k * n, n)).cwiseAbs().maxCoeff(), 1e-9) << "k = " << k;
    EXPECT_LT((smoother.smoothed_covariances()[kk] - Ps.block(k * n, k * n, n, n)).cwiseAbs().maxCoeff(), 1e-9)
        << "k = " << k;
  }
  // The smoother uses the later measurements: at k = 0 it is not the filter.
  EXPECT_GT((smoother.smoothed_states()[0] - c.m0).norm(), 1e-3);
}

TEST(RtsSmoother, RejectsWrongSizesNonFiniteValuesAndPushBeforeStart) {
  EXPECT_THROW(RtsSmoother(0), std::invalid_argument);
  RtsSmoother s(2);
  const MatrixXd I = MatrixXd::Identity(2, 2);
  const VectorXd z = VectorXd::Zero(2);
  EXPECT_THROW(s.push(I, z, I, z, I), std::invalid_argument);
  s.start(z, I);
  EXPECT_THROW(s.push(MatrixXd::Identity(3, 3), z, I, z, I), std::invalid_argument);
  MatrixXd bad = I;
  bad(0, 1) = std::nan("");
  EXPECT_THROW(s.push(I, z, bad, z, I), std::invalid_argument);
  s.push(I, z, I * 2.0, z, I);
  s.smooth();
  EXPECT_EQ(s.smoothed_states().size(), 2u);
}

TEST(FusionHistory, OffByDefaultAndRecordsPredictionsAndUpdatesWhenOn) {
  gridnav::EstimatorParams p;
  p.network.nx = p.network.ny = 20;
  p.integrator.settle_steps = 50;
  for (bool on : {false, true}) {
    gridnav::StreamingEstimator est(p);
    est.record_fusion_history(on);
    for (int i = 0; i <= 20; ++i) {
      const double t = 0.1 * i;
      gridnav::ImuSample imu;
      imu.t = t;
      est.add_imu(imu);
      if (i == 10) {
        gridnav::PositionFix fix;
        fix.t = t - 0.05;
        fix.position << 0.1, 0.0, 0.0;
        fix.cov = Eigen::Matrix3d::Identity();
        est.add_fix(fix);
      }
      gridnav::DvlSample dvl;
      dvl.t = t;
      dvl.v_body << 0.5, 0.0, 0.0;
      dvl.valid = true;
      dvl.cov = Eigen::Matrix3d::Identity() * 1e-4;
      est.add_dvl(dvl);
    }
    est.flush();
    const auto& h = est.fusion()->history();
    if (!on) {
      EXPECT_TRUE(h.empty());
      continue;
    }
    int predicts = 0, updates = 0;
    for (const auto& step : h) {
      EXPECT_TRUE(std::isfinite(step.t));
      (step.kind == gridnav::FusionHistoryStep::Kind::kPredict ? predicts : updates)++;
    }
    EXPECT_EQ(updates, 1);
    EXPECT_GE(predicts, 19);
    // Steps in time order, each prediction's P = F P_prev F^T + Q.
    for (std::size_t i = 1; i < h.size(); ++i) {
      EXPECT_LE(h[i - 1].t, h[i].t);
      if (h[i].kind == gridnav::FusionHistoryStep::Kind::kPredict) {
        const Eigen::Matrix4d expect = h[i].F * h[i - 1].P * h[i].F.transpose() + h[i].Q;
        EXPECT_LT((expect - h[i].P).cwiseAbs().maxCoeff(), 1e-12);
      }
    }
  }
}

}  // namespace
