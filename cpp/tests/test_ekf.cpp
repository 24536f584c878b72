// Tests of the EKF baseline (gridnav/ekf.hpp).
#include "gridnav/ekf.hpp"

#include "gridnav/constants.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using gridnav::Ekf;
using gridnav::EkfMeasurementKind;
using gridnav::EkfParams;
using gridnav::kPi;
using gridnav::Matrix6d;
using gridnav::Vector6d;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

Vector6d state(double x, double y, double yaw, double u, double v, double r) {
  Vector6d s;
  s << x, y, yaw, u, v, r;
  return s;
}

Matrix6d diag6(double a, double b, double c, double d, double e, double f) {
  return state(a, b, c, d, e, f).asDiagonal();
}

// Signed angle a - b wrapped to (-pi, pi].
double angle_diff(double a, double b) { return Ekf::wrap_angle(a - b); }

// Expects `statement` to throw std::invalid_argument whose message contains `needle`.
#define EXPECT_INVALID_ARGUMENT(statement, needle)                               \
  do {                                                                           \
    try {                                                                        \
      statement;                                                                 \
      ADD_FAILURE() << "no exception from " #statement;                          \
    } catch (const std::invalid_argument& e) {                                   \
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)           \
          << "message '" << e.what() << "' does not mention '" << needle << "'"; \
    }                                                                            \
  } while (0)

// ---------------------------------------------------------------------------------------------

TEST(EkfDefaults, AreRobotLocalizationTemplateValues) {
  const EkfParams p;
  EXPECT_TRUE(p.process_noise_covariance.isApprox(diag6(0.05, 0.05, 0.06, 0.025, 0.025, 0.02), 0.0));
  EXPECT_TRUE(p.initial_estimate_covariance.isApprox(Matrix6d::Identity() * 1e-9, 0.0));
  EXPECT_FALSE(p.initial_state.has_value());
  EXPECT_EQ(p.dvl_rejection_threshold, kInf);
  EXPECT_EQ(p.yaw_rejection_threshold, kInf);
  EXPECT_EQ(p.yaw_rate_rejection_threshold, kInf);
  const Ekf ekf(p);
  EXPECT_FALSE(ekf.initialized());
  EXPECT_TRUE(std::isnan(ekf.time()));
}

TEST(EkfWrap, MapsOntoHalfOpenInterval) {
  EXPECT_EQ(Ekf::wrap_angle(kPi), kPi);
  EXPECT_EQ(Ekf::wrap_angle(-kPi), kPi);
  EXPECT_NEAR(Ekf::wrap_angle(3 * kPi), kPi, 1e-15);
  EXPECT_GT(Ekf::wrap_angle(3 * kPi), 0.0);
  EXPECT_NEAR(Ekf::wrap_angle(-1.5 * kPi), 0.5 * kPi, 1e-15);
  EXPECT_NEAR(Ekf::wrap_angle(7.0), 7.0 - 2 * kPi, 1e-15);
  EXPECT_NEAR(Ekf::wrap_angle(-100.0), -100.0 + 32 * kPi, 1e-13);
  EXPECT_EQ(Ekf::wrap_angle(0.25), 0.25);
  EXPECT_EQ(Ekf::wrap_angle(-0.25), -0.25);
}

