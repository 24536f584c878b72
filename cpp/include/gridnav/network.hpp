// The grid-cell continuous attractor network of Guanella et al. (2007) on a twisted torus.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "gridnav/sheet.hpp"
#include "gridnav/simd.hpp"
#include "gridnav/torus_fft.hpp"

namespace gridnav {

enum class Metric {
  kExact,      // nearest-image distance on the torus: translation invariant
  kGuanella7,  // the paper's 7-shift formula taken literally (dense method only)
};
enum class Method {
  kFft,    // convolution over the offset group, O(N log N) per step
  kDense,  // explicit N x N weights, O(N^2) per step: the oracle
};

Metric parse_metric(const std::string& name);
Method parse_method(const std::string& name);
std::string to_string(Metric metric);
std::string to_string(Method method);

struct NetworkParams {
  // Bounds of validate(), memory: nx * ny cells with the FFT method, an (nx ny)^2 weight matrix
  // with the dense one (4096 cells: 134 MB).
  static constexpr long long kMaxCells = 262144, kMaxDenseCells = 4096;
  int nx = 30;          // cells along x (even, >= 4; nx * ny <= kMaxCells, kMaxDenseCells for 'dense')
  int ny = 30;          // cells along y (>= 4)
  double I = 0.3;       // excitation intensity (> 0)
  double T = 0.05;      // inhibition shift (0 <= T < I)
  double sigma = 0.24;  // Gaussian width in sheet units (0 < sigma <= 2)
  double tau = 0.95;    // stabilization strength, [0, 1]; changes only the scale of A
  Metric metric = Metric::kExact;
  Method method = Method::kFft;
  std::uint64_t seed = 0;  // initial activity generator
  // Neural noise (Burak and Fiete 2009 use Poisson spiking; here Gaussian rate noise): after each
  // step every cell's normalized rate a_j gets noise_std * mean(a) * xi_j, xi_j ~ N(0, 1) from a
  // generator seeded by `seed` (a stream of its own), then relu and renormalization.  Unit: the
  // mean activity per step.  0 (the default): the deterministic network.
  double noise_std = 0.0;  // in [0, 1]

  // Throws std::invalid_argument naming the parameter and its accepted range.
  void validate() const;
};

// State is (a, log s) with the literal activity A = s a and sum(a) = 1:
//   a' = relu(a W(u)) / sum(relu(a W(u))),  s' = ((1 - tau) s + tau) sum(relu(a W(u))),
// which equals the paper's A' = relu((1 - tau) B + tau B / sum(A)), B = A W, exactly (relu is
// positively homogeneous), yet stays finite for missions of any length.  See docs/model.md, eqs. 11-16.
class GridCellNetwork {
 public:
  explicit GridCellNetwork(const NetworkParams& params = NetworkParams());

  // One network iteration with the bump shift u (sheet units).  Throws std::invalid_argument
  // for non-finite u or |u| > kMaxShift, std::runtime_error if the activity dies out (every
  // B_j <= 0).  Not thread-safe: one network per thread.  See docs/model.md, eqs. 11-15 (FFT method: eqs. 16-28).
  void step(const Eigen::Vector2d& u);
  // Rows of U (n x 2) as successive inputs.  All or nothing: every row is checked first
  // (std::invalid_argument naming the row), and a later failure restores the state before the call
  // (see docs/model.md, section 4).
  void step_many(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>& U);

  const NetworkParams& params() const { return params_; }
  const SheetGeometry& sheet() const { return sheet_; }
  int size() const { return sheet_.size(); }
  long steps() const { return steps_; }

  // Normalized activity a, (N,), flat index iy * nx + ix, sums to 1.  The FFT method keeps its
  // state in its own layout and fills this vector when it is asked for (one pass over N), so
  // even this const call must not race with another call on the same network.  The reference
  // stays valid, and is updated by the next activity() call after a step.
  const Eigen::VectorXd& activity() const;
  // The FFT method's state in x-major order, (ix, iy) at ix * stride + iy, proportional to the
  // activity (for decoders that need only its shape); nullptr for the dense method.
  const double* activity_xmajor(int* stride) const;
  double log_scale() const { return log_s_; }
  // exp(log_scale) * a; throws std::overflow_error when the scale is not representable (see docs/model.md, eq. 15).
  Eigen::VectorXd literal_activity() const;
  // Sets the literal activity A (non-negative, finite, not all zero).
  void set_activity(const Eigen::Ref<const Eigen::VectorXd>& A);

  // The network's evolving state (activity, scale, step count), without the fixed tables: a
  // cheap snapshot for checkpoints.  restore_state accepts only a state saved from a network
  // of the same parameters (std::invalid_argument otherwise).
  struct State {
    Eigen::VectorXd a;
    AlignedVector ax;
    bool a_stale = false;
    double log_s = 0.0, ax_sum = 1.0, total_guess = 1.0, a_sum = 1.0;
    long steps = 0;
    std::uint64_t noise_state = 0;
  };
  State save_state() const;
  void restore_state(const State& state);
  // Switches the neural noise (params().noise_std) off and on, e.g. for settling; on by default.
  void set_noise_enabled(bool on) { noise_on_ = on; }

