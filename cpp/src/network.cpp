#include "gridnav/network.hpp"

#include "format.hpp"
#include "simd/kernels.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace gridnav {
using detail::fmt;
namespace {

// log(exp(x) + exp(y)) for x possibly -inf.
double log_add_exp(double x, double y) {
  if (x == -std::numeric_limits<double>::infinity()) return y;
  if (y == -std::numeric_limits<double>::infinity()) return x;
  const double m = std::max(x, y);
  return m + std::log1p(std::exp(-std::abs(x - y)));
}

// Deterministic uniform [0, 1) from the splitmix64 generator: small, fast, and
// identical on every platform, independent of the standard library's generators and
// distributions.
class Uniform01 {
 public:
  explicit Uniform01(std::uint64_t seed) : state_(seed) {}
  double next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

}  // namespace

Metric parse_metric(const std::string& name) {
  if (name == "exact") return Metric::kExact;
  if (name == "guanella7") return Metric::kGuanella7;
  throw std::invalid_argument("metric must be 'exact' or 'guanella7', got '" + name + "'");
}
Method parse_method(const std::string& name) {
  if (name == "fft") return Method::kFft;
  if (name == "dense") return Method::kDense;
  throw std::invalid_argument("method must be 'fft' or 'dense', got '" + name + "'");
}
std::string to_string(Metric metric) { return metric == Metric::kExact ? "exact" : "guanella7"; }
std::string to_string(Method method) { return method == Method::kFft ? "fft" : "dense"; }

void NetworkParams::validate() const {
  // Memory: the FFT method keeps a few arrays of nx * ny, the dense one an (nx ny)^2 weight matrix
  // (checked before the sheet is built).
  const long long cells = static_cast<long long>(nx) * ny;
  const long long most = method == Method::kDense ? kMaxDenseCells : kMaxCells;
  if (nx > 0 && ny > 0 && cells > most)
    throw std::invalid_argument(
        "nx * ny must be at most " + std::to_string(most) + " cells with method '" + to_string(method) + "' (" +
        (method == Method::kDense ? "an (nx ny)^2 weight matrix" : "memory per module") + "), got " +
        std::to_string(nx) + " x " + std::to_string(ny) + " = " + std::to_string(cells));
  SheetGeometry(nx, ny);  // throws for odd nx and small sizes
  if (!(std::isfinite(I) && I > 0.0)) throw std::invalid_argument("I must be finite and > 0, got " + fmt(I));
  if (!(std::isfinite(T) && T >= 0.0 && T < I))
    throw std::invalid_argument("T must be in [0, I) = [0, " + fmt(I) + "), got " + fmt(T));
  if (!(std::isfinite(sigma) && sigma > 0.0 && sigma <= 2.0))
    throw std::invalid_argument("sigma must be in (0, 2] sheet units, got " + fmt(sigma));
  if (!(std::isfinite(tau) && tau >= 0.0 && tau <= 1.0))
    throw std::invalid_argument("tau must be in [0, 1], got " + fmt(tau));
  if (metric == Metric::kGuanella7 && method == Method::kFft)
    throw std::invalid_argument(
        "method must be 'dense' when metric is 'guanella7': the 7-shift formula is not "
        "translation invariant, so it has no convolution form");
  if (!(std::isfinite(noise_std) && noise_std >= 0.0 && noise_std <= 1.0))
    throw std::invalid_argument("noise_std must be in [0, 1] (of the mean activity, per step), got " + fmt(noise_std));
}

GridCellNetwork::GridCellNetwork(const NetworkParams& params)
    : params_(params), sheet_((params.validate(), params.nx), params.ny), fft_(params.nx, params.ny) {
  const int n = sheet_.size();
  log_one_minus_tau_ = params_.tau < 1.0 ? std::log1p(-params_.tau) : -std::numeric_limits<double>::infinity();
  log_tau_ = params_.tau > 0.0 ? std::log(params_.tau) : -std::numeric_limits<double>::infinity();
  // Initial activity uniform in [0, 1/sqrt(N)), as in the paper.
  Uniform01 rng(params_.seed);
  Eigen::VectorXd A(n);
  const double top = 1.0 / std::sqrt(static_cast<double>(n));
  for (int l = 0; l < n; ++l) A[l] = top * rng.next();
  noise_state_ = params_.seed ^ 0xD1B54A32D192ED03ULL;  // the noise's own stream
  next_.resize(n);
  if (params_.method == Method::kFft) {
    const int size = fft_.buffer_size();
    for (AlignedVector* b : {&next_x_, &kernel_, &z_re_, &z_im_, &p_re_, &p_im_}) b->assign(size, 0.0);
    pair_mask_re_.assign(fft_.pair_stride(), 0.0);
    pair_mask_im_.assign(fft_.pair_stride(), 0.0);
    for (int iy = 0; iy < params_.ny; ++iy) (iy % 2 == 0 ? pair_mask_re_ : pair_mask_im_)[iy / 2] = 1.0;
    build_kernel_tables();
  }
  set_activity(A);
}

void GridCellNetwork::set_activity(const Eigen::Ref<const Eigen::VectorXd>& A) {
  if (A.size() != sheet_.size())
    throw std::invalid_argument("A must have N = nx * ny = " + std::to_string(sheet_.size()) + " elements, got " +
                                std::to_string(A.size()));
  if (!A.allFinite()) throw std::invalid_argument("A must be finite");
  if ((A.array() < 0.0).any()) throw std::invalid_argument("A must be non-negative");
  // Scale by the largest entry first so that a huge but finite A cannot overflow the sum.
  const double peak = A.maxCoeff();
  if (!(peak > 0.0)) throw std::invalid_argument("A must have a positive sum");
  const Eigen::VectorXd shape = A / peak;
  const double total = shape.sum();
  a_ = shape / total;
  a_stale_ = false;
  log_s_ = std::log(peak) + std::log(total);
  if (params_.method == Method::kFft) sync_xmajor();
}

void GridCellNetwork::sync_xmajor() {
  const int nx = sheet_.nx(), ny = sheet_.ny(), y_row_stride = fft_.y_stride();
  ax_.assign(fft_.buffer_size(), 0.0);
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) ax_[static_cast<size_t>(ix) * y_row_stride + iy] = a_[iy * nx + ix];
  ax_sum_ = 1.0;
  a_sum_ = a_.sum();
}

