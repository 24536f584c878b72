#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "gridnav/decoder.hpp"
#include "gridnav/network.hpp"
#include "gridnav/simd.hpp"

using namespace gridnav;

namespace {
NetworkParams params(int nx, int ny, Method method = Method::kFft) {
  NetworkParams p;
  p.nx = nx;
  p.ny = ny;
  p.method = method;
  return p;
}
}  // namespace

struct FastVsDenseCase {
  int nx, ny, steps;
};
class FastVsDense : public ::testing::TestWithParam<std::tuple<FastVsDenseCase, std::string>> {
 protected:
  void SetUp() override { set_simd_backend(std::get<1>(GetParam())); }
  void TearDown() override { set_simd_backend("auto"); }
};

// The FFT path (each SIMD kernel set) against the dense N x N oracle, random |u| <= 0.05 (some
// above the kernel table radius would need |u| > 0.15, covered separately below).
TEST_P(FastVsDense, NormalizedActivityAgrees) {
  const auto c = std::get<0>(GetParam());
  GridCellNetwork fast(params(c.nx, c.ny)), dense(params(c.nx, c.ny, Method::kDense));
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> radius(0.0, 0.05), angle(-kPi, kPi);
  double worst = 0.0;
  for (int k = 0; k < c.steps; ++k) {
    const double r = radius(rng), a = angle(rng);
    const Eigen::Vector2d u(r * std::cos(a), r * std::sin(a));
    fast.step(u);
    dense.step(u);
    worst = std::max(worst, (fast.activity() - dense.activity()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-10);
  EXPECT_NEAR(fast.log_scale(), dense.log_scale(), 1e-9 * std::abs(dense.log_scale()));
}
INSTANTIATE_TEST_SUITE_P(Sizes, FastVsDense,
                         ::testing::Combine(::testing::Values(FastVsDenseCase{16, 16, 500}, FastVsDenseCase{30, 30, 60},
                                                              FastVsDenseCase{10, 14, 500},
                                                              FastVsDenseCase{20, 9, 300}),
                                            ::testing::ValuesIn(simd_backends())),
                         [](const auto& info) {
                           const FastVsDenseCase c = std::get<0>(info.param);
                           return std::to_string(c.nx) + "x" + std::to_string(c.ny) + "_" + std::get<1>(info.param);
                         });

TEST(FastVsDenseExactKernel, LargeShiftsUseExactKernelPath) {
  GridCellNetwork fast(params(12, 12)), dense(params(12, 12, Method::kDense));
  for (const Eigen::Vector2d u :
       {Eigen::Vector2d(0.2, -0.1), Eigen::Vector2d(-0.45, 0.3), Eigen::Vector2d(0.0, 0.16)}) {
    fast.step(u);
    dense.step(u);
    EXPECT_LT((fast.activity() - dense.activity()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Network, SettlesIntoSingleBumpForSeveralSeeds) {
  for (std::uint64_t seed : {0ULL, 1ULL, 2ULL, 3ULL, 12345ULL}) {
    NetworkParams p;
    p.seed = seed;
    GridCellNetwork net(p);
    BumpDecoder dec(net.sheet());
    EXPECT_LT(dec.coherence(net.activity()).maxCoeff(), 0.1) << "the random start has no bump yet";
    for (int k = 0; k < 300; ++k) net.step(Eigen::Vector2d::Zero());
    EXPECT_EQ(dec.bump_count(net.activity()), 1) << "seed " << seed;
    const Eigen::Vector2d coherence = dec.coherence(net.activity());
    EXPECT_GT(coherence.minCoeff(), 0.5) << "seed " << seed;  // one dominant population-vector peak
  }
}

struct MotionCase {
  double magnitude;
  double angle;
};
class BumpMotion : public ::testing::TestWithParam<MotionCase> {};

// Activity moved by a whole number of cells (sx, sy) on the twisted torus.
static Eigen::VectorXd shifted(const Eigen::VectorXd& a, int nx, int ny, int sx, int sy) {
  Eigen::VectorXd out(a.size());
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      int jx = ix + sx, jy = iy + sy;
      while (jy >= ny) {
        jy -= ny;
        jx -= nx / 2;
      }
      jx = ((jx % nx) + nx) % nx;
      out[jy * nx + jx] = a[iy * nx + ix];
    }
  return out;
}

// Constant u moves the bump by u per step, and identically from several starting phases
// (whole-cell translations of the same bump: the exact metric is translation invariant).
TEST_P(BumpMotion, MovesByUPerStep) {
  const auto c = GetParam();
  const Eigen::Vector2d u(c.magnitude * std::cos(c.angle), c.magnitude * std::sin(c.angle));
  GridCellNetwork base{NetworkParams()};
  for (int k = 0; k < 300; ++k) base.step(Eigen::Vector2d::Zero());
  BumpDecoder dec(base.sheet());
  const int shifts[][2] = {{0, 0}, {7, 0}, {0, 11}, {13, 17}, {29, 29}};
  std::vector<Eigen::Vector2d> per_start;
  for (const auto& sh : shifts) {
    GridCellNetwork net = base;
    net.set_activity(shifted(base.activity(), 30, 30, sh[0], sh[1]));
    for (int k = 0; k < 20; ++k) net.step(u);
    Eigen::Vector2d p = dec.phase(net.activity());
    Eigen::Vector2d moved = Eigen::Vector2d::Zero();
    const int steps = 200;
    for (int k = 0; k < steps; ++k) {
      net.step(u);
      const Eigen::Vector2d q = dec.phase(net.activity());
      moved += BumpDecoder::displacement(p, q);
      p = q;
    }
    const Eigen::Vector2d per_step = moved / steps;
    EXPECT_LT((per_step - u).norm(), 0.005 * u.norm())
        << "u=" << u.transpose() << " shift=" << sh[0] << "," << sh[1] << " per step=" << per_step.transpose();
    per_start.push_back(per_step);
  }
  for (const auto& v : per_start) EXPECT_LT((v - per_start.front()).norm(), 1e-10 * u.norm());
}
INSTANTIATE_TEST_SUITE_P(AlongXYDiagonal, BumpMotion,
                         ::testing::Values(MotionCase{0.003, 0.0}, MotionCase{0.01, 0.0}, MotionCase{0.05, 0.0},
                                           MotionCase{0.003, kPi / 2}, MotionCase{0.01, kPi / 2},
                                           MotionCase{0.05, kPi / 2}, MotionCase{0.003, kPi / 4},
                                           MotionCase{0.01, kPi / 4}, MotionCase{0.05, kPi / 4},
                                           MotionCase{0.01, -3 * kPi / 4}));

TEST(Network, MillionRandomStepsStayFinite) {
  GridCellNetwork net{NetworkParams()};
  BumpDecoder dec(net.sheet());
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.07, 0.07);
  for (long k = 0; k < 1000000; ++k) net.step(Eigen::Vector2d(u(rng), u(rng)));
  EXPECT_TRUE(net.activity().allFinite());
  EXPECT_NEAR(net.activity().sum(), 1.0, 1e-12);
  EXPECT_TRUE(std::isfinite(net.log_scale()));
  EXPECT_GT(net.log_scale(), 709.0);  // the literal A would have overflowed double precision
  EXPECT_THROW(net.literal_activity(), std::overflow_error);
  EXPECT_EQ(dec.bump_count(net.activity()), 1);
}

TEST(Network, RejectsBadParameters) {
  auto bad = [](auto mutate) {
    NetworkParams p;
    mutate(p);
    return p;
  };
  EXPECT_THROW(GridCellNetwork(bad([](NetworkParams& p) { p.nx = 29; })), std::invalid_argument);
  EXPECT_THROW(GridCellNetwork(bad([](NetworkParams& p) { p.sigma = 0.0; })), std::invalid_argument);
  EXPECT_THROW(GridCellNetwork(bad([](NetworkParams& p) { p.tau = 1.5; })), std::invalid_argument);
  EXPECT_THROW(GridCellNetwork(bad([](NetworkParams& p) { p.T = 0.3; })), std::invalid_argument);
  EXPECT_THROW(GridCellNetwork(bad([](NetworkParams& p) { p.metric = Metric::kGuanella7; })), std::invalid_argument);
  GridCellNetwork net{NetworkParams()};
  EXPECT_THROW(net.step(Eigen::Vector2d(std::nan(""), 0.0)), std::invalid_argument);
}

TEST(Network, HugeFiniteActivityAndShiftsAreHandled) {
  GridCellNetwork net{NetworkParams()};
  const Eigen::VectorXd huge = Eigen::VectorXd::Constant(net.size(), 1e308);
  net.set_activity(huge);  // the plain sum would overflow
  EXPECT_NEAR(net.activity().sum(), 1.0, 1e-12);
  EXPECT_NEAR(net.log_scale(), std::log(1e308) + std::log(900.0), 1e-9);
  EXPECT_THROW(net.step(Eigen::Vector2d(1e300, 0.0)), std::invalid_argument);
  EXPECT_THROW(net.step(Eigen::Vector2d(0.8, 0.8)), std::invalid_argument);
  net.step(Eigen::Vector2d(0.7, 0.0));  // within one lattice period: accepted
}

// The FFT method keeps pointers into its own tables; a copy must not use the original's.
TEST(Network, CopyOutlivesTheOriginal) {
  auto original = std::make_unique<GridCellNetwork>(params(30, 30));
  GridCellNetwork reference(params(30, 30));
  for (int k = 0; k < 20; ++k) {
    original->step({0.01, 0.0});
    reference.step({0.01, 0.0});
  }
  GridCellNetwork copy(*original);
  original.reset();
  NetworkParams other = params(30, 30);
  other.sigma = 0.3;
  std::vector<std::unique_ptr<GridCellNetwork>> reuse;  // likely to land in the freed memory
  for (int k = 0; k < 3; ++k) reuse.push_back(std::make_unique<GridCellNetwork>(other));
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector2d u(0.02 * std::cos(0.1 * k), 0.02 * std::sin(0.1 * k));
    copy.step(u);
    reference.step(u);
  }
  EXPECT_EQ((copy.activity() - reference.activity()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(copy.log_scale(), reference.log_scale());
}

// Every kernel set computes the same network to rounding.
TEST(Network, SimdBackendsAgree) {
  std::vector<Eigen::VectorXd> results;
  for (const std::string& backend : simd_backends()) {
    set_simd_backend(backend);
    GridCellNetwork net(params(30, 30));
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> radius(0.0, 0.05), angle(-kPi, kPi);
    for (int k = 0; k < 400; ++k) {
      const double r = radius(rng), a = angle(rng);
      net.step({r * std::cos(a), r * std::sin(a)});
    }
    results.push_back(net.activity());
  }
  set_simd_backend("auto");
  for (size_t b = 1; b < results.size(); ++b) EXPECT_LT((results[b] - results[0]).cwiseAbs().maxCoeff(), 1e-13);
}

// The kernel from the per-class tables (|u| <= kTableShift) and from the direct formula (larger
// shifts) against the nearest-image Gaussian evaluated here, for every offset.
TEST(Network, KernelMatchesNearestImageGaussian) {
  for (const std::string& backend : simd_backends()) {
    set_simd_backend(backend);
    for (const auto& [nx, ny] : {std::pair<int, int>{30, 30}, {10, 14}, {20, 9}}) {
      GridCellNetwork net(params(nx, ny));
      std::mt19937_64 rng(nx * 31 + ny);
      std::uniform_real_distribution<double> angle(-kPi, kPi), radius(0.0, 0.4);
      const double inv_s2 = 1.0 / (net.params().sigma * net.params().sigma);
      for (int trial = 0; trial < 40; ++trial) {
        const double r = trial < 30 ? 0.15 * trial / 29.0 : radius(rng), a = angle(rng);
        const Eigen::Vector2d u(r * std::cos(a), r * std::sin(a));
        int stride = 0;
        const double* G = net.evaluate_kernel(u, &stride);
        double worst = 0.0;
        for (int fx = 0; fx < nx; ++fx)
          for (int fy = 0; fy < ny; ++fy) {
            const Eigen::Vector2d d(-static_cast<double>(fx) / nx + u.x(), -kHalfSqrt3 * fy / ny + u.y());
            const double expected = std::exp(-SheetGeometry::nearest_image(d).squaredNorm() * inv_s2);
            worst = std::max(worst, std::abs(G[fx * stride + fy] - expected) / expected);
          }
        EXPECT_LT(worst, 1e-12) << nx << "x" << ny << " |u| = " << r << " backend " << backend;
        for (int fx = 0; fx < nx; ++fx)
          for (int fy = ny; fy < stride; ++fy) EXPECT_EQ(G[fx * stride + fy], 0.0);
      }
    }
  }
  set_simd_backend("auto");
  GridCellNetwork dense(params(8, 8, Method::kDense));
  int stride = 0;
  EXPECT_THROW(dense.evaluate_kernel({0.0, 0.0}, &stride), std::logic_error);
}

// The FFT path keeps the activity unnormalized between steps; its accuracy must not depend on
// the activity's scale (large I, or a total that jumps with a large shift).
TEST(Network, FastPathAccuracyDoesNotDependOnTheActivityScale) {
  struct Case {
    int nx, ny;
    double I, T, sigma;
  };
  for (const std::string& backend : simd_backends()) {
    set_simd_backend(backend);
    for (const Case c : {Case{30, 4, 0.3, 0.0, 0.03}, Case{30, 30, 1e12, 0.0, 0.24}, Case{16, 16, 1e-9, 1e-10, 0.24},
                         Case{12, 12, 1e200, 1e199, 0.24}}) {
      NetworkParams p = params(c.nx, c.ny);
      p.I = c.I;
      p.T = c.T;
      p.sigma = c.sigma;
      GridCellNetwork fast(p);
      p.method = Method::kDense;
      GridCellNetwork dense(p);
      double worst = 0.0;
      for (int k = 0; k < 30; ++k) {
        const Eigen::Vector2d u = k % 3 == 1 ? Eigen::Vector2d(0.3, 0.1) : Eigen::Vector2d(0.01, 0.0);
        fast.step(u);
        dense.step(u);
        worst =
            std::max(worst, (fast.activity() - dense.activity()).cwiseAbs().maxCoeff() / dense.activity().maxCoeff());
      }
      EXPECT_LT(worst, 2e-11) << c.nx << "x" << c.ny << " I = " << c.I << " sigma = " << c.sigma << " " << backend;
    }
  }
  set_simd_backend("auto");
}