// Noise-free constant-speed circle: DVL at 10 Hz with tiny covariance, exact yaw at 50 Hz, filter
// started at the true state. The filter's model is forward Euler on the 50 Hz prediction grid, so
// its position must equal the Euler sum of the true body velocity rotated by the true yaw at each
// step start (to rounding), and that sum differs from the exact circle by a known amount:
// with c(s) = e^{i(yaw0 + w s)} (u + i v), sum_k c(k dt) dt = I(t) * rho, where I(t) is the exact
// integral of c and rho = (w dt / 2) / sin(w dt / 2) * e^{-i w dt / 2}. Hence
// |euler - exact| = |I(t)| |rho - 1| <= (2 |u + i v| / w) |rho - 1|  (about V dt = 2 cm here).
TEST(EkfCircle, NoiseFreePositionEqualsIntegratedTruth) {
  const double u = 1.0, v = 0.2, w = 0.1;        // m/s, m/s, rad/s
  const double x0 = 3.0, y0 = -2.0, yaw0 = 2.5;  // yaw crosses +-pi at t = 6.4 s and again later
  const double dt = 0.02;
  const int steps = 6000;  // 120 s, almost two turns
  Ekf ekf;
  ekf.reset(0.0, state(x0, y0, yaw0, u, v, w));

  const std::complex<double> body(u, v);
  const double half = 0.5 * w * dt;
  const std::complex<double> rho = (half / std::sin(half)) * std::exp(std::complex<double>(0, -half));
  const double euler_bound = 2.0 * std::abs(body) / w * std::abs(rho - 1.0);

  double euler_x = x0, euler_y = y0;
  double max_model_err = 0.0, max_truth_err = 0.0;
  int yaw_wraps = 0;
  double last_yaw = ekf.state()(gridnav::kEkfYaw);
  const Eigen::Matrix2d dvl_cov = Eigen::Matrix2d::Identity() * 1e-10;  // floored to 1e-9
  for (int k = 1; k <= steps; ++k) {
    const double t_prev = (k - 1) * dt, t = k * dt;
    const double yaw_prev = yaw0 + w * t_prev;
    euler_x += (u * std::cos(yaw_prev) - v * std::sin(yaw_prev)) * (t - t_prev);
    euler_y += (u * std::sin(yaw_prev) + v * std::cos(yaw_prev)) * (t - t_prev);

    if (k % 5 == 0) {
      ASSERT_TRUE(ekf.update_body_velocity(t, Eigen::Vector2d(u, v), dvl_cov));
    }
    ASSERT_TRUE(ekf.update_yaw(t, yaw0 + w * t, 1e-9));

    const Vector6d& s = ekf.state();
    max_model_err = std::max(max_model_err, std::hypot(s(0) - euler_x, s(1) - euler_y));
    const double yaw = yaw0 + w * t;
    const double exact_x = x0 + (u * (std::sin(yaw) - std::sin(yaw0)) + v * (std::cos(yaw) - std::cos(yaw0))) / w;
    const double exact_y = y0 + (-u * (std::cos(yaw) - std::cos(yaw0)) + v * (std::sin(yaw) - std::sin(yaw0))) / w;
    max_truth_err = std::max(max_truth_err, std::hypot(s(0) - exact_x, s(1) - exact_y));
    ASSERT_GT(s(gridnav::kEkfYaw), -kPi);
    ASSERT_LE(s(gridnav::kEkfYaw), kPi);
    if (std::abs(s(gridnav::kEkfYaw) - last_yaw) > kPi) ++yaw_wraps;
    last_yaw = s(gridnav::kEkfYaw);
  }
  const Vector6d& s = ekf.state();
  EXPECT_EQ(yaw_wraps, 2);
  EXPECT_LT(max_model_err, 1e-9);
  EXPECT_LE(max_truth_err, euler_bound + 1e-9);
  EXPECT_NEAR(euler_bound, 0.0204, 0.0001);  // the bound itself: 2 * 1.0198 / 0.1 * 0.001
  EXPECT_NEAR(angle_diff(s(gridnav::kEkfYaw), yaw0 + w * steps * dt), 0.0, 1e-12);
  EXPECT_NEAR(s(gridnav::kEkfVx), u, 1e-12);
  EXPECT_NEAR(s(gridnav::kEkfVy), v, 1e-12);
  EXPECT_NEAR(s(gridnav::kEkfVyaw), w, 1e-9);
  EXPECT_DOUBLE_EQ(ekf.time(), steps * dt);
  EXPECT_EQ(ekf.accepted_count(EkfMeasurementKind::kBodyVelocity), static_cast<std::size_t>(steps / 5));
  EXPECT_EQ(ekf.accepted_count(EkfMeasurementKind::kYaw), static_cast<std::size_t>(steps));
}

// From nothing (first measurement initialises, robot_localization style) the filter learns the
// body velocity from the DVL and the yaw rate from yaw and gyro, on noise-free data.
TEST(EkfCircle, ConvergesFromFirstMeasurementInitialisation) {
  const double u = 0.6, v = -0.1, w = -0.15, yaw0 = -3.0;
  Ekf ekf;
  ASSERT_TRUE(ekf.update_yaw(10.0, yaw0, 1e-4));  // initialises at t = 10 s
  EXPECT_TRUE(ekf.initialized());
  EXPECT_EQ(ekf.time(), 10.0);
  EXPECT_NEAR(ekf.state()(gridnav::kEkfYaw), yaw0, 1e-15);
  EXPECT_EQ(ekf.covariance()(gridnav::kEkfYaw, gridnav::kEkfYaw), 1e-4);
  for (int k = 1; k <= 1500; ++k) {  // 30 s
    const double t = 10.0 + k * 0.02;
    const double yaw = yaw0 + w * (t - 10.0);
    if (k % 5 == 0) ekf.update_body_velocity(t, Eigen::Vector2d(u, v), Eigen::Matrix2d::Identity() * 1e-4);
    ekf.update_yaw(t, yaw, 1e-4);
    ekf.update_yaw_rate(t, w, 1e-6);
  }
  const Vector6d& s = ekf.state();
  EXPECT_NEAR(s(gridnav::kEkfVx), u, 1e-6);
  EXPECT_NEAR(s(gridnav::kEkfVy), v, 1e-6);
  EXPECT_NEAR(s(gridnav::kEkfVyaw), w, 1e-6);
  EXPECT_NEAR(angle_diff(s(gridnav::kEkfYaw), yaw0 + w * 30.0), 0.0, 1e-6);
}