const Eigen::VectorXd& GridCellNetwork::activity() const {
  if (a_stale_) {
    const int nx = sheet_.nx(), ny = sheet_.ny();
    detail::kernels().transpose_scale({ax_.data(), nx, ny, fft_.y_stride()}, 1.0 / ax_sum_, {a_.data(), ny, nx, nx});
    a_stale_ = false;
  }
  return a_;
}

const double* GridCellNetwork::activity_xmajor(int* stride) const {
  if (params_.method != Method::kFft) return nullptr;
  *stride = fft_.y_stride();
  return ax_.data();
}

Eigen::VectorXd GridCellNetwork::literal_activity() const {
  const double s = std::exp(log_s_);
  if (!std::isfinite(s) || s == 0.0)
    throw std::overflow_error(
        "the literal activity exp(log_scale) * a is not representable in double "
        "precision (log_scale = " +
        fmt(log_s_) + "); use activity and log_scale");
  return s * activity();
}

Eigen::MatrixXd GridCellNetwork::weights(const Eigen::Vector2d& u) const {
  const int n = sheet_.size();
  const auto& c = sheet_.cell_positions();
  const double inv_s2 = 1.0 / (params_.sigma * params_.sigma);
  Eigen::MatrixXd W(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d d(c(i, 0) - c(j, 0) + u.x(), c(i, 1) - c(j, 1) + u.y());
      const double dist =
          params_.metric == Metric::kExact ? SheetGeometry::distance_exact(d) : SheetGeometry::distance_guanella7(d);
      W(i, j) = params_.I * std::exp(-dist * dist * inv_s2) - params_.T;
    }
  }
  return W;
}

