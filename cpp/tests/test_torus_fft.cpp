#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "gridnav/sheet.hpp"
#include "gridnav/simd.hpp"
#include "gridnav/torus_fft.hpp"

using gridnav::BatchedFft;
using gridnav::TwistedTorusFft;

namespace {

// Runs a test body once per kernel set this CPU supports ("avx2" and "generic" on x86-64).
class PerBackend {
 public:
  explicit PerBackend(const std::string& name) { gridnav::set_simd_backend(name); }
  ~PerBackend() { gridnav::set_simd_backend("auto"); }
};

// Direct DFT of `batch` interleaved signals (element k of signal b at k * batch + b) against
// BatchedFft::transform, both directions.
void expect_matches_direct_dft(int n, int batch, std::uint64_t seed) {
  BatchedFft fft(n);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  std::vector<double> re(static_cast<size_t>(n) * batch), im(re.size());
  for (auto& x : re) x = g(rng);
  for (auto& x : im) x = g(rng);
  for (int sign : {-1, 1}) {
    std::vector<double> r = re, i = im;
    fft.transform(r.data(), i.data(), batch, sign);
    double worst = 0.0;
    for (int b = 0; b < batch; ++b)
      for (int k = 0; k < n; ++k) {
        std::complex<double> acc = 0.0;
        for (int j = 0; j < n; ++j)
          acc += std::complex<double>(re[j * batch + b], im[j * batch + b]) *
                 std::polar(1.0, sign * 2.0 * gridnav::kPi * j * k / n);
        worst = std::max(worst, std::abs(acc - std::complex<double>(r[k * batch + b], i[k * batch + b])));
      }
    EXPECT_LT(worst, 1e-12 * n) << "n = " << n << ", batch = " << batch << ", sign = " << sign << ", backend "
                                << gridnav::simd_backend();
  }
}

}  // namespace

class BatchedFftVsNaive : public ::testing::TestWithParam<std::tuple<int, std::string>> {};

TEST_P(BatchedFftVsNaive, MatchesDirectDft) {
  const auto [n, backend] = GetParam();
  PerBackend use(backend);
  expect_matches_direct_dft(n, 5, n);
}

// Every (length, row stride) with a fixed-length kernel (simd/fft_stages.inl) and its neighbours,
// which take the general staged path.
TEST(BatchedFft, FixedLengthKernelsMatchDirectDft) {
  for (const std::string& backend : gridnav::simd_backends()) {
    PerBackend use(backend);
    for (int n : {16, 20, 24, 30, 32, 40, 48, 60, 64})
      for (int vectors = 1; vectors <= 16; ++vectors) expect_matches_direct_dft(n, 4 * vectors - 1, 31 * n + vectors);
  }
}

TEST(Simd, BackendsCanBeSelectedAndBadNamesAreRejected) {
  const std::vector<std::string> names = gridnav::simd_backends();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.back(), "generic");
  for (const std::string& name : names) {
    gridnav::set_simd_backend(name);
    EXPECT_EQ(gridnav::simd_backend(), name);
  }
  gridnav::set_simd_backend("auto");
  EXPECT_EQ(gridnav::simd_backend(), names.front());
  EXPECT_THROW(gridnav::set_simd_backend("sse9"), std::invalid_argument);
  EXPECT_EQ(gridnav::simd_backend(), names.front());
}

INSTANTIATE_TEST_SUITE_P(
    Lengths, BatchedFftVsNaive,
    ::testing::Combine(::testing::Values(1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 16, 18, 30, 36, 45, 49, 60, 64, 77, 128),
                       ::testing::ValuesIn(gridnav::simd_backends())),
    [](const auto& info) { return "n" + std::to_string(std::get<0>(info.param)) + "_" + std::get<1>(info.param); });

struct TorusSize {
  int nx, ny;
};
class TwistedConvolution : public ::testing::TestWithParam<std::tuple<TorusSize, std::string>> {};

// Direct convolution over the offset group Z^2 / <(nx, 0), (nx/2, ny)>.
static int group_add(int nx, int ny, int ax, int ay, int bx, int by) {
  int x = ax + bx, y = ay + by;
  while (y >= ny) {
    y -= ny;
    x -= nx / 2;
  }
  x = ((x % nx) + nx) % nx;
  return x * ny + y;  // x-major
}