// ---------------------------------------------------------------------------------------------

TEST(EkfYawWrap, InnovationAcrossPiTakesTheShortWay) {
  EkfParams p;
  p.initial_estimate_covariance = diag6(1, 1, 0.01, 1, 1, 1);
  Ekf ekf(p);
  ekf.reset(0.0, state(0, 0, 3.0, 0, 0, 0));
  // Measurement -3.0 is 2 pi - 6 = 0.283 rad counter-clockwise of 3.0, not 6 rad clockwise.
  ASSERT_TRUE(ekf.update_yaw(0.0, -3.0, 0.0025));
  const double gain = 0.01 / (0.01 + 0.0025);                      // 0.8
  const double expected = 3.0 + gain * (2 * kPi - 6.0) - 2 * kPi;  // 3.2265 wrapped = -3.0566
  EXPECT_NEAR(ekf.state()(gridnav::kEkfYaw), expected, 1e-12);
  EXPECT_NEAR(ekf.state()(gridnav::kEkfYaw), -3.05664, 1e-5);
  EXPECT_NEAR(ekf.covariance()(2, 2), 0.01 * 0.0025 / 0.0125, 1e-15);
  // Measurements given as unwrapped angles are accepted and wrapped.
  ekf.update_yaw(0.0, -3.05664 + 4 * kPi, 1e-9);
  EXPECT_NEAR(ekf.state()(gridnav::kEkfYaw), -3.05664, 1e-8);
}

TEST(EkfYawWrap, PredictionAcrossPiWraps) {
  Ekf ekf;
  ekf.reset(1.0, state(0, 0, 3.1, 0, 0, 0.2));
  ekf.predict(2.0);
  EXPECT_NEAR(ekf.state()(gridnav::kEkfYaw), 3.3 - 2 * kPi, 1e-14);
  ekf.reset(0.0, state(0, 0, -3.1, 0, 0, -0.2));
  ekf.predict(1.0);
  EXPECT_NEAR(ekf.state()(gridnav::kEkfYaw), -3.3 + 2 * kPi, 1e-14);
  ekf.reset(0.0, state(0, 0, 7.0, 0, 0, 0.0));  // reset wraps too
  EXPECT_NEAR(ekf.state()(gridnav::kEkfYaw), 7.0 - 2 * kPi, 1e-15);
}

// ---------------------------------------------------------------------------------------------

TEST(EkfJacobian, MatchesCentralFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-50, 50), yaw(-3.0, 3.0), vel(-2, 2), rate(-0.5, 0.5);
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Vector6d x = state(pos(rng), pos(rng), yaw(rng), vel(rng), vel(rng), rate(rng));
    for (double dt : {0.01, 0.1, 0.25}) {
      const Matrix6d F = Ekf::transition_jacobian(x, dt);
      Matrix6d numeric;
      for (int j = 0; j < 6; ++j) {
        Vector6d xp = x, xm = x;
        xp(j) += h;
        xm(j) -= h;
        Vector6d d = Ekf::transition(xp, dt) - Ekf::transition(xm, dt);
        d(gridnav::kEkfYaw) = angle_diff(Ekf::transition(xp, dt)(2), Ekf::transition(xm, dt)(2));
        numeric.col(j) = d / (2 * h);
      }
      ASSERT_LT((F - numeric).cwiseAbs().maxCoeff(), 1e-8) << "trial " << trial << " dt " << dt << "\nF\n"
                                                           << F << "\nnumeric\n"
                                                           << numeric;
    }
  }
}