void GridCellNetwork::build_kernel_tables() {
  const int nx = sheet_.nx(), ny = sheet_.ny(), y_row_stride = fft_.y_stride();
  const double inv_s2 = 1.0 / (params_.sigma * params_.sigma);
  image_classes_.clear();
  class_gauss_.clear();
  double worst_exponent = 0.0;
  auto class_index = [&](int n1, int n2) {
    for (size_t c = 0; c < image_classes_.size(); ++c)
      if (image_classes_[c] == std::make_pair(n1, n2)) return static_cast<int>(c);
    image_classes_.emplace_back(n1, n2);
    class_gauss_.emplace_back(fft_.buffer_size(), 0.0);
    return static_cast<int>(image_classes_.size() - 1);
  };
  // Offset f = (fx, fy) is j - i; the kernel needed is G(c_i - c_j + u), c_i - c_j = -f.
  for (int fx = 0; fx < nx; ++fx) {
    for (int fy = 0; fy < ny; ++fy) {
      struct Image {
        double norm;
        int n1, n2;
      };
      std::vector<Image> images;
      double nearest = std::numeric_limits<double>::infinity();
      for (int n2 = -kImageReach; n2 <= kImageReach; ++n2) {
        for (int n1 = -kImageReach; n1 <= kImageReach; ++n1) {
          const int kx = -fx + n1 * nx + n2 * (nx / 2);
          const int ky = -fy + n2 * ny;
          const double norm = std::hypot(static_cast<double>(kx) / nx, kHalfSqrt3 * static_cast<double>(ky) / ny);
          images.push_back({norm, n1, n2});
          nearest = std::min(nearest, norm);
        }
      }
      for (const Image& im : images) {
        if (im.norm > nearest + 2.0 * kTableShift + 1e-12) continue;
        class_gauss_[class_index(im.n1, im.n2)][static_cast<size_t>(fx) * y_row_stride + fy] =
            std::exp(-im.norm * im.norm * inv_s2);
        worst_exponent = std::max(worst_exponent, im.norm * im.norm * inv_s2);
        worst_exponent = std::max(worst_exponent, 2.0 * (im.norm + 1.0) * kTableShift * inv_s2);
      }
    }
  }
  // The factorized form multiplies tiny by huge numbers; use it only where no factor can
  // underflow or overflow (exponents well inside +-700).
  tables_ok_ = worst_exponent < 600.0;
  // Per row, the classes that can be the nearest image somewhere on it.
  kernel_plan_.clear();
  for (int fx = 0; fx < nx; ++fx) {
    std::vector<int> used;
    for (size_t c = 0; c < class_gauss_.size(); ++c)
      for (int fy = 0; fy < ny; ++fy)
        if (class_gauss_[c][static_cast<size_t>(fx) * y_row_stride + fy] != 0.0) {
          used.push_back(static_cast<int>(c));
          break;
        }
    kernel_plan_.push_back(static_cast<int>(used.size()));
    kernel_plan_.insert(kernel_plan_.end(), used.begin(), used.end());
  }
  class_scale_.assign(image_classes_.size(), 0.0);
  rx_.assign(nx, 0.0);
  ry_.assign(y_row_stride, 0.0);  // stays 0 in the padding, so the kernel's padding is 0
}

const double* GridCellNetwork::evaluate_kernel(const Eigen::Vector2d& u, int* stride) {
  if (params_.method != Method::kFft) throw std::logic_error("evaluate_kernel needs method 'fft'");
  if (!u.allFinite()) throw std::invalid_argument("u must be finite");
  compute_kernel(u, 1.0);
  *stride = fft_.y_stride();
  return kernel_.data();
}

