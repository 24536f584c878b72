// Implementation of KernelSet (see kernels.hpp), included once per instruction set with
// GRIDNAV_SIMD_NS naming the namespace and GRIDNAV_SIMD_NAME the set.  No standard library
// headers on purpose (only the compiler's intrinsics): everything here has internal linkage or
// lives in GRIDNAV_SIMD_NS.
#include "kernels.hpp"

#if GRIDNAV_SIMD_WIDE
#include <immintrin.h>  // always-inline intrinsics only: no out-of-line definitions to share
#endif

// 32-byte vectors passed between internal functions without AVX: no ABI is exposed.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace gridnav::detail::GRIDNAV_SIMD_NS {
namespace {

#if GRIDNAV_SIMD_WIDE
// One 256-bit vector.
typedef double vd __attribute__((vector_size(32)));
typedef long long vi __attribute__((vector_size(32)));

inline vd load(const double* p) {
  vd v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
inline void store(double* p, vd v) { __builtin_memcpy(p, &v, sizeof v); }
inline vd splat(double x) { return vd{x, x, x, x}; }
inline vd vmax(vd a, vd b) { return a > b ? a : b; }
inline double hsum(vd x) { return (x[0] + x[1]) + (x[2] + x[3]); }
// {lo[0], lo[1], hi[0], hi[1]}: two 128-bit loads, no lane-crossing shuffle.
inline vd load_pair(const double* lo, const double* hi) {
  return (vd)_mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(lo)), _mm_loadu_pd(hi), 1);
}
// lo[0..1] = v[0..1], hi[0..1] = v[2..3].
inline void store_pair(double* lo, double* hi, vd v) {
  _mm_storeu_pd(lo, _mm256_castpd256_pd128((__m256d)v));
  _mm_storeu_pd(hi, _mm256_extractf128_pd((__m256d)v, 1));
}
// Lanes i0..i3 of the 8 lanes (a, b).
template <int i0, int i1, int i2, int i3>
inline vd shuffle(vd a, vd b) {
#if defined(__clang__)
  return __builtin_shufflevector(a, b, i0, i1, i2, i3);
#else
  return __builtin_shuffle(a, b, vi{i0, i1, i2, i3});
#endif
}
#else
// Two 128-bit vectors: compilers lower a 256-bit generic vector poorly without AVX, so the
// 4-lane type is spelled out as a pair of SSE2 / NEON registers.
typedef double v2 __attribute__((vector_size(16)));
typedef long long v2i __attribute__((vector_size(16)));
struct vd {
  v2 lo, hi;
};
inline vd operator+(vd a, vd b) { return {a.lo + b.lo, a.hi + b.hi}; }
inline vd operator-(vd a, vd b) { return {a.lo - b.lo, a.hi - b.hi}; }
inline vd operator*(vd a, vd b) { return {a.lo * b.lo, a.hi * b.hi}; }
inline vd operator*(double s, vd a) { return {s * a.lo, s * a.hi}; }
inline vd operator*(vd a, double s) { return {a.lo * s, a.hi * s}; }
inline vd& operator+=(vd& a, vd b) { return a = a + b; }
inline vd load(const double* p) {
  vd v;
  __builtin_memcpy(&v.lo, p, sizeof v.lo);
  __builtin_memcpy(&v.hi, p + 2, sizeof v.hi);
  return v;
}
inline void store(double* p, vd v) {
  __builtin_memcpy(p, &v.lo, sizeof v.lo);
  __builtin_memcpy(p + 2, &v.hi, sizeof v.hi);
}
inline vd splat(double x) { return {v2{x, x}, v2{x, x}}; }
inline vd vmax(vd a, vd b) { return {a.lo > b.lo ? a.lo : b.lo, a.hi > b.hi ? a.hi : b.hi}; }
inline double hsum(vd x) { return (x.lo[0] + x.lo[1]) + (x.hi[0] + x.hi[1]); }
inline vd load_pair(const double* lo, const double* hi) {
  vd v;
  __builtin_memcpy(&v.lo, lo, sizeof v.lo);
  __builtin_memcpy(&v.hi, hi, sizeof v.hi);
  return v;
}
inline void store_pair(double* lo, double* hi, vd v) {
  __builtin_memcpy(lo, &v.lo, sizeof v.lo);
  __builtin_memcpy(hi, &v.hi, sizeof v.hi);
}
template <int i>
inline v2 half(vd a, vd b) {  // the 128-bit half that holds lane i of (a, b)
  if constexpr (i < 2) return a.lo;
  else if constexpr (i < 4) return a.hi;
  else if constexpr (i < 6) return b.lo;
  else return b.hi;
}
template <int i, int j>
inline v2 pick(vd a, vd b) {  // lanes i and j of (a, b)
#if defined(__clang__)
  return __builtin_shufflevector(half<i>(a, b), half<j>(a, b), i % 2, 2 + j % 2);
#else
  return __builtin_shuffle(half<i>(a, b), half<j>(a, b), v2i{i % 2, 2 + j % 2});
#endif
}
template <int i0, int i1, int i2, int i3>
inline vd shuffle(vd a, vd b) {
  return {pick<i0, i1>(a, b), pick<i2, i3>(a, b)};
}
#endif

