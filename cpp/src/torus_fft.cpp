#include "gridnav/torus_fft.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "gridnav/constants.hpp"
#include "simd/kernels.hpp"

namespace gridnav {
namespace {

std::vector<int> factorize(int n) {
  std::vector<int> radices;
  while (n % 4 == 0) {
    radices.push_back(4);
    n /= 4;
  }
  while (n % 2 == 0) {
    radices.push_back(2);
    n /= 2;
  }
  for (int p = 3; p * p <= n; p += 2) {
    while (n % p == 0) {
      radices.push_back(p);
      n /= p;
    }
  }
  if (n > 1) radices.push_back(n);
  // A 2 and a 3 make one radix-6 stage (a twiddle-free 2 x 3 butterfly): one pass fewer.
  for (;;) {
    const auto two = std::find(radices.begin(), radices.end(), 2);
    const auto three = std::find(radices.begin(), radices.end(), 3);
    if (two == radices.end() || three == radices.end()) break;
    *two = 6;
    radices.erase(three);
  }
  // Largest radix first: the first stage's twiddles are all 1 and are skipped, so the most
  // expensive butterflies run without them.
  std::sort(radices.begin(), radices.end(), [](int a, int b) { return a > b; });
  return radices;
}

using detail::kLanes;
using detail::kSlack;
using detail::round_up;

}  // namespace

BatchedFft::BatchedFft(int n) : n_(n) {
  if (n < 1) throw std::invalid_argument("FFT length must be >= 1, got " + std::to_string(n));
  radices_ = factorize(n);
  int ns = 1;
  for (int R : radices_) {
    std::vector<double> twr(static_cast<size_t>(ns) * R), twi(twr.size()), rr(R), ri(R);
    for (int jm = 0; jm < ns; ++jm) {
      for (int r = 0; r < R; ++r) {
        const double angle = -2.0 * kPi * r * jm / (static_cast<double>(ns) * R);
        twr[static_cast<size_t>(jm) * R + r] = std::cos(angle);
        twi[static_cast<size_t>(jm) * R + r] = std::sin(angle);
      }
    }
    for (int q = 0; q < R; ++q) {
      rr[q] = std::cos(-2.0 * kPi * q / R);
      ri[q] = std::sin(-2.0 * kPi * q / R);
    }
    tw_re_.push_back(std::move(twr));
    tw_im_.push_back(std::move(twi));
    root_re_.push_back(std::move(rr));
    root_im_.push_back(std::move(ri));
    ns *= R;
  }
}

void BatchedFft::transform_padded(const double* src_re, const double* src_im, double* dst_re, double* dst_im,
                                  double* scratch_re, double* scratch_im, int nvec, int sign) const {
  // Table pointers gathered per call (not stored), so that copies of a BatchedFft stay valid.
  constexpr int kMaxStages = 32;  // > log2 of any int length
  const double* tw_re[kMaxStages];
  const double* tw_im[kMaxStages];
  const double* root_re[kMaxStages];
  const double* root_im[kMaxStages];
  const int stages = static_cast<int>(radices_.size());
  for (int s = 0; s < stages; ++s) {
    tw_re[s] = tw_re_[s].data();
    tw_im[s] = tw_im_[s].data();
    root_re[s] = root_re_[s].data();
    root_im[s] = root_im_[s].data();
  }
  const detail::FftPlan plan{n_, stages, radices_.data(), tw_re, tw_im, root_re, root_im};
  detail::kernels().fft(plan, {src_re, src_im}, {dst_re, dst_im}, {scratch_re, scratch_im}, nvec, sign);
}

void BatchedFft::transform(double* re, double* im, int batch, int sign) const {
  if (batch < 1) throw std::invalid_argument("batch must be >= 1, got " + std::to_string(batch));
  const int stride = round_up(batch, kLanes);
  const size_t size = static_cast<size_t>(n_) * stride + kSlack;
  AlignedVector sr(size, 0.0), si(size, 0.0), dr(size), di(size), wr(size), wi(size);
  for (int k = 0; k < n_; ++k)
    for (int b = 0; b < batch; ++b) {
      sr[static_cast<size_t>(k) * stride + b] = re[static_cast<size_t>(k) * batch + b];
      si[static_cast<size_t>(k) * stride + b] = im[static_cast<size_t>(k) * batch + b];
    }
  transform_padded(sr.data(), si.data(), dr.data(), di.data(), wr.data(), wi.data(), stride / kLanes, sign);
  for (int k = 0; k < n_; ++k)
    for (int b = 0; b < batch; ++b) {
      re[static_cast<size_t>(k) * batch + b] = dr[static_cast<size_t>(k) * stride + b];
      im[static_cast<size_t>(k) * batch + b] = di[static_cast<size_t>(k) * stride + b];
    }
}

TwistedTorusFft::TwistedTorusFft(int nx, int ny) : nx_(nx), ny_(ny), fft_x_(nx), fft_y_(ny) {
  if (nx < 2 || nx % 2 != 0) throw std::invalid_argument("nx must be even, got " + std::to_string(nx));
  if (ny < 1) throw std::invalid_argument("ny must be >= 1, got " + std::to_string(ny));
  x_row_stride_ = round_up(nx, kLanes);
  y_row_stride_ = 2 * round_up((ny + 1) / 2, kLanes);  // room for the row pairs of a real signal
  half_spectrum_stride_ = round_up(nx / 2 + 1, kLanes);
  buffer_size_ = std::max(x_row_stride_, half_spectrum_stride_) * y_row_stride_ + kSlack;
  const double scale = 1.0 / (static_cast<double>(nx) * ny);
  tw_fwd_re_.assign(buffer_size_, 0.0);
  tw_fwd_im_.assign(buffer_size_, 0.0);
  tw_inv_re_.assign(buffer_size_, 0.0);
  tw_inv_im_.assign(buffer_size_, 0.0);
  for (AlignedVector* t : {&tw_even_re_, &tw_even_im_, &tw_odd_re_, &tw_odd_im_}) t->assign(buffer_size_, 0.0);
  for (int kx = 0; kx < nx; ++kx) {
    for (int iy = 0; iy < ny; ++iy) {
      const double angle = kPi * kx * iy / ny;
      tw_fwd_re_[static_cast<size_t>(iy) * x_row_stride_ + kx] = std::cos(angle);
      tw_fwd_im_[static_cast<size_t>(iy) * x_row_stride_ + kx] = std::sin(angle);
      tw_inv_re_[static_cast<size_t>(kx) * y_row_stride_ + iy] = std::cos(angle) * scale;
      tw_inv_im_[static_cast<size_t>(kx) * y_row_stride_ + iy] = -std::sin(angle) * scale;
      if (kx <= nx / 2) {
        const size_t at = static_cast<size_t>(kx) * (y_row_stride_ / 2) + iy / 2;
        (iy % 2 == 0 ? tw_even_re_ : tw_odd_re_)[at] = std::cos(angle) * scale;
        (iy % 2 == 0 ? tw_even_im_ : tw_odd_im_)[at] = -std::sin(angle) * scale;
      }
    }
  }
  negated_.resize(static_cast<size_t>(nx) * ny);
  for (int m = 0; m < ny; ++m) {
    for (int kx = 0; kx < nx; ++kx) {
      // -chi_{kx,m} has frequency (-kx/nx, -(m - kx/2)/ny): kx' = -kx mod nx and
      // m' = kx'/2 + kx/2 - m (mod ny), i.e. m' = -m for kx = 0 and nx/2 - m otherwise.
      const int kxn = (nx - kx) % nx;
      const int mn = (((kx == 0 ? 0 : nx / 2) - m) % ny + ny) % ny;
      negated_[m * nx + kx] = mn * nx + kxn;
    }
  }
  for (AlignedVector* w : {&w0_re_, &w0_im_, &w1_re_, &w1_im_}) w->assign(buffer_size_, 0.0);
}

void TwistedTorusFft::forward_padded(const double* in_re, const double* in_im, double* out_re, double* out_im) const {
  const auto& k = detail::kernels();
  // Along x, batched over iy: (kx, iy) at kx * y_row_stride_ + iy.
  fft_x_.transform_padded(in_re, in_im, w0_re_.data(), w0_im_.data(), w1_re_.data(), w1_im_.data(),
                          y_row_stride_ / kLanes, -1);
  // Twiddle exp(i pi kx iy / ny) and transpose to (iy, kx) at iy * x_row_stride_ + kx (the padding
  // rows kx >= nx of the x pass are not read).
  k.transpose_twiddle({w0_re_.data(), w0_im_.data(), nx_, y_row_stride_, y_row_stride_},
                      {tw_fwd_re_.data(), tw_fwd_im_.data()},
                      {w1_re_.data(), w1_im_.data(), y_row_stride_, x_row_stride_, x_row_stride_});
  // Along y, batched over kx: (kx, m) at m * x_row_stride_ + kx.
  fft_y_.transform_padded(w1_re_.data(), w1_im_.data(), out_re, out_im, w0_re_.data(), w0_im_.data(),
                          x_row_stride_ / kLanes, -1);
}

void TwistedTorusFft::inverse_real_padded(const double* half_re, const double* half_im, double* q_re,
                                          double* q_im) const {
  const auto& k = detail::kernels();
  const int pair_row_stride = pair_stride();
  // Along y for the columns kx <= nx/2: (iy, kx) at iy * half_spectrum_stride_ + kx.
  fft_y_.transform_padded(half_re, half_im, w0_re_.data(), w0_im_.data(), w1_re_.data(), w1_im_.data(),
                          half_spectrum_stride_ / kLanes, +1);
  // Untwiddle (with 1/N) to the x-spectra of the real rows, pair rows 2r and 2r + 1 into one
  // complex signal, and fill all nx columns from Hermitian symmetry: (kx, r) at kx * pair_stride() + r.
  k.untwiddle_pack({w0_re_.data(), w0_im_.data(), ny_, nx_ / 2 + 1, half_spectrum_stride_},
                   {tw_even_re_.data(), tw_even_im_.data()}, {tw_odd_re_.data(), tw_odd_im_.data()},
                   {w1_re_.data(), w1_im_.data(), nx_, pair_row_stride, pair_row_stride});
  fft_x_.transform_padded(w1_re_.data(), w1_im_.data(), q_re, q_im, w0_re_.data(), w0_im_.data(),
                          pair_row_stride / kLanes, +1);
}

void TwistedTorusFft::forward(double* re, double* im) const {
  AlignedVector in_re(buffer_size_, 0.0), in_im(buffer_size_, 0.0), out_re(buffer_size_), out_im(buffer_size_);
  for (int ix = 0; ix < nx_; ++ix)
    for (int iy = 0; iy < ny_; ++iy) {
      in_re[static_cast<size_t>(ix) * y_row_stride_ + iy] = re[ix * ny_ + iy];
      in_im[static_cast<size_t>(ix) * y_row_stride_ + iy] = im[ix * ny_ + iy];
    }
  forward_padded(in_re.data(), in_im.data(), out_re.data(), out_im.data());
  for (int m = 0; m < ny_; ++m)
    for (int kx = 0; kx < nx_; ++kx) {
      re[m * nx_ + kx] = out_re[static_cast<size_t>(m) * x_row_stride_ + kx];
      im[m * nx_ + kx] = out_im[static_cast<size_t>(m) * x_row_stride_ + kx];
    }
}

void TwistedTorusFft::inverse(double* re, double* im) const {
  const auto& k = detail::kernels();
  AlignedVector in_re(buffer_size_, 0.0), in_im(buffer_size_, 0.0), out_re(buffer_size_), out_im(buffer_size_);
  for (int m = 0; m < ny_; ++m)
    for (int kx = 0; kx < nx_; ++kx) {
      in_re[static_cast<size_t>(m) * x_row_stride_ + kx] = re[m * nx_ + kx];
      in_im[static_cast<size_t>(m) * x_row_stride_ + kx] = im[m * nx_ + kx];
    }
  fft_y_.transform_padded(in_re.data(), in_im.data(), w0_re_.data(), w0_im_.data(), w1_re_.data(), w1_im_.data(),
                          x_row_stride_ / kLanes, +1);
  k.transpose_twiddle({w0_re_.data(), w0_im_.data(), ny_, x_row_stride_, x_row_stride_},
                      {tw_inv_re_.data(), tw_inv_im_.data()},
                      {w1_re_.data(), w1_im_.data(), x_row_stride_, y_row_stride_, y_row_stride_});
  fft_x_.transform_padded(w1_re_.data(), w1_im_.data(), out_re.data(), out_im.data(), w0_re_.data(), w0_im_.data(),
                          y_row_stride_ / kLanes, +1);
  for (int ix = 0; ix < nx_; ++ix)
    for (int iy = 0; iy < ny_; ++iy) {
      re[ix * ny_ + iy] = out_re[static_cast<size_t>(ix) * y_row_stride_ + iy];
      im[ix * ny_ + iy] = out_im[static_cast<size_t>(ix) * y_row_stride_ + iy];
    }
}

void TwistedTorusFft::inverse_real(const double* re, const double* im, double* out) const {
  AlignedVector half_re(buffer_size_, 0.0), half_im(buffer_size_, 0.0), q_re(buffer_size_), q_im(buffer_size_);
  for (int m = 0; m < ny_; ++m)
    for (int kx = 0; kx <= nx_ / 2; ++kx) {
      half_re[static_cast<size_t>(m) * half_spectrum_stride_ + kx] = re[m * nx_ + kx];
      half_im[static_cast<size_t>(m) * half_spectrum_stride_ + kx] = im[m * nx_ + kx];
    }
  inverse_real_padded(half_re.data(), half_im.data(), q_re.data(), q_im.data());
  const int pair_row_stride = pair_stride();
  for (int ix = 0; ix < nx_; ++ix)
    for (int iy = 0; iy < ny_; ++iy) {
      const size_t at = static_cast<size_t>(ix) * pair_row_stride + iy / 2;
      out[ix * ny_ + iy] = iy % 2 == 0 ? q_re[at] : q_im[at];
    }
}

}  // namespace gridnav
