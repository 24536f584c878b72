#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "gridnav/path_integrator.hpp"

using namespace gridnav;

TEST(PathIntegrator, StraightLineAtVariousSpeedsAndSubsteps) {
  for (const double speed : {0.05, 0.3, 2.5}) {  // 2.5 m/s at 10 Hz needs sub-steps
    PathIntegrator pi(std::make_shared<GridCellNetwork>(), IntegratorParams());
    const double heading = 0.6;
    for (int k = 0; k < 200; ++k) pi.update_body(speed, 0.0, heading, 0.1);
    const Eigen::Vector2d expected = 20.0 * speed * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    EXPECT_LT((pi.position() - expected).norm(), 2e-3 * expected.norm()) << "speed " << speed;
  }
}

TEST(PathIntegrator, AlphaBetaGammaScaleAndRotateConsistently) {
  IntegratorParams p;
  p.alpha = 0.5;  // 2 m grid spacing
  p.beta = 0.7;
  PathIntegrator pi(std::make_shared<GridCellNetwork>(), p);
  for (int k = 0; k < 100; ++k) pi.update(0.1, -0.2, 0.1);
  EXPECT_LT((pi.position() - Eigen::Vector2d(1.0, -2.0)).norm(), 5e-3);
}

TEST(PathIntegrator, ZeroDtIsANoOpAndResetReanchors) {
  PathIntegrator pi(std::make_shared<GridCellNetwork>(), IntegratorParams());
  const long steps = pi.network_steps();
  pi.update(1.0, 1.0, 0.0);
  EXPECT_EQ(pi.network_steps(), steps);
  pi.update(0.2, 0.0, 0.1);
  pi.reset(Eigen::Vector2d(5.0, -1.0));
  EXPECT_EQ(pi.position(), Eigen::Vector2d(5.0, -1.0));
}

TEST(PathIntegrator, RejectsBadInput) {
  auto net = std::make_shared<GridCellNetwork>();
  IntegratorParams p;
  p.max_shift = 0.5;
  EXPECT_THROW(PathIntegrator(net, p), std::invalid_argument);
  p = IntegratorParams();
  p.alpha = -1.0;
  EXPECT_THROW(PathIntegrator(net, p), std::invalid_argument);
  p = IntegratorParams();
  p.gamma = -0.5;
  EXPECT_THROW(PathIntegrator(net, p), std::invalid_argument);
  PathIntegrator pi(net, IntegratorParams());
  EXPECT_THROW(pi.update(std::nan(""), 0.0, 0.1), std::invalid_argument);
  EXPECT_THROW(pi.update(0.0, 0.0, -0.1), std::invalid_argument);
  EXPECT_THROW(pi.update_body(0.1, 0.0, INFINITY, 0.1), std::invalid_argument);
}

TEST(PathIntegrator, UnsettledNetworkIsReported) {
  IntegratorParams p;
  p.settle_steps = 0;  // the random start holds several bumps
  p.settle_tolerance = 0.0;
  EXPECT_THROW(PathIntegrator(std::make_shared<GridCellNetwork>(), p), std::runtime_error);
}

TEST(PathIntegrator, ImplausibleVelocityIsRejectedNotLostOrStalling) {
  PathIntegrator pi(std::make_shared<GridCellNetwork>(), IntegratorParams());
  const long steps = pi.network_steps();
  EXPECT_THROW(pi.update(1e12, 0.0, 1.0), std::invalid_argument);  // int overflow of sub-steps before
  EXPECT_THROW(pi.update(1e6, 0.0, 1.0), std::invalid_argument);   // would need 1e7 sub-steps
  EXPECT_EQ(pi.network_steps(), steps);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> v(2, 2);
  v << 0.1, 0.0, 1e6, 0.0;
  EXPECT_THROW(pi.run(v, Eigen::VectorXd::Constant(2, 1.0)), std::invalid_argument);
  EXPECT_EQ(pi.network_steps(), steps);  // checked before any step
  pi.update(50.0, 0.0, 1.0);             // 500 sub-steps: accepted
  EXPECT_NEAR(pi.position().x(), 50.0, 0.1);
}

TEST(PathIntegrator, NullNetworkIsRejected) {
  EXPECT_THROW(PathIntegrator(nullptr, IntegratorParams()), std::invalid_argument);
}

TEST(IntegratorParams, GammaZeroSelectsOneOverAlpha) {
  IntegratorParams p;
  p.alpha = 4.0;
  EXPECT_EQ(p.gamma, 0.0);  // the default
  EXPECT_NO_THROW(p.validate());
  EXPECT_EQ(p.effective_gamma(), 0.25);
  p.gamma = 0.7;
  EXPECT_EQ(p.effective_gamma(), 0.7);
  for (const double bad : {-1e-300, -0.5, 2e6, std::numeric_limits<double>::infinity(), std::nan("")}) {
    p.gamma = bad;
    try {
      p.validate();
      ADD_FAILURE() << "gamma = " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("gamma must be in [0, 1e+06]"), std::string::npos) << e.what();
    }
  }
}