// {p[3], p[2], p[1], p[0]} without a lane-crossing shuffle.
inline vd load_reversed(const double* p) {
  const vd swapped = load_pair(p + 2, p);
  return shuffle<1, 0, 3, 2>(swapped, swapped);
}

// The 4 x 4 block with rows at q0..q3, transposed: c_i is its column i.  Half-row loads and
// in-lane unpacks only (lane-crossing shuffles are slow on some AVX2 cores).
inline void load_transposed4(const double* q0, const double* q1, const double* q2, const double* q3, vd& c0, vd& c1,
                             vd& c2, vd& c3) {
  const vd t0 = load_pair(q0, q2), t1 = load_pair(q1, q3);
  const vd t2 = load_pair(q0 + 2, q2 + 2), t3 = load_pair(q1 + 2, q3 + 2);
  c0 = shuffle<0, 4, 2, 6>(t0, t1);
  c1 = shuffle<1, 5, 3, 7>(t0, t1);
  c2 = shuffle<0, 4, 2, 6>(t2, t3);
  c3 = shuffle<1, 5, 3, 7>(t2, t3);
}
inline void load_transposed4(const double* p, long s, vd& c0, vd& c1, vd& c2, vd& c3) {
  load_transposed4(p, p + s, p + 2 * s, p + 3 * s, c0, c1, c2, c3);
}

// Stands in for rows that do not exist, so that padding never enters a result.
alignas(32) constexpr double kZeroRow[4] = {0.0, 0.0, 0.0, 0.0};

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