TEST_P(TwistedConvolution, SpectralProductEqualsGroupConvolution) {
  const auto [nx, ny] = std::get<0>(GetParam());
  PerBackend use(std::get<1>(GetParam()));
  const int n = nx * ny;
  TwistedTorusFft fft(nx, ny);
  std::mt19937_64 rng(nx * 100 + ny);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> f(n), h(n);
  for (auto& x : f) x = u(rng);
  for (auto& x : h) x = u(rng);
  std::vector<double> direct(n, 0.0);
  for (int ax = 0; ax < nx; ++ax)
    for (int ay = 0; ay < ny; ++ay)
      for (int bx = 0; bx < nx; ++bx)
        for (int by = 0; by < ny; ++by) direct[group_add(nx, ny, ax, ay, bx, by)] += f[ax * ny + ay] * h[bx * ny + by];
  std::vector<double> fr = f, fi(n, 0.0), hr = h, hi(n, 0.0);
  fft.forward(fr.data(), fi.data());
  fft.forward(hr.data(), hi.data());
  std::vector<double> pr(n), pi(n);
  for (int k = 0; k < n; ++k) {
    const auto p = std::complex<double>(fr[k], fi[k]) * std::complex<double>(hr[k], hi[k]);
    pr[k] = p.real();
    pi[k] = p.imag();
    // negated index: the spectrum of a real signal is Hermitian
    EXPECT_NEAR(fr[fft.negated(k)], fr[k], 1e-9);
    EXPECT_NEAR(fi[fft.negated(k)], -fi[k], 1e-9);
  }
  fft.inverse(pr.data(), pi.data());
  for (int l = 0; l < n; ++l) {
    EXPECT_NEAR(pr[l], direct[l], 1e-9 * n);
    EXPECT_NEAR(pi[l], 0.0, 1e-9 * n);
  }
}
INSTANTIATE_TEST_SUITE_P(Sizes, TwistedConvolution,
                         ::testing::Combine(::testing::Values(TorusSize{4, 4}, TorusSize{6, 5}, TorusSize{8, 6},
                                                              TorusSize{10, 7}, TorusSize{12, 12}, TorusSize{30, 30},
                                                              TorusSize{8, 9}, TorusSize{32, 20}, TorusSize{20, 9}),
                                            ::testing::ValuesIn(gridnav::simd_backends())),
                         [](const auto& info) {
                           const TorusSize t = std::get<0>(info.param);
                           return std::to_string(t.nx) + "x" + std::to_string(t.ny) + "_" + std::get<1>(info.param);
                         });

TEST_P(TwistedConvolution, RealInverseEqualsComplexInverseForHermitianSpectra) {
  const auto [nx, ny] = std::get<0>(GetParam());
  PerBackend use(std::get<1>(GetParam()));
  const int n = nx * ny;
  TwistedTorusFft fft(nx, ny);
  std::mt19937_64 rng(nx * 7 + ny);
  std::normal_distribution<double> g;
  std::vector<double> x(n);
  for (auto& v : x) v = g(rng);
  std::vector<double> re = x, im(n, 0.0);
  fft.forward(re.data(), im.data());  // Hermitian spectrum of a real signal
  std::vector<double> re2 = re, im2 = im, out(n);
  fft.inverse(re.data(), im.data());
  fft.inverse_real(re2.data(), im2.data(), out.data());
  for (int l = 0; l < n; ++l) {
    EXPECT_NEAR(out[l], x[l], 1e-12 * n);
    EXPECT_NEAR(out[l], re[l], 1e-12 * n);
  }
}

// The transforms reuse scratch buffers whose padding rows they never write.  A non-finite value
// left there by an earlier call must not reach later results.
TEST(TwistedTorusFft, LeftoversInScratchDoNotReachResults) {
  for (const std::string& backend : gridnav::simd_backends()) {
    PerBackend use(backend);
    for (const auto& [nx, ny] :
         {TorusSize{8, 5}, TorusSize{30, 7}, TorusSize{30, 9}, TorusSize{10, 6}, TorusSize{30, 30}, TorusSize{6, 13}}) {
      const int n = nx * ny;
      TwistedTorusFft used(nx, ny), fresh(nx, ny);
      std::vector<double> poison_re(n, 1.0), poison_im(n, 0.0);
      poison_re[n / 2] = std::nan("");
      used.forward(poison_re.data(), poison_im.data());  // scratch now holds NaN
      std::vector<double> spectrum_re(n), spectrum_im(n, 0.0);
      for (int l = 0; l < n; ++l) spectrum_re[l] = std::sin(0.37 * l);
      fresh.forward(spectrum_re.data(), spectrum_im.data());  // a Hermitian spectrum
      std::vector<double> out_used(n), out_fresh(n);
      used.inverse_real(spectrum_re.data(), spectrum_im.data(), out_used.data());
      fresh.inverse_real(spectrum_re.data(), spectrum_im.data(), out_fresh.data());
      for (int l = 0; l < n; ++l) ASSERT_EQ(out_used[l], out_fresh[l]) << nx << "x" << ny << " " << backend;
      used.forward(poison_re.data(), poison_im.data());
      std::vector<double> x_used(n), y_used(n, 0.0), x_fresh(n), y_fresh(n, 0.0);
      for (int l = 0; l < n; ++l) x_used[l] = x_fresh[l] = std::cos(0.11 * l);
      used.forward(x_used.data(), y_used.data());
      fresh.forward(x_fresh.data(), y_fresh.data());
      for (int l = 0; l < n; ++l) {
        ASSERT_EQ(x_used[l], x_fresh[l]) << nx << "x" << ny << " " << backend;
        ASSERT_EQ(y_used[l], y_fresh[l]) << nx << "x" << ny << " " << backend;
      }
    }
  }
}
