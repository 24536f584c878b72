// The 4-lane double vector the kernels are written on, and its loads, stores and shuffles.
// Part of the per-instruction-set kernels: included by kernels_impl.inl only (see there).
// GRIDNAV_SIMD_WIDE = 1: one 256-bit AVX register; 0: a pair of 128-bit registers.
#pragma once

#if GRIDNAV_SIMD_WIDE
#include <immintrin.h>  // always-inline intrinsics only: no out-of-line definitions to share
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
  if constexpr (i < 2)
    return a.lo;
  else if constexpr (i < 4)
    return a.hi;
  else if constexpr (i < 6)
    return b.lo;
  else
    return b.hi;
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

}  // namespace
}  // namespace gridnav::detail::GRIDNAV_SIMD_NS