TEST(EkfJacobian, PredictPropagatesCovarianceWithJacobianAndQdt) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  Matrix6d A;
  for (int i = 0; i < 36; ++i) A(i) = g(rng);
  EkfParams p;
  p.initial_estimate_covariance = A * A.transpose() + Matrix6d::Identity() * 0.1;
  Ekf ekf(p);
  const Vector6d x0 = state(1, 2, 0.7, 0.8, -0.3, 0.05);
  ekf.reset(5.0, x0);
  ekf.predict(5.3);
  const double dt = 5.3 - 5.0;  // as the filter computes it
  const Matrix6d F = Ekf::transition_jacobian(x0, dt);
  const Matrix6d expected = F * p.initial_estimate_covariance * F.transpose() + dt * p.process_noise_covariance;
  EXPECT_LT((ekf.covariance() - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((ekf.state() - Ekf::transition(x0, dt)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(ekf.state()(0), 1 + (0.8 * std::cos(0.7) + 0.3 * std::sin(0.7)) * dt, 1e-15);
  EXPECT_NEAR(ekf.state()(1), 2 + (0.8 * std::sin(0.7) - 0.3 * std::cos(0.7)) * dt, 1e-15);
  EXPECT_EQ(ekf.time(), 5.3);
  ekf.predict(5.3);  // equal time: nothing happens
  EXPECT_LT((ekf.covariance() - expected).cwiseAbs().maxCoeff(), 1e-12);
}

// ---------------------------------------------------------------------------------------------

TEST(EkfCovariance, StaysSymmetricPsdOverLongRandomRuns) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  auto log_uniform = [&](double lo, double hi) {
    return std::exp(std::log(lo) + unit(rng) * (std::log(hi) - std::log(lo)));
  };
  Ekf ekf;
  ekf.reset(0.0, state(0, 0, 0.3, 0.5, 0.0, 0.02));
  double t = 0.0;
  for (int i = 0; i < 20000; ++i) {
    t += unit(rng) < 0.2 ? 0.0 : 0.2 * unit(rng);  // includes repeated time stamps
    const double kind = unit(rng);
    if (kind < 0.4) {
      const double a = log_uniform(1e-12, 1e2), c = log_uniform(1e-12, 1e2);
      const double rho = unit(rng) < 0.1 ? 1.0 : 2.0 * unit(rng) - 1.0;  // includes singular
      const double b = rho * std::sqrt(a * c);
      Eigen::Matrix2d cov;
      cov << a, b, b, c;
      ekf.update_body_velocity(t, Eigen::Vector2d(0.5 + g(rng), g(rng)), cov);
    } else if (kind < 0.8) {
      ekf.update_yaw(t, kPi * (2.0 * unit(rng) - 1.0), log_uniform(1e-12, 10.0));
    } else {
      ekf.update_yaw_rate(t, 0.1 * g(rng), log_uniform(1e-12, 1.0));
    }
    const Matrix6d& P = ekf.covariance();
    ASSERT_TRUE(P.allFinite()) << "step " << i;
    ASSERT_TRUE(ekf.state().allFinite()) << "step " << i;
    ASSERT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0) << "step " << i;
    const Eigen::SelfAdjointEigenSolver<Matrix6d> eig(P, Eigen::EigenvaluesOnly);
    const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
    ASSERT_GE(lo, -1e-12 * hi) << "step " << i << "\n" << P;
    ASSERT_GT(P.diagonal().minCoeff(), 0.0) << "step " << i;
  }
  EXPECT_GT(ekf.time(), 1000.0);
}

// ---------------------------------------------------------------------------------------------

struct Snapshot {
  Vector6d x;
  Matrix6d P;
  double t;
  std::size_t accepted;
};

Snapshot snap(const Ekf& e) {
  std::size_t n = 0;
  for (auto k : {EkfMeasurementKind::kBodyVelocity, EkfMeasurementKind::kYaw, EkfMeasurementKind::kYawRate})
    n += e.accepted_count(k) + e.rejected_count(k);
  return {e.state(), e.covariance(), e.time(), n};
}

void expect_unchanged(const Ekf& e, const Snapshot& s) {
  EXPECT_EQ(e.state(), s.x);
  EXPECT_EQ(e.covariance(), s.P);
  EXPECT_EQ(e.time(), s.t);
  EXPECT_EQ(snap(e).accepted, s.accepted);
}

TEST(EkfRejects, NonFiniteAndInvalidMeasurementsLeavingFilterUnchanged) {
  Ekf ekf;
  ekf.reset(10.0, state(1, 2, 0.5, 0.3, 0.1, 0.01));
  const Snapshot before = snap(ekf);
  const Eigen::Matrix2d ok = Eigen::Matrix2d::Identity() * 1e-4;
  Eigen::Matrix2d asym, indefinite, nan_cov, negative;
  asym << 1e-4, 1e-5, 2e-5, 1e-4;
  indefinite << 1.0, 2.0, 2.0, 1.0;
  nan_cov << 1e-4, kNaN, kNaN, 1e-4;
  negative << -1e-4, 0, 0, 1e-4;

  EXPECT_INVALID_ARGUMENT(ekf.update_body_velocity(11, Eigen::Vector2d(kNaN, 0), ok), "v_body");
  EXPECT_INVALID_ARGUMENT(ekf.update_body_velocity(11, Eigen::Vector2d(0, kInf), ok), "v_body");
  EXPECT_INVALID_ARGUMENT(ekf.update_body_velocity(11, Eigen::Vector2d(0, 0), nan_cov), "cov");
  EXPECT_INVALID_ARGUMENT(ekf.update_body_velocity(11, Eigen::Vector2d(0, 0), negative), "cov[0, 0]");
  EXPECT_INVALID_ARGUMENT(ekf.update_body_velocity(11, Eigen::Vector2d(0, 0), asym), "symmetric");
  EXPECT_INVALID_ARGUMENT(ekf.update_body_velocity(11, Eigen::Vector2d(0, 0), indefinite), "positive semidefinite");
  EXPECT_INVALID_ARGUMENT(ekf.update_body_velocity(kNaN, Eigen::Vector2d(0, 0), ok), "t must be finite");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw(11, kNaN, 1e-4), "yaw");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw(11, kInf, 1e-4), "yaw");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw(11, 0.1, -1e-4), "var");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw(11, 0.1, kNaN), "var");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw(kInf, 0.1, 1e-4), "t must be finite");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw_rate(11, kNaN, 1e-4), "rate");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw_rate(11, 0.0, kInf), "var");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw_rate(11, 0.0, -1.0), "var");
  EXPECT_INVALID_ARGUMENT(ekf.reset(kNaN), "t must be finite");
  EXPECT_INVALID_ARGUMENT(ekf.reset(11, state(0, kNaN, 0, 0, 0, 0)), "state");
  expect_unchanged(ekf, before);
}

