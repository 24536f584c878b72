// The hot loops of one network step, written once on 4-lane double vectors and compiled twice:
// for the baseline instruction set (kernels_generic.cpp) and, on x86-64, for AVX2 + FMA
// (kernels_avx2.cpp).  kernels() picks one at run time, so a portable build still runs the
// wide code on a CPU that has it.
//
// Every entry point takes raw pointers and ints only: the AVX2 translation unit must not
// instantiate any inline library function (std::, Eigen) that the linker could then hand to
// baseline code.
//
// Layouts: a batched array holds `rows` elements of 4 * nvec interleaved signals; element k of
// signal b is at k * (4 * nvec) + b.  Row strides are multiples of 4 doubles and every buffer
// has kSlack readable doubles past its end, so whole vectors can always be loaded.
#pragma once

namespace gridnav::detail {

constexpr int kLanes = 4;
constexpr int kSlack = 8;

// Internal linkage: the AVX2 unit may not share an inline definition with baseline code.
static constexpr int round_up(int n, int m) { return (n + m - 1) / m * m; }

// One length-n mixed-radix FFT plan: stage s has radix radices[s] and twiddles
// exp(-2 pi i r jm / (ns R)) at [jm * R + r] in (tw_re[s], tw_im[s]), and (for radices other
// than 2, 3, 4, 5, 6) the roots exp(-2 pi i q / R) at [q] in (root_re[s], root_im[s]).
struct FftPlan {
  int n;
  int stages;
  const int* radices;
  const double* const* tw_re;
  const double* const* tw_im;
  const double* const* root_re;
  const double* const* root_im;
};

struct KernelSet {
  const char* name;
  // Unnormalized DFT (sign -1 forward, +1 backward) of the 4 * nvec signals of src into dst.
  // scratch is clobbered; src is only read and may alias scratch when the stage count is odd.
  void (*fft)(const FftPlan& plan, const double* src_re, const double* src_im, double* dst_re, double* dst_im,
              double* scratch_re, double* scratch_im, int nvec, int sign);
  // dst(c, r) = src(r, c) * tw(c, r) for r < rows, c < cols (both multiples of 4); src row
  // stride src_stride, dst and tw row stride dst_stride.  Source rows r >= valid_rows are not
  // read (they count as 0), so whatever a scratch buffer holds there cannot reach the result.
  void (*transpose_twiddle)(const double* src_re, const double* src_im, int rows, int valid_rows, int cols,
                            int src_stride, const double* tw_re, const double* tw_im, double* dst_re,
                            double* dst_im, int dst_stride);
  // Given Z = spectrum of (a + i k) on the twisted torus, (m, kx) at m * z_stride + kx, writes
  // P = scale * (Z(k) + conj Z(-k)) (Z(k) - conj Z(-k)) / i  (= 4 scale A(k) K(k)) for columns
  // kx < p_stride at m * p_stride + kx.  -k of (m, kx) is (h - m mod ny, nx - kx), and
  // (-m mod ny, 0) for kx = 0 (h = nx / 2).
  void (*hermitian_product)(const double* z_re, const double* z_im, int nx, int ny, int z_stride, double scale,
                            double* p_re, double* p_im, int p_stride);
  // Row pairs of a real signal from Y(iy, kx) at iy * y_stride + kx, kx <= nx/2 (its spectrum
  // transformed back along y): X(kx, iy) = Y(iy, kx) tw(kx, iy) with tw(kx, 2r) at kx * w_stride
  // + r in tw_even and tw(kx, 2r + 1) in tw_odd, then W(kx, r) = X(kx, 2r) + i X(kx, 2r + 1) for
  // all kx < nx (X(nx - kx) = conj X(kx)), written at kx * w_stride + r for r < w_stride.  Y is
  // read in 4 x 4 blocks of its rows iy < ny (rows beyond count as 0).
  void (*untwiddle_pack)(const double* y_re, const double* y_im, int nx, int ny, int y_stride, const double* tw_even_re,
                         const double* tw_even_im, const double* tw_odd_re, const double* tw_odd_im, double* w_re,
                         double* w_im, int w_stride);
  // out(ix, 2r) = relu(gain Re Q(ix, r) - offset) mask_re(r), out(ix, 2r + 1) likewise with Im
  // and mask_im, for Q at ix * q_stride + r and out at ix * (2 q_stride) + iy.  Returns the sum
  // of out.
  double (*relu_unpack)(const double* q_re, const double* q_im, int nx, int q_stride, double gain, double offset,
                        const double* mask_re, const double* mask_im, double* out);
  // kernel(f) = max_c(table_c(f) scale_c) rx(fx) ry(fy) over x-major rows of `stride`, with c
  // over the classes listed for row fx (tables are 0 where a class cannot be the nearest image,
  // and every listed entry has one positive class).  plan, row after row: the number of
  // classes m, then the m class indices.
  void (*kernel_from_tables)(const double* const* tables, const double* scales, const int* plan, const double* rx,
                             const double* ry, int nx, int stride, double* kernel);
  // dst(c, r) = scale src(r, c) for r < rows, c < cols; src is readable in whole 4 x 4 blocks,
  // dst is written only inside rows x cols.  Returns the sum of dst.
  double (*transpose_scale)(const double* src, int rows, int cols, int src_stride, double scale, double* dst,
                            int dst_stride);
  // sums[t] = sum_l a[l] tables[t][l] for t < 4, l < n.
  void (*dot4)(const double* a, const double* const* tables, long n, double* sums);
};

const KernelSet& kernels_generic();
// nullptr when this build has no AVX2 variant.
const KernelSet* kernels_avx2();
// The set in use (chosen once from the CPU and the GRIDNAV_SIMD environment variable).
const KernelSet& kernels();

}  // namespace gridnav::detail
