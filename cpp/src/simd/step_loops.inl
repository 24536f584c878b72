// The fused loops of one network step around the FFTs (KernelSet in kernels.hpp): twiddle and
// transpose between the x and y passes, the spectrum product, untwiddling into row pairs,
// rectification, the kernel from its tables, the transposes of the activity and the decoder's
// population sums.
// Part of the per-instruction-set kernels: included by kernels_impl.inl only (see there).
#pragma once

#include "kernels.hpp"
#include "vector4.inl"

namespace gridnav::detail::GRIDNAV_SIMD_NS {
namespace {

// Stands in for rows that do not exist, so that padding never enters a result.
alignas(32) constexpr double kZeroRow[4] = {0.0, 0.0, 0.0, 0.0};

void transpose_twiddle(ConstComplexGrid src, ConstComplexPtr twiddle, ComplexGrid dst) {
  for (int r0 = 0; r0 < dst.cols; r0 += kLanes) {
    const int have = src.rows - r0;  // rows of this block that exist; the rest read as 0
    for (int c0 = 0; c0 < src.cols; c0 += kLanes) {
      const double* pr = src.re + static_cast<long>(r0) * src.stride + c0;
      const double* pi = src.im + static_cast<long>(r0) * src.stride + c0;
      const double* qr[4];
      const double* qi[4];
      for (int i = 0; i < kLanes; ++i) {  // rows past src.rows read as 0
        qr[i] = i < have ? pr + static_cast<long>(i) * src.stride : kZeroRow;
        qi[i] = i < have ? pi + static_cast<long>(i) * src.stride : kZeroRow;
      }
      vd re[4], im[4];
      load_transposed4(qr[0], qr[1], qr[2], qr[3], re[0], re[1], re[2], re[3]);
      load_transposed4(qi[0], qi[1], qi[2], qi[3], im[0], im[1], im[2], im[3]);
      for (int i = 0; i < kLanes; ++i) {
        const long at = static_cast<long>(c0 + i) * dst.stride + r0;
        const vd tr = load(twiddle.re + at), ti = load(twiddle.im + at);
        store(dst.re + at, re[i] * tr - im[i] * ti);
        store(dst.im + at, re[i] * ti + im[i] * tr);
      }
    }
  }
}

void hermitian_product(ConstComplexGrid z, double scale, ComplexGrid p) {
  const double *z_re = z.re, *z_im = z.im;
  const int nx = z.cols, ny = z.rows, z_stride = z.stride, p_stride = p.stride;
  const int h = nx / 2;
  const vd s = splat(scale);
  int mn = h % ny;  // row of -k for kx >= 1: (h - m) mod ny, kept without divisions
  for (int m = 0; m < ny; ++m, mn = mn == 0 ? ny - 1 : mn - 1) {
    const double* zr = z_re + static_cast<long>(m) * z_stride;
    const double* zi = z_im + static_cast<long>(m) * z_stride;
    const double* nr = z_re + static_cast<long>(mn) * z_stride;
    const double* ni = z_im + static_cast<long>(mn) * z_stride;
    double* pr = p.re + static_cast<long>(m) * p_stride;
    double* pi = p.im + static_cast<long>(m) * p_stride;
    for (int k0 = 0; k0 < p.cols; k0 += kLanes) {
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

void untwiddle_pack(ConstComplexGrid y, ConstComplexPtr tw_even, ConstComplexPtr tw_odd, ComplexGrid w) {
  const double *y_re = y.re, *y_im = y.im;
  const int nx = w.rows, ny = y.rows, y_stride = y.stride, w_stride = w.stride;
  const int h = nx / 2;
  for (int k0 = 0; k0 <= h; k0 += kLanes) {
    for (int r0 = 0; r0 < w.cols; r0 += kLanes) {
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
        const vd ter = load(tw_even.re + t), tei = load(tw_even.im + t);
        const vd tor = load(tw_odd.re + t), toi = load(tw_odd.im + t);
        const vd xer = er[i] * ter - ei[i] * tei, xei = er[i] * tei + ei[i] * ter;
        const vd xor_ = orr[i] * tor - oi[i] * toi, xoi = orr[i] * toi + oi[i] * tor;
        store(w.re + t, xer - xoi);  // W = X(2r) + i X(2r + 1)
        store(w.im + t, xei + xor_);
        if (kx > 0 && kx < h) {  // column nx - kx holds the conjugates
          const long m = static_cast<long>(nx - kx) * w_stride + r0;
          store(w.re + m, xer + xoi);
          store(w.im + m, xor_ - xei);
        }
      }
    }
  }
}

double relu_unpack(ConstComplexGrid q, double gain, double offset, ConstComplexPtr mask, Grid out) {
  const vd g = splat(gain), o = splat(offset), zero = splat(0.0);
  vd acc = splat(0.0);
  for (int ix = 0; ix < q.rows; ++ix) {
    const double* qr = q.re + static_cast<long>(ix) * q.stride;
    const double* qi = q.im + static_cast<long>(ix) * q.stride;
    double* row = out.data + static_cast<long>(ix) * out.stride;
    for (int r0 = 0; r0 < q.cols; r0 += kLanes) {
      // Rows 2r (real parts) and 2r + 1 (imaginary parts), interleaved by in-lane unpacks and
      // half-vector stores.
      const vd a = vmax(zero, g * load(qr + r0) - o) * load(mask.re + r0);
      const vd b = vmax(zero, g * load(qi + r0) - o) * load(mask.im + r0);
      double* p = row + 2 * r0;
      store_pair(p, p + 4, shuffle<0, 4, 2, 6>(a, b));
      store_pair(p + 2, p + 6, shuffle<1, 5, 3, 7>(a, b));
      acc += a + b;
    }
  }
  return hsum(acc);
}

// One row of `cols` entries of the kernel from M tables (M fixed, so the class loop unrolls).
template <int M>
inline void kernel_row(const double* const* t, const double* sc, const double* ry, double rx, int cols, double* row) {
  const vd r = splat(rx);
  for (int f0 = 0; f0 < cols; f0 += kLanes) {
    vd best = load(t[0] + f0) * sc[0];
    for (int i = 1; i < M; ++i) best = vmax(best, load(t[i] + f0) * sc[i]);
    store(row + f0, best * (r * load(ry + f0)));
  }
}

void kernel_from_tables(KernelTables kt, const double* rx, const double* ry, Grid kernel) {
  constexpr int kMaxUnrolled = 8;
  const double* const* tables = kt.tables;
  const double* scales = kt.scales;
  const int* plan = kt.plan;
  const int cols = kernel.cols;
  for (int fx = 0; fx < kernel.rows; ++fx) {
    const long base = static_cast<long>(fx) * kernel.stride;
    double* row = kernel.data + base;
    const int m = *plan++;
    const int* classes = plan;
    plan += m;
    if (m == 0) {
      for (int f0 = 0; f0 < cols; f0 += kLanes) store(row + f0, splat(0.0));
      continue;
    }
    if (m > kMaxUnrolled) {  // unusual sheets: the same, without unrolling
      const vd r = splat(rx[fx]);
      for (int f0 = 0; f0 < cols; f0 += kLanes) {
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
      case 1:
        kernel_row<1>(t, sc, ry, rx[fx], cols, row);
        break;
      case 2:
        kernel_row<2>(t, sc, ry, rx[fx], cols, row);
        break;
      case 3:
        kernel_row<3>(t, sc, ry, rx[fx], cols, row);
        break;
      case 4:
        kernel_row<4>(t, sc, ry, rx[fx], cols, row);
        break;
      case 5:
        kernel_row<5>(t, sc, ry, rx[fx], cols, row);
        break;
      case 6:
        kernel_row<6>(t, sc, ry, rx[fx], cols, row);
        break;
      case 7:
        kernel_row<7>(t, sc, ry, rx[fx], cols, row);
        break;
      default:
        kernel_row<8>(t, sc, ry, rx[fx], cols, row);
        break;
    }
  }
}

double transpose_scale(ConstGrid src, double scale, Grid dst) {
  const int rows = src.rows, cols = src.cols, src_stride = src.stride, dst_stride = dst.stride;
  const vd s = splat(scale);
  vd acc = splat(0.0);
  double edge = 0.0;
  for (int r0 = 0; r0 < rows; r0 += kLanes) {
    for (int c0 = 0; c0 < cols; c0 += kLanes) {
      const double* p = src.data + static_cast<long>(r0) * src_stride + c0;
      vd t[4];
      load_transposed4(p, src_stride, t[0], t[1], t[2], t[3]);
      for (vd& x : t) x = x * s;
      const bool full_rows = r0 + kLanes <= rows;
      for (int i = 0; i < kLanes && c0 + i < cols; ++i) {
        double* q = dst.data + static_cast<long>(c0 + i) * dst_stride + r0;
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

}  // namespace
}  // namespace gridnav::detail::GRIDNAV_SIMD_NS