TEST(EkfRejects, TimeEarlierThanFilterTimeButAllowsEqual) {
  Ekf ekf;
  ekf.reset(10.0, state(1, 2, 0.5, 0.3, 0.1, 0.01));
  const Snapshot before = snap(ekf);
  EXPECT_INVALID_ARGUMENT(ekf.predict(9.999), "earlier than the filter time");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw(9.0, 0.5, 1e-4), "earlier than the filter time");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw_rate(9.0, 0.0, 1e-4), "earlier than the filter time");
  EXPECT_INVALID_ARGUMENT(ekf.update_body_velocity(9.0, Eigen::Vector2d(0, 0), Eigen::Matrix2d::Identity()),
                          "earlier than the filter time");
  expect_unchanged(ekf, before);
  EXPECT_TRUE(ekf.update_yaw(10.0, 0.6, 1e-4));  // equal time: update without prediction
  EXPECT_EQ(ekf.time(), 10.0);
  EXPECT_EQ(ekf.state()(0), 1.0);
  EXPECT_NO_THROW(ekf.predict(10.0));
}

TEST(EkfRejects, MessagesPrintTimesThatReadBackExactly) {
  // Two times one ulp apart must not print alike: 17 significant digits.
  const double t0 = 0.1 + 0.2;  // 0.30000000000000004
  const double t1 = 0.3;        // 0.29999999999999999
  ASSERT_LT(t1, t0);
  Ekf ekf;
  ekf.reset(t0, state(0, 0, 0, 0, 0, 0));
  EXPECT_INVALID_ARGUMENT(ekf.predict(t1),
                          "t = 0.29999999999999999 s is earlier than the filter time "
                          "0.30000000000000004 s");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw(11, kNaN, 1e-4), "got nan");
  EXPECT_INVALID_ARGUMENT(ekf.update_yaw(11, 0.1, -1e-4), "got -0.0001");
  EXPECT_INVALID_ARGUMENT(ekf.reset(11, state(0.1, kNaN, 0, 0, 0, 0)),
                          "state must be finite, got [[0.10000000000000001, nan, 0, 0, 0, 0]]");
}

TEST(EkfRejects, PredictBeforeInitialisation) {
  Ekf ekf;
  EXPECT_THROW(ekf.predict(1.0), std::logic_error);
  EXPECT_FALSE(ekf.initialized());
}