  // Weight matrix w_ij(u) (row i presynaptic, column j postsynaptic) under the configured metric
  // (see docs/model.md, eq. 9).
  Eigen::MatrixXd weights(const Eigen::Vector2d& u) const;

  // FFT method, low level: evaluates G(f) = exp(-||c_i - c_j + u||_tri^2 / sigma^2) for every
  // cell offset f = (fx, fy) = j - i into the network's scratch buffer and returns it, x-major:
  // G(fx, fy) at fx * stride + fy (the padding holds 0).  Invalidated by the next step.  The
  // weights are w_ij = I G(f) - T.  Throws std::logic_error for the dense method.  See docs/model.md, eqs. 10, 26-28.
  const double* evaluate_kernel(const Eigen::Vector2d& u, int* stride);

  // Largest shift |u| served by the precomputed kernel tables (larger shifts use the
  // per-offset exact kernel: same result, slower; see docs/model.md, eq. 28).
  static constexpr double kTableShift = 0.15;
  // Largest accepted shift per step: beyond one lattice period a shift is indistinguishable from
  // a shorter one, so it can only be an input error.
  static constexpr double kMaxShift = 1.0;

 private:
  void build_kernel_tables();
  // Adds the neural noise to the n rates at `rates` (stride 1 inside rows of `row_length`, rows
  // `row_stride` apart, `rows` of them) and returns their new sum.
  double add_noise(double* rates, int rows, int row_length, int row_stride, double sum);
  double gaussian();  // N(0, 1) from noise_state_ (Box-Muller on splitmix64)
  std::uint64_t noise_state_ = 0;
  bool noise_on_ = true;

  NetworkParams params_;
  SheetGeometry sheet_;
  mutable Eigen::VectorXd a_;
  mutable bool a_stale_ = false;  // a_ lags behind ax_ (FFT method)
  double log_s_ = 0.0;
  long steps_ = 0;
  double log_one_minus_tau_, log_tau_;

  // FFT method, in the padded layouts of TwistedTorusFft (x-major spatial, row stride fft_.y_stride()).
  void step_fft(const Eigen::Vector2d& u, double& total);
  void compute_kernel(const Eigen::Vector2d& u, double gain);  // gain * G into kernel_
  void sync_xmajor();                                          // ax_ from a_ after set_activity

  TwistedTorusFft fft_;
  AlignedVector ax_;          // relu output of the last step over total_guess_, x-major; a = ax_ / ax_sum_
  double ax_sum_ = 1.0;       // sum(ax_)
  double total_guess_ = 1.0;  // the last step's total: next step's relu output is divided by it
  AlignedVector next_x_;      // the next relu output, swapped in only when the step succeeds
  double a_sum_ = 1.0;        // sum(a) (1 up to rounding)
  AlignedVector kernel_;      // G(c_i - c_j + u) over offsets, x-major
  AlignedVector z_re_, z_im_, p_re_, p_im_;    // spectrum (then the row pairs), half product
  AlignedVector pair_mask_re_, pair_mask_im_;  // 1 where row 2r (2r + 1) exists, 0 in the padding
  Eigen::VectorXd next_;                       // scratch for the dense method
  // Kernel tables.  The image d = -f + n1 a1 + n2 a2 of offset f = (fx, fy) has coordinates
  // (kx/nx, sqrt(3)/2 ky/ny) with kx = -fx + n1 nx + n2 nx/2, ky = -fy + n2 ny, so
  //   exp(-|d + u|^2/sigma^2) = exp(-|d|^2/sigma^2) px^kx py^ky exp(-|u|^2/sigma^2)
  //                           = E_c(f) S_c(u) Rx_fx(u) Ry_fy(u) exp(-|u|^2/sigma^2)
  // for the image class c = (n1, n2).  For |u| <= kTableShift the nearest image of d + u is one
  // of the classes whose table entry is non-zero, so the kernel is a max over a few dense,
  // vectorizable products.  class_gauss_[c] holds E_c over x-major offsets (0 where image c of
  // that offset cannot be the nearest, and in the padding).
  static constexpr int kImageReach = 3;  // images n1, n2 in [-3, 3] are candidates
  static constexpr int kMaxImageClasses = (2 * kImageReach + 1) * (2 * kImageReach + 1);
  bool tables_ok_ = false;
  std::vector<std::pair<int, int>> image_classes_;  // (n1, n2)
  std::vector<AlignedVector> class_gauss_;
  std::vector<int> kernel_plan_;  // per row, the classes that occur on it (kernels.hpp)
  std::vector<double> class_scale_, rx_;
  AlignedVector ry_;
};

}  // namespace gridnav
