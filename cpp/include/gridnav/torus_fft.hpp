// Discrete Fourier transform over the group of cell offsets of the twisted torus.
//
// The offsets (ix, iy) live in Z^2 modulo the lattice spanned by (nx, 0) and (nx/2, ny).  Its
// characters are chi_{kx,m}(ix, iy) = exp(2 pi i (kx ix / nx + (m - kx/2) iy / ny)), so the
// transform is an ordinary FFT along x, a twiddle exp(i pi kx iy / ny), and an FFT along y.
// Convolution over the group then becomes a pointwise product of spectra, exactly (see docs/model.md, eqs. 18-20).
//
// The 1-D transforms are our own batched mixed-radix Stockham FFT: every butterfly works on
// four signals at once (one SIMD vector), so a 30-point transform of 32 signals is a few
// hundred vector instructions with no per-call overhead; the loops are compiled for the
// baseline instruction set and for AVX2 + FMA and chosen at run time (gridnav/simd.hpp).
#pragma once

#include <vector>

#include "gridnav/aligned_vector.hpp"

namespace gridnav {

// Unnormalized complex DFT of length n applied to a batch of signals (see docs/model.md, eq. 25).
class BatchedFft {
 public:
  explicit BatchedFft(int n);
  int size() const { return n_; }
  const std::vector<int>& radices() const { return radices_; }

  // In place on `batch` signals, element k of signal b at k * batch + b, real and imaginary
  // parts in separate arrays.  sign = -1: X_k = sum_j x_j exp(-2 pi i jk/n); +1: the inverse
  // without 1/n.  Convenient, not fast: it copies into the padded layout below.
  void transform(double* re, double* im, int batch, int sign) const;

  // The fast form: 4 * nvec signals, element k of signal b at k * 4 nvec + b, from src into dst
  // (n * 4 nvec doubles each, plus 8 readable past the end).  scratch (same size) is
  // clobbered; src is only read and must not alias dst or scratch.
  void transform_padded(const double* src_re, const double* src_im, double* dst_re, double* dst_im, double* scratch_re,
                        double* scratch_im, int nvec, int sign) const;

 private:
  int n_;
  std::vector<int> radices_;
  std::vector<std::vector<double>> tw_re_, tw_im_, root_re_, root_im_;
};

// Forward and inverse transforms over the twisted-torus offset group (see docs/model.md, eqs. 18-23).
//
// Unpadded layouts (forward, inverse, inverse_real): spatial "x-major", (ix, iy) at ix * ny + iy;
// spectral (kx, m) at m * nx + kx.
// Padded layouts (the *_padded calls the network uses): spatial (ix, iy) at ix * y_stride() + iy;
// spectral (kx, m) at m * x_stride() + kx; the half spectrum kx <= nx/2 of a real signal at
// m * half_stride() + kx; row pairs of a real signal, (ix, r) = x(ix, 2r) + i x(ix, 2r + 1), at
// ix * pair_stride() + r.  Padding entries of inputs must be finite; every padded buffer holds
// buffer_size() doubles.
class TwistedTorusFft {
 public:
  TwistedTorusFft(int nx, int ny);
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  int x_stride() const { return x_row_stride_; }
  int y_stride() const { return y_row_stride_; }
  int half_stride() const { return half_spectrum_stride_; }
  int pair_stride() const { return y_row_stride_ / 2; }
  int buffer_size() const { return buffer_size_; }

  // In place on re, im (nx * ny each): spatial x-major in, spectral out.
  void forward(double* re, double* im) const;
  // In place: spectral in, spatial x-major out, including the 1/N normalization.
  void inverse(double* re, double* im) const;
  // Inverse of a Hermitian spectrum (the transform of a real signal), about half the work of
  // inverse(): only the columns kx <= nx/2 are transformed along y, and pairs of real rows share
  // one complex transform along x.  re, im: spectral (only kx <= nx/2 read); out: spatial
  // x-major.  See docs/model.md, eq. 23.
  void inverse_real(const double* re, const double* im, double* out) const;

  // forward() from padded spatial (in_re, in_im) to padded spectral (out_re, out_im).
  void forward_padded(const double* in_re, const double* in_im, double* out_re, double* out_im) const;
  // inverse_real() from the padded half spectrum to the padded row pairs (q_re, q_im), 1/N included.
  // Inputs and outputs of the *_padded calls must not alias each other.
  void inverse_real_padded(const double* half_re, const double* half_im, double* q_re, double* q_im) const;

  // Spectral index (unpadded) of the character -k (the complex conjugate character; see docs/model.md, eq. 21).
  int negated(int k) const { return negated_[k]; }

 private:
  int nx_, ny_;
  // Row strides of the padded layouts (multiples of 4 doubles, see the class comment):
  int x_row_stride_;          // rows along x, nx used: spectral (kx, m) at m * x_row_stride_ + kx
  int y_row_stride_;          // rows along y, ny used: spatial (ix, iy) at ix * y_row_stride_ + iy;
                              // even, so that half of it holds the row pairs
  int half_spectrum_stride_;  // rows of the half spectrum, nx/2 + 1 used: (kx, m) at m * stride + kx
  int buffer_size_;
  BatchedFft fft_x_, fft_y_;
  // Twiddles, 0 in the padding: exp(+i pi kx iy / ny) at iy * x_row_stride_ + kx (forward) and
  // exp(-i pi kx iy / ny) / N at kx * y_row_stride_ + iy (inverse); the inverse ones again for
  // kx <= nx/2 split into even and odd iy, at kx * pair_stride() + iy / 2 (inverse_real).
  AlignedVector tw_fwd_re_, tw_fwd_im_;
  AlignedVector tw_inv_re_, tw_inv_im_;
  AlignedVector tw_even_re_, tw_even_im_, tw_odd_re_, tw_odd_im_;
  std::vector<int> negated_;
  mutable AlignedVector w0_re_, w0_im_, w1_re_, w1_im_;  // scratch, reused so the working set stays small
};

}  // namespace gridnav