TEST(EkfRejects, InvalidParameters) {
  auto with = [](auto edit) {
    EkfParams p;
    edit(p);
    return p;
  };
  EXPECT_INVALID_ARGUMENT((void)Ekf(with([](EkfParams& p) { p.process_noise_covariance(1, 1) = kNaN; })),
                          "process_noise_covariance");
  EXPECT_INVALID_ARGUMENT((void)Ekf(with([](EkfParams& p) { p.process_noise_covariance(3, 3) = -0.1; })),
                          "process_noise_covariance[3, 3]");
  EXPECT_INVALID_ARGUMENT((void)Ekf(with([](EkfParams& p) { p.process_noise_covariance(0, 1) = 0.01; })),
                          "process_noise_covariance must be symmetric");
  EXPECT_INVALID_ARGUMENT((void)Ekf(with([](EkfParams& p) {
                            p.initial_estimate_covariance(0, 1) = p.initial_estimate_covariance(1, 0) = 1e-8;
                          })),
                          "initial_estimate_covariance must be positive semidefinite");
  EXPECT_INVALID_ARGUMENT((void)Ekf(with([](EkfParams& p) { p.initial_state = state(0, 0, kInf, 0, 0, 0); })),
                          "initial_state");
  EXPECT_INVALID_ARGUMENT((void)Ekf(with([](EkfParams& p) { p.dvl_rejection_threshold = 0.0; })),
                          "dvl_rejection_threshold must be > 0");
  EXPECT_INVALID_ARGUMENT((void)Ekf(with([](EkfParams& p) { p.yaw_rejection_threshold = kNaN; })),
                          "yaw_rejection_threshold");
  EXPECT_INVALID_ARGUMENT((void)Ekf(with([](EkfParams& p) { p.yaw_rate_rejection_threshold = -3; })),
                          "yaw_rate_rejection_threshold");
  // Positive semidefinite (not definite) and zero matrices are valid.
  EXPECT_NO_THROW((void)Ekf(with([](EkfParams& p) { p.process_noise_covariance.setZero(); })));
  EXPECT_NO_THROW((void)Ekf(with([](EkfParams& p) { p.initial_estimate_covariance.setConstant(1.0); })));
}

// ---------------------------------------------------------------------------------------------

TEST(EkfGating, RejectsOutliersOnlyWhenEnabled) {
  EkfParams p;
  p.process_noise_covariance.setZero();
  p.initial_estimate_covariance = diag6(1, 1, 0.01, 0.01, 0.01, 0.01);
  EkfParams gated = p;
  gated.dvl_rejection_threshold = 3.0;
  gated.yaw_rejection_threshold = 1.0;
  gated.yaw_rate_rejection_threshold = 2.0;
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 0.01;  // S = 0.02 I

  Ekf open(p), gate(gated);
  const Vector6d x0 = state(0, 0, 3.1, 1.0, 0.0, 0.0);
  open.reset(0.0, x0);
  gate.reset(0.0, x0);
  // Innovation (0.5, 0): d^2 = 0.25 / 0.02 = 12.5 >= 9.
  EXPECT_FALSE(gate.update_body_velocity(0.0, Eigen::Vector2d(1.5, 0.0), R));
  EXPECT_EQ(gate.state(), x0);
  EXPECT_EQ(gate.rejected_count(EkfMeasurementKind::kBodyVelocity), 1u);
  EXPECT_EQ(gate.accepted_count(EkfMeasurementKind::kBodyVelocity), 0u);
  EXPECT_TRUE(open.update_body_velocity(0.0, Eigen::Vector2d(1.5, 0.0), R));
  EXPECT_NEAR(open.state()(gridnav::kEkfVx), 1.25, 1e-15);
  // Innovation (0.4, 0): d^2 = 8 < 9, applied.
  EXPECT_TRUE(gate.update_body_velocity(0.0, Eigen::Vector2d(1.4, 0.0), R));
  EXPECT_NEAR(gate.state()(gridnav::kEkfVx), 1.2, 1e-15);

  // Yaw: -3.1 is 0.083 rad from 3.1 across pi: d^2 = 0.0069 / 0.02 < 1, applied; the unwrapped
  // innovation (-6.2 rad) would have been rejected.
  EXPECT_TRUE(gate.update_yaw(0.0, -3.1, 0.01));
  EXPECT_NEAR(angle_diff(gate.state()(gridnav::kEkfYaw), kPi), 0.0, 1e-12);
  // 0.3 rad away: d^2 = 0.09 / (0.005 + 0.01) = 6 >= 1, rejected.
  const Vector6d before = gate.state();
  EXPECT_FALSE(gate.update_yaw(0.0, Ekf::wrap_angle(kPi + 0.3), 0.01));
  EXPECT_EQ(gate.state(), before);
  EXPECT_EQ(gate.rejected_count(EkfMeasurementKind::kYaw), 1u);

  // Yaw rate: innovation 0.3, S = 0.02: d^2 = 4.5 >= 4 rejected; 0.25: 3.125 applied.
  EXPECT_FALSE(gate.update_yaw_rate(0.0, 0.3, 0.01));
  EXPECT_TRUE(gate.update_yaw_rate(0.0, 0.25, 0.01));
  EXPECT_NEAR(gate.state()(gridnav::kEkfVyaw), 0.125, 1e-15);

  // A rejected measurement still moves the filter to its time.
  EXPECT_FALSE(gate.update_body_velocity(2.0, Eigen::Vector2d(50.0, 0.0), R));
  EXPECT_EQ(gate.time(), 2.0);
}

