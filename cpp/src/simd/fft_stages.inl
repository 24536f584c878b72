// The batched mixed-radix Stockham FFT of KernelSet::fft: butterflies (codelets) of radix 2 to 6,
// one stage of any radix, fixed-length whole transforms for common lengths, and the stage loop.
// Part of the per-instruction-set kernels: included by kernels_impl.inl only (see there).
#pragma once

#include "kernels.hpp"
#include "vector4.inl"

namespace gridnav::detail::GRIDNAV_SIMD_NS {
namespace {

constexpr double kS3 = 0.86602540378443864676;    // sin(2 pi / 3)
constexpr double kC5a = 0.30901699437494742410;   // cos(2 pi / 5)
constexpr double kC5b = -0.80901699437494742410;  // cos(4 pi / 5)
constexpr double kS5a = 0.95105651629515357212;   // sin(2 pi / 5)
constexpr double kS5b = 0.58778525229247312917;   // sin(4 pi / 5)

template <int N>
struct Length {
  static constexpr int value = N;
};

// R-point DFT of (ar, ai) in place; sg = -1 forward, +1 backward.
template <int R>
inline void dft(vd* ar, vd* ai, double sg) {
  if constexpr (R == 2) {
    const vd r0 = ar[0] + ar[1], i0 = ai[0] + ai[1];
    ar[1] = ar[0] - ar[1];
    ai[1] = ai[0] - ai[1];
    ar[0] = r0;
    ai[0] = i0;
  } else if constexpr (R == 3) {
    const vd c = splat(sg * kS3);
    const vd tr = ar[1] + ar[2], ti = ai[1] + ai[2];
    const vd ur = (ar[1] - ar[2]) * c, ui = (ai[1] - ai[2]) * c;
    const vd mr = ar[0] - 0.5 * tr, mi = ai[0] - 0.5 * ti;
    ar[0] = ar[0] + tr;
    ai[0] = ai[0] + ti;
    ar[1] = mr - ui;
    ai[1] = mi + ur;
    ar[2] = mr + ui;
    ai[2] = mi - ur;
  } else if constexpr (R == 4) {
    const vd s = splat(sg);
    const vd t0r = ar[0] + ar[2], t0i = ai[0] + ai[2];
    const vd t1r = ar[0] - ar[2], t1i = ai[0] - ai[2];
    const vd t2r = ar[1] + ar[3], t2i = ai[1] + ai[3];
    const vd t3r = (ai[3] - ai[1]) * s, t3i = (ar[1] - ar[3]) * s;  // (x1 - x3) * i * sign
    ar[0] = t0r + t2r;
    ai[0] = t0i + t2i;
    ar[1] = t1r + t3r;
    ai[1] = t1i + t3i;
    ar[2] = t0r - t2r;
    ai[2] = t0i - t2i;
    ar[3] = t1r - t3r;
    ai[3] = t1i - t3i;
  } else if constexpr (R == 5) {
    const vd sa = splat(sg * kS5a), sb = splat(sg * kS5b);
    const vd s1r = ar[1] + ar[4], s1i = ai[1] + ai[4];
    const vd d1r = ar[1] - ar[4], d1i = ai[1] - ai[4];
    const vd s2r = ar[2] + ar[3], s2i = ai[2] + ai[3];
    const vd d2r = ar[2] - ar[3], d2i = ai[2] - ai[3];
    const vd p1r = ar[0] + kC5a * s1r + kC5b * s2r, p1i = ai[0] + kC5a * s1i + kC5b * s2i;
    const vd p2r = ar[0] + kC5b * s1r + kC5a * s2r, p2i = ai[0] + kC5b * s1i + kC5a * s2i;
    const vd q1r = sa * d1r + sb * d2r, q1i = sa * d1i + sb * d2i;
    const vd q2r = sb * d1r - sa * d2r, q2i = sb * d1i - sa * d2i;
    ar[0] = ar[0] + s1r + s2r;
    ai[0] = ai[0] + s1i + s2i;
    ar[1] = p1r - q1i;
    ai[1] = p1i + q1r;
    ar[4] = p1r + q1i;
    ai[4] = p1i - q1r;
    ar[2] = p2r - q2i;
    ai[2] = p2i + q2r;
    ar[3] = p2r + q2i;
    ai[3] = p2i - q2r;
  } else if constexpr (R == 6) {
    // Good-Thomas 6 = 2 x 3: no internal twiddles.  Inputs (3 n1 + 2 n2) mod 6 form two 3-point
    // DFTs; 2-point DFTs across them give outputs (3 k1 + 4 k2) mod 6.
    vd er[3] = {ar[0], ar[2], ar[4]}, ei[3] = {ai[0], ai[2], ai[4]};
    vd orr[3] = {ar[3], ar[5], ar[1]}, oi[3] = {ai[3], ai[5], ai[1]};
    dft<3>(er, ei, sg);
    dft<3>(orr, oi, sg);
    ar[0] = er[0] + orr[0];
    ai[0] = ei[0] + oi[0];
    ar[3] = er[0] - orr[0];
    ai[3] = ei[0] - oi[0];
    ar[4] = er[1] + orr[1];
    ai[4] = ei[1] + oi[1];
    ar[1] = er[1] - orr[1];
    ai[1] = ei[1] - oi[1];
    ar[2] = er[2] + orr[2];
    ai[2] = ei[2] + oi[2];
    ar[5] = er[2] - orr[2];
    ai[5] = ei[2] - oi[2];
  }
}

// Where a Stockham stage runs: on a batch of n rows of row = 4 nvec doubles, after stages whose
// radices multiply to ns, in direction sg (-1 forward, +1 backward).
struct StageShape {
  int n, ns, nvec;
  long row;
  double sg;
};

// One Stockham stage of radix R: reads element j + r n/R, twiddles it by tw[jm R + r],
// applies the R-point DFT and writes element (j / ns) ns R + jm + q ns, jm = j % ns.
template <int R>
void radix_stage(ConstComplexPtr src, ComplexPtr dst, StageShape shape, ConstComplexPtr tw) {
  const double *sr = src.re, *si = src.im, *twr = tw.re, *twi = tw.im;
  double *dr = dst.re, *di = dst.im;
  const int ns = shape.ns, nvec = shape.nvec;
  const long row = shape.row;
  const double sg = shape.sg;
  const int stride = shape.n / R;
  int jm = 0, block = 0;  // j % ns and (j / ns) ns R, counted instead of divided
  for (int j = 0; j < stride; ++j, ++jm) {
    if (jm == ns) {
      jm = 0;
      block += ns * R;
    }
    const long dst0 = static_cast<long>(block + jm);
    vd wr[R], wi[R];
    for (int r = 0; r < R; ++r) {  // the table is the forward one; conjugate it for sg = +1
      wr[r] = splat(twr[jm * R + r]);
      wi[r] = splat(-sg * twi[jm * R + r]);
    }
    const bool twiddled = ns > 1;  // the first stage's twiddles are all exp(0)
    for (int v = 0; v < nvec; ++v) {
      vd ar[R], ai[R];
      for (int r = 0; r < R; ++r) {
        const long at = (j + static_cast<long>(r) * stride) * row + kLanes * v;
        ar[r] = load(sr + at);
        ai[r] = load(si + at);
      }
      if (twiddled) {
        for (int r = 1; r < R; ++r) {
          const vd pr = ar[r], pi = ai[r];
          ar[r] = pr * wr[r] - pi * wi[r];
          ai[r] = pr * wi[r] + pi * wr[r];
        }
      }
      dft<R>(ar, ai, sg);
      for (int q = 0; q < R; ++q) {
        const long at = (dst0 + static_cast<long>(q) * ns) * row + kLanes * v;
        store(dr + at, ar[q]);
        store(di + at, ai[q]);
      }
    }
  }
}

// Any radix R: O(R^2) per butterfly, roots exp(-2 pi i q / R) at [q].
void generic_stage(ConstComplexPtr src, ComplexPtr dst, StageShape shape, int R, ConstComplexPtr tw,
                   ConstComplexPtr roots) {
  const double *sr = src.re, *si = src.im, *twr = tw.re, *twi = tw.im, *rootr = roots.re, *rooti = roots.im;
  double *dr = dst.re, *di = dst.im;
  const int ns = shape.ns, nvec = shape.nvec;
  const long row = shape.row;
  const double sg = shape.sg;
  const int stride = shape.n / R;
  for (int j = 0; j < stride; ++j) {
    const int jm = j % ns;
    const long dst0 = static_cast<long>((j / ns) * ns * R + jm);
    for (int v = 0; v < nvec; ++v) {
      for (int q = 0; q < R; ++q) {
        vd accr = splat(0.0), acci = splat(0.0);
        for (int r = 0; r < R; ++r) {
          const long at = (j + static_cast<long>(r) * stride) * row + kLanes * v;
          const int e = (r * q) % R;
          // w = twiddle * root, both conjugated for sg = +1
          const double w_re = twr[jm * R + r] * rootr[e] - twi[jm * R + r] * rooti[e];
          const double w_im = -sg * (twr[jm * R + r] * rooti[e] + twi[jm * R + r] * rootr[e]);
          const vd xr = load(sr + at), xi = load(si + at);
          accr += xr * w_re - xi * w_im;
          acci += xr * w_im + xi * w_re;
        }
        const long at = (dst0 + static_cast<long>(q) * ns) * row + kLanes * v;
        store(dr + at, accr);
        store(di + at, acci);
      }
    }
  }
}

// ---- Fixed-length transforms ------------------------------------------------------------
// For common lengths the whole transform of one SIMD column runs with compile-time indices:
// the first stage reads the batch, the middle stages work in a small local buffer that stays in
// L1, the last stage writes the batch.  Same arithmetic as radix_stage, fewer address
// computations and loads/stores (measured 30% faster at n = 30 on the batch of 32 signals).

// Compile-time twin of the plan's factorization (torus_fft.cpp): 4s, 2s, odd primes, one 6 per
// (2, 3) pair, largest first.
struct Radices {
  int count = 0;
  int r[16] = {};
};
constexpr Radices factorize_ct(int n) {
  Radices f;
  while (n % 4 == 0) {
    f.r[f.count++] = 4;
    n /= 4;
  }
  while (n % 2 == 0) {
    f.r[f.count++] = 2;
    n /= 2;
  }
  for (int p = 3; p * p <= n; p += 2)
    while (n % p == 0) {
      f.r[f.count++] = p;
      n /= p;
    }
  if (n > 1) f.r[f.count++] = n;
  for (;;) {
    int two = -1, three = -1;
    for (int i = 0; i < f.count; ++i) {
      if (f.r[i] == 2 && two < 0) two = i;
      if (f.r[i] == 3 && three < 0) three = i;
    }
    if (two < 0 || three < 0) break;
    f.r[two] = 6;
    for (int i = three; i + 1 < f.count; ++i) f.r[i] = f.r[i + 1];
    --f.count;
  }
  for (int i = 0; i < f.count; ++i)  // insertion sort, descending
    for (int j = i; j > 0 && f.r[j] > f.r[j - 1]; --j) {
      const int t = f.r[j];
      f.r[j] = f.r[j - 1];
      f.r[j - 1] = t;
    }
  return f;
}

#if defined(__clang__)
#define GN_UNROLL _Pragma("unroll")
#else
#define GN_UNROLL _Pragma("GCC unroll 64")
#endif

template <int N, int R, int NS>
inline void fixed_stage(const double* __restrict sr, const double* __restrict si, long srow, double* __restrict dr,
                        double* __restrict di, long drow, const double* twr, const double* twi, double sg) {
  constexpr int stride = N / R;
  GN_UNROLL
  for (int j = 0; j < stride; ++j) {
    const int jm = j % NS;
    const int dst0 = (j / NS) * NS * R + jm;
    vd xr[R], xi[R];
    GN_UNROLL
    for (int r = 0; r < R; ++r) {
      xr[r] = load(sr + srow * (j + r * stride));
      xi[r] = load(si + srow * (j + r * stride));
    }
    if (jm != 0) {
      GN_UNROLL
      for (int r = 1; r < R; ++r) {
        const vd wr = splat(twr[jm * R + r]), wi = splat(-sg * twi[jm * R + r]);
        const vd pr = xr[r], pi = xi[r];
        xr[r] = pr * wr - pi * wi;
        xi[r] = pr * wi + pi * wr;
      }
    }
    dft<R>(xr, xi, sg);
    GN_UNROLL
    for (int q = 0; q < R; ++q) {
      store(dr + drow * (dst0 + q * NS), xr[q]);
      store(di + drow * (dst0 + q * NS), xi[q]);
    }
  }
}

// Stages S.. of one column: from src with row stride srow to the local buffer buf, or to dst
// (row stride drow) for the last stage.
template <int N, int S, int NS>
inline void fixed_stages(ConstComplexPtr src, long srow, ComplexPtr dst, long drow, ComplexPtr buf, const FftPlan& plan,
                         double sg) {
  constexpr Radices F = factorize_ct(N);
  constexpr int R = F.r[S];
  if constexpr (S + 1 == F.count) {
    fixed_stage<N, R, NS>(src.re, src.im, srow, dst.re, dst.im, drow, plan.tw_re[S], plan.tw_im[S], sg);
  } else {
    // Ping-pong between the two halves of the local buffer.
    const ComplexPtr out{buf.re + (S % 2) * N * kLanes, buf.im + (S % 2) * N * kLanes};
    fixed_stage<N, R, NS>(src.re, src.im, srow, out.re, out.im, kLanes, plan.tw_re[S], plan.tw_im[S], sg);
    fixed_stages<N, S + 1, NS * R>({out.re, out.im}, kLanes, dst, drow, buf, plan, sg);
  }
}

// One column at a time; ROWV (the batch's row stride in vectors) is a compile-time constant
// so that every load and store has a constant offset (with a run-time stride the offsets
// spill, which cost 30 % here).  noinline: folded into fft() next to the other lengths it
// compiles to worse code.
template <int N, int ROWV>
__attribute__((noinline)) void fixed_fft(const FftPlan& plan, ConstComplexPtr src, ComplexPtr dst, int nvec,
                                         double sg) {
  constexpr long row = static_cast<long>(kLanes) * ROWV;
  for (int v = 0; v < nvec; ++v) {
    alignas(32) double buf_re[2 * N * kLanes], buf_im[2 * N * kLanes];
    fixed_stages<N, 0, 1>({src.re + kLanes * v, src.im + kLanes * v}, row, {dst.re + kLanes * v, dst.im + kLanes * v},
                          row, {buf_re, buf_im}, plan, sg);
  }
}

#undef GN_UNROLL

template <int N>
constexpr bool fixed_fits() {  // radices with butterflies above
  constexpr Radices F = factorize_ct(N);
  for (int i = 0; i < F.count; ++i)
    if (F.r[i] > 6) return false;
  return true;
}

template <int N, int ROWV>
struct Shape {};

// Runs the fixed-length transform when (plan.n, nvec) is one of the Shapes (and the plan's
// radices agree with the compile-time ones).
template <int... Ns, int... Rs>
bool try_fixed_fft(const FftPlan& plan, ConstComplexPtr src, ComplexPtr dst, int nvec, double sg, Shape<Ns, Rs>...) {
  static_assert((fixed_fits<Ns>() && ...), "fixed lengths must factor into radices 2..6");
  bool done = false;
  auto attempt = [&](auto length, auto rowv) {
    constexpr int N = decltype(length)::value;
    constexpr int ROWV = decltype(rowv)::value;
    if (done || plan.n != N || nvec != ROWV) return;
    constexpr Radices F = factorize_ct(N);
    if (plan.stages != F.count) return;
    for (int i = 0; i < F.count; ++i)
      if (plan.radices[i] != F.r[i]) return;
    fixed_fft<N, ROWV>(plan, src, dst, nvec, sg);
    done = true;
  };
  (attempt(Length<Ns>{}, Length<Rs>{}), ...);
  return done;
}

void fft(const FftPlan& plan, ConstComplexPtr src, ComplexPtr dst, ComplexPtr scratch, int nvec, int sign) {
  const double sg = sign > 0 ? 1.0 : -1.0;
  if (plan.stages == 0) {  // n = 1
    for (int b = 0; b < kLanes * nvec; ++b) {
      dst.re[b] = src.re[b];
      dst.im[b] = src.im[b];
    }
    return;
  }
#if GRIDNAV_SIMD_WIDE  // with pairs of 128-bit registers the local buffers cost more than they save
  // The shapes a square sheet of common side uses (x and y transforms forward, y on the half
  // spectrum and x on the row pairs backward); the default 30 x 30 needs (30, 8) and (30, 4).
  if (try_fixed_fft(plan, src, dst, nvec, sg, Shape<30, 8>{}, Shape<30, 4>{}, Shape<32, 8>{}, Shape<32, 5>{},
                    Shape<32, 4>{}, Shape<64, 16>{}, Shape<64, 9>{}, Shape<64, 8>{}, Shape<16, 4>{}, Shape<16, 3>{},
                    Shape<16, 2>{}, Shape<20, 6>{}, Shape<20, 5>{}, Shape<20, 3>{}, Shape<24, 6>{}, Shape<24, 4>{},
                    Shape<24, 3>{}, Shape<40, 10>{}, Shape<40, 6>{}, Shape<40, 5>{}, Shape<48, 12>{}, Shape<48, 7>{},
                    Shape<48, 6>{}, Shape<60, 16>{}, Shape<60, 15>{}, Shape<60, 8>{}))
    return;
#endif
  ConstComplexPtr in = src;
  StageShape shape{plan.n, 1, nvec, static_cast<long>(kLanes) * nvec, sg};
  for (int s = 0; s < plan.stages; ++s) {
    // Alternate so that the last stage writes dst.
    const bool to_dst = (plan.stages - 1 - s) % 2 == 0;
    const ComplexPtr out = to_dst ? dst : scratch;
    const int R = plan.radices[s];
    const ConstComplexPtr tw{plan.tw_re[s], plan.tw_im[s]};
    switch (R) {
      case 2:
        radix_stage<2>(in, out, shape, tw);
        break;
      case 3:
        radix_stage<3>(in, out, shape, tw);
        break;
      case 4:
        radix_stage<4>(in, out, shape, tw);
        break;
      case 5:
        radix_stage<5>(in, out, shape, tw);
        break;
      case 6:
        radix_stage<6>(in, out, shape, tw);
        break;
      default:
        generic_stage(in, out, shape, R, tw, {plan.root_re[s], plan.root_im[s]});
    }
    shape.ns *= R;
    in = {out.re, out.im};
  }
}

}  // namespace
}  // namespace gridnav::detail::GRIDNAV_SIMD_NS