void GridCellNetwork::compute_kernel(const Eigen::Vector2d& u, double gain) {
  const int nx = sheet_.nx(), ny = sheet_.ny(), y_row_stride = fft_.y_stride();
  const double inv_s2 = 1.0 / (params_.sigma * params_.sigma);
  if (tables_ok_ && u.norm() <= kTableShift) {
    const double lx = -2.0 * u.x() / nx * inv_s2;               // log px
    const double ly = -2.0 * kHalfSqrt3 * u.y() / ny * inv_s2;  // log py
    for (size_t c = 0; c < image_classes_.size(); ++c) {
      const auto [n1, n2] = image_classes_[c];
      class_scale_[c] = std::exp(lx * (n1 * nx + n2 * (nx / 2)) + ly * (n2 * ny));
    }
    // px^-fx and py^-fy by repeated multiplication (relative rounding ~ nx ulp).
    const double step_x = std::exp(-lx), step_y = std::exp(-ly);
    rx_[0] = gain * std::exp(-u.squaredNorm() * inv_s2);
    for (int fx = 1; fx < nx; ++fx) rx_[fx] = rx_[fx - 1] * step_x;
    ry_[0] = 1.0;
    for (int fy = 1; fy < ny; ++fy) ry_[fy] = ry_[fy - 1] * step_y;
    // Table pointers gathered per call (not stored), so that copies of the network stay valid.
    const double* tables[kMaxImageClasses];
    for (size_t c = 0; c < class_gauss_.size(); ++c) tables[c] = class_gauss_[c].data();
    // Whole padded rows, so that the kernel's padding is written too (0: ry_ is 0 there).
    detail::kernels().kernel_from_tables({tables, class_scale_.data(), kernel_plan_.data()}, rx_.data(), ry_.data(),
                                         {kernel_.data(), nx, y_row_stride, y_row_stride});
    return;
  }
  for (int fx = 0; fx < nx; ++fx) {
    for (int fy = 0; fy < ny; ++fy) {
      const Eigen::Vector2d d(-static_cast<double>(fx) / nx + u.x(),
                              -kHalfSqrt3 * static_cast<double>(fy) / ny + u.y());
      const double dist2 = SheetGeometry::nearest_image(d).squaredNorm();
      kernel_[static_cast<size_t>(fx) * y_row_stride + fy] = gain * std::exp(-dist2 * inv_s2);
    }
  }
}

void GridCellNetwork::step_fft(const Eigen::Vector2d& u, double& total) {
  // B_j = I sum_i a_i G(c_i - c_j + u) - T sum(a): a group convolution of a with the kernel.
  // a (real) and the kernel (real) share one complex transform, z = ax_ + i ax_sum_ G with
  // a = ax_ / ax_sum_: both halves keep the magnitudes of a and G, as with a normalized a, so
  // separating their spectra loses no precision whatever the scale of ax_.
  const auto& k = detail::kernels();
  const int nx = sheet_.nx(), ny = sheet_.ny();
  compute_kernel(u, ax_sum_);
  fft_.forward_padded(ax_.data(), kernel_.data(), z_re_.data(), z_im_.data());
  // Half spectrum of the product: 4 A(k) K(k) from Z(k) and Z(-k), with 1/4 and 1/ax_sum_^2 folded in.
  const double inv_sum = 1.0 / ax_sum_;
  const int half_stride = fft_.half_stride(), pair_stride = fft_.pair_stride();
  k.hermitian_product({z_re_.data(), z_im_.data(), ny, nx, fft_.x_stride()}, 0.25 * inv_sum * inv_sum,
                      {p_re_.data(), p_im_.data(), ny, half_stride, half_stride});
  fft_.inverse_real_padded(p_re_.data(), p_im_.data(), z_re_.data(), z_im_.data());
  // relu(B) / total_guess_ (relu is positively homogeneous): when the total changes slowly, the
  // stored ax_ sums to about 1 without a normalization pass.
  const double c = 1.0 / total_guess_;
  const double stored = k.relu_unpack({z_re_.data(), z_im_.data(), nx, pair_stride, pair_stride}, params_.I * c,
                                      params_.T * a_sum_ * c, {pair_mask_re_.data(), pair_mask_im_.data()},
                                      {next_x_.data(), nx, 2 * pair_stride, fft_.y_stride()});
  double stored_sum = stored;
  if (noise_on_ && params_.noise_std > 0.0 && stored > 0.0 && std::isfinite(stored))  // x-major: nx rows of ny
    stored_sum = add_noise(next_x_.data(), nx, ny, fft_.y_stride(), stored);
  total = stored_sum * total_guess_;
  if (!(total > 0.0) || !std::isfinite(total)) return;  // the state stays as it was
  ax_.swap(next_x_);
  ax_sum_ = stored_sum;
  total_guess_ = total;
  if (!(ax_sum_ > 1e-100 && ax_sum_ < 1e100)) {  // a jump in the total: normalize outright
    for (double& v : ax_) v /= ax_sum_;
    ax_sum_ = 1.0;
  }
  a_sum_ = 1.0;     // sum(ax_ / ax_sum_), exactly 1 up to rounding
  a_stale_ = true;  // activity() normalizes and transposes on demand
}