// ---------------------------------------------------------------------------------------------

TEST(EkfInitialisation, FirstMeasurementSetsTimeAndMeasuredEntries) {
  EkfParams p;
  p.initial_estimate_covariance = Matrix6d::Constant(0.5) + Matrix6d::Identity();  // full, PD
  Ekf ekf(p);
  Eigen::Matrix2d cov;
  cov << 0.04, 0.01, 0.01, 0.09;
  ASSERT_TRUE(ekf.update_body_velocity(5.0, Eigen::Vector2d(0.3, -0.1), cov));
  EXPECT_TRUE(ekf.initialized());
  EXPECT_EQ(ekf.time(), 5.0);
  EXPECT_EQ(ekf.state(), state(0, 0, 0, 0.3, -0.1, 0));
  const Matrix6d& P = ekf.covariance();
  EXPECT_EQ(Eigen::Matrix2d(P.block<2, 2>(3, 3)), cov);
  EXPECT_TRUE((P.block<3, 2>(0, 3).array() == 0.0).all());
  EXPECT_EQ(P(5, 3), 0.0);
  EXPECT_EQ(Eigen::Matrix3d(P.block<3, 3>(0, 0)), Eigen::Matrix3d(p.initial_estimate_covariance.block<3, 3>(0, 0)));
  EXPECT_EQ(P(5, 5), 1.5);
  EXPECT_EQ(P(5, 0), 0.5);

  Ekf by_rate;
  by_rate.update_yaw_rate(1.0, 0.2, 1e-12);  // tiny variance is raised to kMinMeasurementVariance
  EXPECT_EQ(by_rate.state()(gridnav::kEkfVyaw), 0.2);
  EXPECT_EQ(by_rate.covariance()(5, 5), Ekf::kMinMeasurementVariance);
}

TEST(EkfInitialisation, ExplicitInitialStateThenFirstMeasurementIsAnUpdate) {
  EkfParams p;
  p.initial_state = state(10, 20, 7.0, 1, 0, 0);  // yaw stored wrapped
  p.initial_estimate_covariance = Matrix6d::Identity() * 0.01;
  Ekf ekf(p);
  EXPECT_FALSE(ekf.initialized());
  EXPECT_NEAR(ekf.state()(gridnav::kEkfYaw), 7.0 - 2 * kPi, 1e-15);
  ASSERT_TRUE(ekf.update_body_velocity(3.0, Eigen::Vector2d(2.0, 0.0), Eigen::Matrix2d::Identity() * 0.01));
  EXPECT_EQ(ekf.time(), 3.0);
  EXPECT_NEAR(ekf.state()(gridnav::kEkfVx), 1.5, 1e-15);  // halfway: equal variances
  EXPECT_EQ(ekf.state()(0), 10.0);
  EXPECT_NEAR(ekf.covariance()(3, 3), 0.005, 1e-16);

  ekf.clear();
  EXPECT_FALSE(ekf.initialized());
  EXPECT_EQ(ekf.accepted_count(EkfMeasurementKind::kBodyVelocity), 0u);
  ekf.reset(4.0);
  EXPECT_EQ(ekf.state()(0), 10.0);
  EXPECT_EQ(ekf.covariance(), p.initial_estimate_covariance);
}

// ---------------------------------------------------------------------------------------------

struct Batch {
  Eigen::VectorXd times;
  gridnav::EkfBatchKinds kinds;
  gridnav::EkfBatchValues values;
  gridnav::EkfBatchVariances variances;
};