// One Stockham stage of radix R: reads element j + r n/R, twiddles it by tw[jm R + r],
// applies the R-point DFT and writes element (j / ns) ns R + jm + q ns, jm = j % ns.
template <int R>
void radix_stage(const double* sr, const double* si, double* dr, double* di, int n, int ns, int nvec, long row,
                 double sg, const double* twr, const double* twi) {
  const int stride = n / R;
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
void generic_stage(const double* sr, const double* si, double* dr, double* di, int n, int ns, int nvec, long row,
                   double sg, int R, const double* twr, const double* twi, const double* rootr, const double* rooti) {
  const int stride = n / R;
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
  while (n % 4 == 0) { f.r[f.count++] = 4; n /= 4; }
  while (n % 2 == 0) { f.r[f.count++] = 2; n /= 2; }
  for (int p = 3; p * p <= n; p += 2)
    while (n % p == 0) { f.r[f.count++] = p; n /= p; }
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

// Stages S.. of one column: from (sr, si) with row stride srow to the local buffer, or to the
// batch (dr, di, drow) for the last stage.
template <int N, int S, int NS>
inline void fixed_stages(const double* sr, const double* si, long srow, double* dr, double* di, long drow,
                         double* buf_re, double* buf_im, const FftPlan& plan, double sg) {
  constexpr Radices F = factorize_ct(N);
  constexpr int R = F.r[S];
  if constexpr (S + 1 == F.count) {
    fixed_stage<N, R, NS>(sr, si, srow, dr, di, drow, plan.tw_re[S], plan.tw_im[S], sg);
  } else {
    // Ping-pong between the two halves of the local buffer.
    double* out_re = buf_re + (S % 2) * N * kLanes;
    double* out_im = buf_im + (S % 2) * N * kLanes;
    fixed_stage<N, R, NS>(sr, si, srow, out_re, out_im, kLanes, plan.tw_re[S], plan.tw_im[S], sg);
    fixed_stages<N, S + 1, NS * R>(out_re, out_im, kLanes, dr, di, drow, buf_re, buf_im, plan, sg);
  }
}

// One column at a time; ROWV (the batch's row stride in vectors) is a compile-time constant
// so that every load and store has a constant offset (with a run-time stride the offsets
// spill, which cost 30 % here).  noinline: folded into fft() next to the other lengths it
// compiles to worse code.
template <int N, int ROWV>
__attribute__((noinline)) void fixed_fft(const FftPlan& plan, const double* src_re, const double* src_im,
                                         double* dst_re, double* dst_im, int nvec, double sg) {
  constexpr long row = static_cast<long>(kLanes) * ROWV;
  for (int v = 0; v < nvec; ++v) {
    alignas(32) double buf_re[2 * N * kLanes], buf_im[2 * N * kLanes];
    fixed_stages<N, 0, 1>(src_re + kLanes * v, src_im + kLanes * v, row, dst_re + kLanes * v, dst_im + kLanes * v,
                          row, buf_re, buf_im, plan, sg);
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
bool try_fixed_fft(const FftPlan& plan, const double* sr, const double* si, double* dr, double* di, int nvec,
                   double sg, Shape<Ns, Rs>...) {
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
    fixed_fft<N, ROWV>(plan, sr, si, dr, di, nvec, sg);
    done = true;
  };
  (attempt(Length<Ns>{}, Length<Rs>{}), ...);
  return done;
}

void fft(const FftPlan& plan, const double* src_re, const double* src_im, double* dst_re, double* dst_im,
         double* scratch_re, double* scratch_im, int nvec, int sign) {
  const double sg = sign > 0 ? 1.0 : -1.0;
  if (plan.stages == 0) {  // n = 1
    for (int b = 0; b < kLanes * nvec; ++b) {
      dst_re[b] = src_re[b];
      dst_im[b] = src_im[b];
    }
    return;
  }
#if GRIDNAV_SIMD_WIDE  // with pairs of 128-bit registers the local buffers cost more than they save
  // The shapes a square sheet of common side uses (x and y transforms forward, y on the half
  // spectrum and x on the row pairs backward); the default 30 x 30 needs (30, 8) and (30, 4).
  if (try_fixed_fft(plan, src_re, src_im, dst_re, dst_im, nvec, sg, Shape<30, 8>{}, Shape<30, 4>{}, Shape<32, 8>{},
                    Shape<32, 5>{}, Shape<32, 4>{}, Shape<64, 16>{}, Shape<64, 9>{}, Shape<64, 8>{}, Shape<16, 4>{},
                    Shape<16, 3>{}, Shape<16, 2>{}, Shape<20, 6>{}, Shape<20, 5>{}, Shape<20, 3>{}, Shape<24, 6>{},
                    Shape<24, 4>{}, Shape<24, 3>{}, Shape<40, 10>{}, Shape<40, 6>{}, Shape<40, 5>{}, Shape<48, 12>{},
                    Shape<48, 7>{}, Shape<48, 6>{}, Shape<60, 16>{}, Shape<60, 15>{}, Shape<60, 8>{}))
    return;
#endif
  const long row = static_cast<long>(kLanes) * nvec;
  const double* in_re = src_re;
  const double* in_im = src_im;
  int ns = 1;
  for (int s = 0; s < plan.stages; ++s) {
    // Alternate so that the last stage writes dst.
    const bool to_dst = (plan.stages - 1 - s) % 2 == 0;
    double* out_re = to_dst ? dst_re : scratch_re;
    double* out_im = to_dst ? dst_im : scratch_im;
    const int R = plan.radices[s];
    const double* twr = plan.tw_re[s];
    const double* twi = plan.tw_im[s];
    switch (R) {
      case 2: radix_stage<2>(in_re, in_im, out_re, out_im, plan.n, ns, nvec, row, sg, twr, twi); break;
      case 3: radix_stage<3>(in_re, in_im, out_re, out_im, plan.n, ns, nvec, row, sg, twr, twi); break;
      case 4: radix_stage<4>(in_re, in_im, out_re, out_im, plan.n, ns, nvec, row, sg, twr, twi); break;
      case 5: radix_stage<5>(in_re, in_im, out_re, out_im, plan.n, ns, nvec, row, sg, twr, twi); break;
      case 6: radix_stage<6>(in_re, in_im, out_re, out_im, plan.n, ns, nvec, row, sg, twr, twi); break;
      default:
        generic_stage(in_re, in_im, out_re, out_im, plan.n, ns, nvec, row, sg, R, twr, twi, plan.root_re[s],
                      plan.root_im[s]);
    }
    ns *= R;
    in_re = out_re;
    in_im = out_im;
  }
}

void transpose_twiddle(const double* src_re, const double* src_im, int rows, int valid_rows, int cols,
                       int src_stride, const double* tw_re, const double* tw_im, double* dst_re, double* dst_im,
                       int dst_stride) {
  for (int r0 = 0; r0 < rows; r0 += kLanes) {
    const int have = valid_rows - r0;  // rows of this block that exist; the rest read as 0
    for (int c0 = 0; c0 < cols; c0 += kLanes) {
      const double* pr = src_re + static_cast<long>(r0) * src_stride + c0;
      const double* pi = src_im + static_cast<long>(r0) * src_stride + c0;
      const double* qr[4];
      const double* qi[4];
      for (int i = 0; i < kLanes; ++i) {  // rows past valid_rows read as 0
        qr[i] = i < have ? pr + static_cast<long>(i) * src_stride : kZeroRow;
        qi[i] = i < have ? pi + static_cast<long>(i) * src_stride : kZeroRow;
      }
      vd re[4], im[4];
      load_transposed4(qr[0], qr[1], qr[2], qr[3], re[0], re[1], re[2], re[3]);
      load_transposed4(qi[0], qi[1], qi[2], qi[3], im[0], im[1], im[2], im[3]);
      for (int i = 0; i < kLanes; ++i) {
        const long at = static_cast<long>(c0 + i) * dst_stride + r0;
        const vd tr = load(tw_re + at), ti = load(tw_im + at);
        store(dst_re + at, re[i] * tr - im[i] * ti);
        store(dst_im + at, re[i] * ti + im[i] * tr);
      }
    }
  }
}

void hermitian_product(const double* z_re, const double* z_im, int nx, int ny, int z_stride, double scale,
                       double* p_re, double* p_im, int p_stride) {
  const int h = nx / 2;
  const vd s = splat(scale);
  int mn = h % ny;  // row of -k for kx >= 1: (h - m) mod ny, kept without divisions
  for (int m = 0; m < ny; ++m, mn = mn == 0 ? ny - 1 : mn - 1) {
    const double* zr = z_re + static_cast<long>(m) * z_stride;
    const double* zi = z_im + static_cast<long>(m) * z_stride;
    const double* nr = z_re + static_cast<long>(mn) * z_stride;
    const double* ni = z_im + static_cast<long>(mn) * z_stride;
    double* pr = p_re + static_cast<long>(m) * p_stride;
    double* pi = p_im + static_cast<long>(m) * p_stride;
    for (int k0 = 0; k0 < p_stride; k0 += kLanes) {
      // Columns nx - k0 - 3 .. nx - k0, reversed, are -k of columns k0 .. k0 + 3.
      const vd ar = load(zr + k0), ai = load(zi + k0);
      const vd br = load_reversed(nr + nx - k0 - 3), bi = load_reversed(ni + nx - k0 - 3);
      // 2 A = Z(k) + conj Z(-k),  2 K = (Z(k) - conj Z(-k)) / i
      const vd sr = ar + br, si = ai - bi;
      const vd kr = ai + bi, ki = br - ar;
      store(pr + k0, s * (sr * kr - si * ki));
      store(pi + k0, s * (sr * ki + si * kr));
    }
    // Column 0: -k is (-m mod ny, 0).
    const int m0 = m == 0 ? 0 : ny - m;
    const double ar = zr[0], ai = zi[0];
    const double br = z_re[static_cast<long>(m0) * z_stride], bi = z_im[static_cast<long>(m0) * z_stride];
    const double sr = ar + br, si = ai - bi, kr = ai + bi, ki = br - ar;
    pr[0] = scale * (sr * kr - si * ki);
    pi[0] = scale * (sr * ki + si * kr);
  }
}

void untwiddle_pack(const double* y_re, const double* y_im, int nx, int ny, int y_stride, const double* tw_even_re,
                    const double* tw_even_im, const double* tw_odd_re, const double* tw_odd_im, double* w_re,
                    double* w_im, int w_stride) {
  const int h = nx / 2;
  for (int k0 = 0; k0 <= h; k0 += kLanes) {
    for (int r0 = 0; r0 < w_stride; r0 += kLanes) {
      // Columns k0.. of the even rows 2 r0, 2 r0 + 2, ... and of the odd rows, transposed: one
      // vector per kx holding four rows.
      const double* q[4][4];  // even re, even im, odd re, odd im: row pointers, rows iy >= ny read as 0
      for (int i = 0; i < kLanes; ++i) {
        const int iy = 2 * (r0 + i);
        const long at = static_cast<long>(iy) * y_stride + k0;
        q[0][i] = iy < ny ? y_re + at : kZeroRow;
        q[1][i] = iy < ny ? y_im + at : kZeroRow;
        q[2][i] = iy + 1 < ny ? y_re + at + y_stride : kZeroRow;
        q[3][i] = iy + 1 < ny ? y_im + at + y_stride : kZeroRow;
      }
      vd er[4], ei[4], orr[4], oi[4];
      load_transposed4(q[0][0], q[0][1], q[0][2], q[0][3], er[0], er[1], er[2], er[3]);
      load_transposed4(q[1][0], q[1][1], q[1][2], q[1][3], ei[0], ei[1], ei[2], ei[3]);
      load_transposed4(q[2][0], q[2][1], q[2][2], q[2][3], orr[0], orr[1], orr[2], orr[3]);
      load_transposed4(q[3][0], q[3][1], q[3][2], q[3][3], oi[0], oi[1], oi[2], oi[3]);
      for (int i = 0; i < kLanes && k0 + i <= h; ++i) {
        const int kx = k0 + i;
        const long t = static_cast<long>(kx) * w_stride + r0;
        // X(kx, 2r) and X(kx, 2r + 1): untwiddled (the tables include 1/N).
        const vd ter = load(tw_even_re + t), tei = load(tw_even_im + t);
        const vd tor = load(tw_odd_re + t), toi = load(tw_odd_im + t);
        const vd xer = er[i] * ter - ei[i] * tei, xei = er[i] * tei + ei[i] * ter;
        const vd xor_ = orr[i] * tor - oi[i] * toi, xoi = orr[i] * toi + oi[i] * tor;
        store(w_re + t, xer - xoi);  // W = X(2r) + i X(2r + 1)
        store(w_im + t, xei + xor_);
        if (kx > 0 && kx < h) {  // column nx - kx holds the conjugates
          const long m = static_cast<long>(nx - kx) * w_stride + r0;
          store(w_re + m, xer + xoi);
          store(w_im + m, xor_ - xei);
        }
      }
    }
  }
}

double relu_unpack(const double* q_re, const double* q_im, int nx, int q_stride, double gain, double offset,
                   const double* mask_re, const double* mask_im, double* out) {
  const vd g = splat(gain), o = splat(offset), zero = splat(0.0);
  vd acc = splat(0.0);
  for (int ix = 0; ix < nx; ++ix) {
    const double* qr = q_re + static_cast<long>(ix) * q_stride;
    const double* qi = q_im + static_cast<long>(ix) * q_stride;
    double* row = out + static_cast<long>(ix) * 2 * q_stride;
    for (int r0 = 0; r0 < q_stride; r0 += kLanes) {
      // Rows 2r (real parts) and 2r + 1 (imaginary parts), interleaved by in-lane unpacks and
      // half-vector stores.
      const vd a = vmax(zero, g * load(qr + r0) - o) * load(mask_re + r0);
      const vd b = vmax(zero, g * load(qi + r0) - o) * load(mask_im + r0);
      double* p = row + 2 * r0;
      store_pair(p, p + 4, shuffle<0, 4, 2, 6>(a, b));
      store_pair(p + 2, p + 6, shuffle<1, 5, 3, 7>(a, b));
      acc += a + b;
    }
  }
  return hsum(acc);
}

// One row of the kernel from M tables (M fixed, so the class loop unrolls).
template <int M>
inline void kernel_row(const double* const* t, const double* sc, const double* ry, double rx, int stride,
                       double* row) {
  const vd r = splat(rx);
  for (int f0 = 0; f0 < stride; f0 += kLanes) {
    vd best = load(t[0] + f0) * sc[0];
    for (int i = 1; i < M; ++i) best = vmax(best, load(t[i] + f0) * sc[i]);
    store(row + f0, best * (r * load(ry + f0)));
  }
}

void kernel_from_tables(const double* const* tables, const double* scales, const int* plan, const double* rx,
                        const double* ry, int nx, int stride, double* kernel) {
  constexpr int kMaxUnrolled = 8;
  for (int fx = 0; fx < nx; ++fx) {
    const long base = static_cast<long>(fx) * stride;
    double* row = kernel + base;
    const int m = *plan++;
    const int* classes = plan;
    plan += m;
    if (m == 0) {
      for (int f0 = 0; f0 < stride; f0 += kLanes) store(row + f0, splat(0.0));
      continue;
    }
    if (m > kMaxUnrolled) {  // unusual sheets: the same, without unrolling
      const vd r = splat(rx[fx]);
      for (int f0 = 0; f0 < stride; f0 += kLanes) {
        vd best = splat(0.0);
        for (int i = 0; i < m; ++i) best = vmax(best, load(tables[classes[i]] + base + f0) * scales[classes[i]]);
        store(row + f0, best * (r * load(ry + f0)));
      }
      continue;
    }
    const double* t[kMaxUnrolled];
    double sc[kMaxUnrolled];
    for (int i = 0; i < m; ++i) {
      t[i] = tables[classes[i]] + base;
      sc[i] = scales[classes[i]];
    }
    switch (m) {
      case 1: kernel_row<1>(t, sc, ry, rx[fx], stride, row); break;
      case 2: kernel_row<2>(t, sc, ry, rx[fx], stride, row); break;
      case 3: kernel_row<3>(t, sc, ry, rx[fx], stride, row); break;
      case 4: kernel_row<4>(t, sc, ry, rx[fx], stride, row); break;
      case 5: kernel_row<5>(t, sc, ry, rx[fx], stride, row); break;
      case 6: kernel_row<6>(t, sc, ry, rx[fx], stride, row); break;
      case 7: kernel_row<7>(t, sc, ry, rx[fx], stride, row); break;
      default: kernel_row<8>(t, sc, ry, rx[fx], stride, row); break;
    }
  }
}

double transpose_scale(const double* src, int rows, int cols, int src_stride, double scale, double* dst,
                       int dst_stride) {
  const vd s = splat(scale);
  vd acc = splat(0.0);
  double edge = 0.0;
  for (int r0 = 0; r0 < rows; r0 += kLanes) {
    for (int c0 = 0; c0 < cols; c0 += kLanes) {
      const double* p = src + static_cast<long>(r0) * src_stride + c0;
      vd t[4];
      load_transposed4(p, src_stride, t[0], t[1], t[2], t[3]);
      for (vd& x : t) x = x * s;
      const bool full_rows = r0 + kLanes <= rows;
      for (int i = 0; i < kLanes && c0 + i < cols; ++i) {
        double* q = dst + static_cast<long>(c0 + i) * dst_stride + r0;
        if (full_rows) {
          store(q, t[i]);
          acc += t[i];
        } else {
          double lanes[kLanes];
          store(lanes, t[i]);
          for (int j = 0; r0 + j < rows; ++j) {
            q[j] = lanes[j];
            edge += lanes[j];
          }
        }
      }
    }
  }
  return hsum(acc) + edge;
}

void dot4(const double* a, const double* const* tables, long n, double* sums) {
  vd acc[4] = {splat(0.0), splat(0.0), splat(0.0), splat(0.0)};
  long l = 0;
  for (; l + kLanes <= n; l += kLanes) {
    const vd x = load(a + l);
    for (int t = 0; t < 4; ++t) acc[t] += x * load(tables[t] + l);
  }
  for (int t = 0; t < 4; ++t) {
    sums[t] = hsum(acc[t]);
    for (long k = l; k < n; ++k) sums[t] += a[k] * tables[t][k];
  }
}

constexpr KernelSet kSet = {GRIDNAV_SIMD_NAME, fft,         transpose_twiddle,  hermitian_product, untwiddle_pack,
                            relu_unpack,       kernel_from_tables, transpose_scale,   dot4};

}  // namespace

const KernelSet& kernel_set() { return kSet; }

}  // namespace gridnav::detail::GRIDNAV_SIMD_NS