double GridCellNetwork::gaussian() {
  auto uniform = [this] {
    std::uint64_t z = (noise_state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;  // in (0, 1)
  };
  const double r = std::sqrt(-2.0 * std::log(uniform()));
  return r * std::cos(2.0 * kPi * uniform());
}

double GridCellNetwork::add_noise(double* rates, int rows, int row_length, int row_stride, double sum) {
  const double scale = params_.noise_std * sum / (static_cast<double>(rows) * row_length);
  double new_sum = 0.0;
  for (int r = 0; r < rows; ++r) {
    double* row = rates + static_cast<std::ptrdiff_t>(r) * row_stride;
    for (int k = 0; k < row_length; ++k) {
      row[k] = std::max(0.0, row[k] + scale * gaussian());
      new_sum += row[k];
    }
  }
  return new_sum;
}

void GridCellNetwork::step(const Eigen::Vector2d& u) {
  if (!u.allFinite() || u.norm() > kMaxShift)
    throw std::invalid_argument("u must be finite with |u| <= " + fmt(kMaxShift) +
                                " sheet units (one lattice period), got (" + fmt(u.x()) + ", " + fmt(u.y()) + ")");
  double total = 0.0;
  if (params_.method == Method::kDense) {
    const Eigen::VectorXd B = weights(u).transpose() * a_;
    for (int l = 0; l < sheet_.size(); ++l) {
      next_[l] = std::max(0.0, B[l]);
      total += next_[l];
    }
    if (noise_on_ && params_.noise_std > 0.0 && total > 0.0 && std::isfinite(total))
      total = add_noise(next_.data(), 1, sheet_.size(), sheet_.size(), total);
  } else {
    step_fft(u, total);
  }
  if (!(total > 0.0) || !std::isfinite(total)) {
    throw std::runtime_error("grid-cell activity died out (every B_j <= 0) after " + std::to_string(steps_) +
                             " steps: inhibition T is too strong for I and sigma, or the activity was "
                             "set to a pattern the weights cannot sustain");
  }
  if (params_.method == Method::kDense) {
    a_.swap(next_);
    a_ *= 1.0 / total;
  }
  log_s_ = log_add_exp(log_one_minus_tau_ + log_s_, log_tau_) + std::log(total);
  ++steps_;
}

void GridCellNetwork::step_many(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>& U) {
  // All or nothing: every row is checked before the first step, and a step that fails later
  // (the activity dies out) puts the state back as it was before the call.
  for (Eigen::Index r = 0; r < U.rows(); ++r) {
    if (!U.row(r).allFinite() || U.row(r).norm() > kMaxShift)
      throw std::invalid_argument("U row " + std::to_string(r) + " must be finite with |u| <= " + fmt(kMaxShift) +
                                  " sheet units (one lattice period), got (" + fmt(U(r, 0)) + ", " + fmt(U(r, 1)) +
                                  "); no step was applied");
  }
  if (U.rows() == 0) return;
  const State before = save_state();
  try {
    for (Eigen::Index r = 0; r < U.rows(); ++r) step(U.row(r).transpose());
  } catch (...) {
    restore_state(before);
    throw;
  }
}

GridCellNetwork::State GridCellNetwork::save_state() const {
  return State{a_, ax_, a_stale_, log_s_, ax_sum_, total_guess_, a_sum_, steps_, noise_state_};
}

void GridCellNetwork::restore_state(const State& state) {
  if (state.a.size() != a_.size() || state.ax.size() != ax_.size())
    throw std::invalid_argument("restore_state: the state was saved from a network of another size");
  a_ = state.a;
  ax_ = state.ax;
  a_stale_ = state.a_stale;
  log_s_ = state.log_s;
  ax_sum_ = state.ax_sum;
  total_guess_ = state.total_guess;
  a_sum_ = state.a_sum;
  steps_ = state.steps;
  noise_state_ = state.noise_state;
}

}  // namespace gridnav