Batch make_batch(int n) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Batch b{Eigen::VectorXd(n), gridnav::EkfBatchKinds(n), gridnav::EkfBatchValues(n, 2),
          gridnav::EkfBatchVariances(n, 3)};
  double t = 100.0;
  for (int i = 0; i < n; ++i) {
    t += 0.05 * unit(rng);
    b.times(i) = t;
    b.kinds(i) = static_cast<std::int8_t>(i % 3);
    b.values.row(i) << 0.5 + 0.1 * unit(rng), -0.2 + 0.1 * unit(rng);
    b.variances.row(i) << 1e-3, 2e-4, 2e-3;
    if (b.kinds(i) == 1) b.values(i, 0) = 2 * kPi * unit(rng) - kPi;
    if (b.kinds(i) != 0) b.values(i, 1) = b.variances(i, 1) = b.variances(i, 2) = kNaN;  // unused
  }
  return b;
}

TEST(EkfBatch, RunEqualsStepByStepCalls) {
  const Batch b = make_batch(300);
  EkfParams p;
  p.yaw_rejection_threshold = 2.0;  // some random yaws get rejected
  Ekf batch(p), steps(p);
  gridnav::EkfBatchCovariances covs;
  const gridnav::EkfBatchStates out = batch.run(b.times, b.kinds, b.values, b.variances, &covs);
  ASSERT_EQ(out.rows(), 300);
  ASSERT_EQ(covs.rows(), 300);
  for (int i = 0; i < 300; ++i) {
    switch (b.kinds(i)) {
      case 0: {
        Eigen::Matrix2d c;
        c << b.variances(i, 0), b.variances(i, 1), b.variances(i, 1), b.variances(i, 2);
        steps.update_body_velocity(b.times(i), b.values.row(i).transpose(), c);
        break;
      }
      case 1:
        steps.update_yaw(b.times(i), b.values(i, 0), b.variances(i, 0));
        break;
      default:
        steps.update_yaw_rate(b.times(i), b.values(i, 0), b.variances(i, 0));
        break;
    }
    ASSERT_EQ(Vector6d(out.row(i).transpose()), steps.state()) << "row " << i;
    const Eigen::Map<const Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> Pi(covs.row(i).data());
    ASSERT_EQ(Matrix6d(Pi), steps.covariance()) << "row " << i;
  }
  EXPECT_EQ(batch.state(), steps.state());
  EXPECT_EQ(batch.time(), steps.time());
  EXPECT_GT(batch.rejected_count(EkfMeasurementKind::kYaw), 0u);
  EXPECT_EQ(batch.rejected_count(EkfMeasurementKind::kYaw), steps.rejected_count(EkfMeasurementKind::kYaw));
  // A second batch continues from where the first ended.
  Batch later = make_batch(30);
  later.times.array() += 100.0;
  const gridnav::EkfBatchStates out2 = batch.run(later.times, later.kinds, later.values, later.variances);
  EXPECT_EQ(Vector6d(out2.row(29).transpose()), batch.state());
}

TEST(EkfBatch, BadRowThrowsNamingRowAndLeavesFilterUnchanged) {
  Batch b = make_batch(50);
  Ekf ekf;
  ekf.run(b.times.head(10), b.kinds.head(10), b.values.topRows(10), b.variances.topRows(10));
  const Snapshot before = snap(ekf);
  b.variances(30, 0) = -1.0;  // row 30 is a dvl row
  EXPECT_INVALID_ARGUMENT(
      ekf.run(b.times.tail(40), b.kinds.tail(40), b.values.bottomRows(40), b.variances.bottomRows(40)),
      "run: row 20 (kind dvl");
  expect_unchanged(ekf, before);
  b = make_batch(50);
  b.kinds(12) = 4;
  EXPECT_INVALID_ARGUMENT(
      ekf.run(b.times.tail(40), b.kinds.tail(40), b.values.bottomRows(40), b.variances.bottomRows(40)), "kinds[2] = 4");
  b = make_batch(50);
  EXPECT_INVALID_ARGUMENT(ekf.run(b.times.head(5), b.kinds.head(5), b.values.topRows(5), b.variances.topRows(5)),
                          "earlier than the filter time");
  EXPECT_INVALID_ARGUMENT(ekf.run(b.times, b.kinds.head(5), b.values, b.variances), "kinds has 5 rows");
  expect_unchanged(ekf, before);
}

}  // namespace
