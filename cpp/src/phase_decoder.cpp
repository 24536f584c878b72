// See gridnav/phase_decoder.hpp.
#include "gridnav/phase_decoder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "gridnav/sheet.hpp"

namespace gridnav {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
const double kSqrt3_2 = std::sqrt(3.0) / 2.0;

// Lattice basis (columns a1, a2) and its inverse.
Eigen::Matrix2d lattice() {
  Eigen::Matrix2d B;
  B << 1.0, 0.5, 0.0, kSqrt3_2;
  return B;
}

// Calls f(d) for every lattice image d = W (delta + B n) inside the square |d - center| <= half
// (each axis).
template <class F>
void for_each_image(const Eigen::Matrix2d& A, const Eigen::Matrix2d& W, const Eigen::Vector2d& delta, double half,
                    const Eigen::Vector2d& center, F&& f) {
  const Eigen::Matrix2d B = lattice(), B_inv = B.inverse();
  double lo1 = kInf, hi1 = -kInf, lo2 = kInf, hi2 = -kInf;
  for (double sx : {-half, half}) {
    for (double sy : {-half, half}) {
      const Eigen::Vector2d c = B_inv * (A * (center + Eigen::Vector2d(sx, sy)) - delta);
      lo1 = std::min(lo1, c.x());
      hi1 = std::max(hi1, c.x());
      lo2 = std::min(lo2, c.y());
      hi2 = std::max(hi2, c.y());
    }
  }
  for (long n2 = static_cast<long>(std::floor(lo2)); n2 <= static_cast<long>(std::ceil(hi2)); ++n2) {
    for (long n1 = static_cast<long>(std::floor(lo1)); n1 <= static_cast<long>(std::ceil(hi1)); ++n1) {
      const Eigen::Vector2d d = W * (delta + B * Eigen::Vector2d(static_cast<double>(n1), static_cast<double>(n2)));
      if (std::abs(d.x() - center.x()) <= half && std::abs(d.y() - center.y()) <= half) f(d);
    }
  }
}
}  // namespace

PhaseDecoder::PhaseDecoder(std::vector<ModuleGeometry> modules, double tolerance, double search_side)
    : tolerance_(tolerance), search_side_(search_side) {
  if (modules.empty()) throw std::invalid_argument("PhaseDecoder: at least one module is needed");
  if (!(tolerance > 0.0 && tolerance < 0.5))
    throw std::invalid_argument("phase_tolerance must be in (0, 0.5) sheet units, got " + std::to_string(tolerance));
  if (!(std::isfinite(search_side) && search_side > 0.0))
    throw std::invalid_argument("decode_range_m must be finite and > 0 (m), got " + std::to_string(search_side));
  order_.resize(modules.size());
  std::iota(order_.begin(), order_.end(), 0);
  std::stable_sort(order_.begin(), order_.end(), [&](int a, int b) { return modules[a].alpha < modules[b].alpha; });
  for (int k : order_) {
    const ModuleGeometry& m = modules[static_cast<std::size_t>(k)];
    if (!m.sheet_from_world.allFinite() || std::abs(m.sheet_from_world.determinant()) < 1e-300)
      throw std::invalid_argument("PhaseDecoder: a module's sheet_from_world matrix is singular");
    modules_.push_back(m);
    world_from_sheet_.push_back(m.sheet_from_world.inverse());
    alpha_sq_sum_ += (m.sheet_from_world.transpose() * m.sheet_from_world).trace() / 2.0;
  }
}

double PhaseDecoder::sum_squares(const std::vector<Eigen::Vector2d>& deltas, const Eigen::Vector2d& d,
                                 double* max_r) const {
  double sum = 0.0, worst = 0.0;
  for (std::size_t k = 0; k < modules_.size(); ++k) {
    const Eigen::Vector2d r =
        SheetGeometry::nearest_image(modules_[k].sheet_from_world * d - deltas[static_cast<std::size_t>(order_[k])]);
    sum += r.squaredNorm();
    worst = std::max(worst, r.norm());
  }
  if (max_r) *max_r = worst;
  return sum;
}

double PhaseDecoder::max_residual(const std::vector<Eigen::Vector2d>& deltas, const Eigen::Vector2d& d) const {
  double worst = 0.0;
  sum_squares(deltas, d, &worst);
  return worst;
}

Eigen::Vector2d PhaseDecoder::refine(const std::vector<Eigen::Vector2d>& deltas, Eigen::Vector2d d) const {
  for (std::size_t k = 1; k < modules_.size(); ++k) {  // coarse to fine: each moves d less
    const Eigen::Vector2d r =
        SheetGeometry::nearest_image(modules_[k].sheet_from_world * d - deltas[static_cast<std::size_t>(order_[k])]);
    d -= world_from_sheet_[k] * r;
  }
  for (int iteration = 0; iteration < 2; ++iteration) {  // least squares over every module
    Eigen::Vector2d gradient = Eigen::Vector2d::Zero();
    for (std::size_t k = 0; k < modules_.size(); ++k) {
      const Eigen::Vector2d r =
          SheetGeometry::nearest_image(modules_[k].sheet_from_world * d - deltas[static_cast<std::size_t>(order_[k])]);
      gradient += modules_[k].sheet_from_world.transpose() * r;
    }
    d -= gradient / alpha_sq_sum_;
  }
  return d;
}

PhaseDecode PhaseDecoder::decode(const std::vector<Eigen::Vector2d>& deltas) const {
  return decode_around(deltas, Eigen::Vector2d::Zero());
}

PhaseDecode PhaseDecoder::decode_around(const std::vector<Eigen::Vector2d>& deltas,
                                        const Eigen::Vector2d& center) const {
  if (deltas.size() != modules_.size())
    throw std::invalid_argument("decode: " + std::to_string(deltas.size()) + " phases for " +
                                std::to_string(modules_.size()) + " modules");
  struct Candidate {
    Eigen::Vector2d d;
    double sum_squares, worst;
  };
  std::vector<Candidate> found;
  for_each_image(modules_[0].sheet_from_world, world_from_sheet_[0], deltas[static_cast<std::size_t>(order_[0])],
                 0.5 * search_side_, center, [&](const Eigen::Vector2d& start) {
                   Candidate c{refine(deltas, start), 0.0, 0.0};
                   c.sum_squares = sum_squares(deltas, c.d, &c.worst);
                   found.push_back(c);
                 });
  PhaseDecode best;
  best.sum_squares = kInf;
  best.runner_up = kInf;
  best.candidates = static_cast<int>(found.size());
  for (const Candidate& c : found) {
    if (c.sum_squares < best.sum_squares) {
      best.sum_squares = c.sum_squares;
      best.displacement = c.d;
      best.max_residual = c.worst;
    }
  }
  // Elsewhere (more than half the finest spacing from the best): the best there is runner_up,
  // and a consistent one there means the square holds an alias of the code (it is larger than
  // the unambiguous range): the phases alone cannot tell which is right.
  const double finest_spacing = 1.0 / modules_.back().alpha;
  for (const Candidate& c : found) {
    if ((c.d - best.displacement).norm() <= 0.5 * finest_spacing) continue;
    best.runner_up = std::min(best.runner_up, c.sum_squares);
    best.ambiguous = best.ambiguous || c.worst < tolerance_;
  }
  best.confident = !found.empty() && best.max_residual < tolerance_ && !best.ambiguous;
  return best;
}

PhaseDecode PhaseDecoder::decode_near(const std::vector<Eigen::Vector2d>& deltas, const Eigen::Vector2d& hint) const {
  if (deltas.size() != modules_.size())
    throw std::invalid_argument("decode_near: " + std::to_string(deltas.size()) + " phases for " +
                                std::to_string(modules_.size()) + " modules");
  // From the hint, snapped onto the coarsest module first.
  const Eigen::Vector2d r0 =
      SheetGeometry::nearest_image(modules_[0].sheet_from_world * hint - deltas[static_cast<std::size_t>(order_[0])]);
  const Eigen::Vector2d d = refine(deltas, hint - world_from_sheet_[0] * r0);
  PhaseDecode near;
  near.displacement = d;
  near.sum_squares = sum_squares(deltas, d, &near.max_residual);
  near.runner_up = kInf;
  near.candidates = 1;
  near.confident = near.max_residual < tolerance_;
  // A consistent candidate next to the hint continues the track (as phase unwrapping does), also
  // beyond the searched square where the code alone would be ambiguous: no search needed.
  if (near.confident) return near;
  // Else search the square around the hint (a track lost far from the anchor can be found again).
  PhaseDecode global = decode_around(deltas, hint);
  global.candidates += 1;
  return global;
}

double PhaseDecoder::unambiguous_range(const std::vector<ModuleGeometry>& modules, double tolerance,
                                       double search_limit) {
  if (!(std::isfinite(search_limit) && search_limit > 0.0))
    throw std::invalid_argument("search_limit must be finite and > 0 (m), got " + std::to_string(search_limit));
  const PhaseDecoder probe(modules, tolerance, 1.0);
  const std::vector<Eigen::Vector2d> zero(modules.size(), Eigen::Vector2d::Zero());
  const double coarsest = 1.0 / probe.modules_.front().alpha, finest = 1.0 / probe.modules_.back().alpha;
  // Search squares of growing size: the first match found in one is the nearest (Chebyshev).
  for (double half = std::min(search_limit, 4.0 * coarsest);; half = std::min(search_limit, 3.0 * half)) {
    double nearest = kInf;
    for_each_image(probe.modules_[0].sheet_from_world, probe.world_from_sheet_[0], zero[0], half,
                   Eigen::Vector2d::Zero(), [&](const Eigen::Vector2d& start) {
                     if (start.norm() < 0.5 * finest) return;  // the true position itself
                     const Eigen::Vector2d d = probe.refine(zero, start);
                     if (d.norm() < 0.5 * finest) return;
                     if (probe.max_residual(zero, d) < tolerance)
                       nearest = std::min(nearest, std::max(std::abs(d.x()), std::abs(d.y())));
                   });
    if (nearest <= half) return nearest;
    if (half >= search_limit) return kInf;
  }
}

double PhaseDecoder::theoretical_range(const std::vector<ModuleGeometry>& modules, double tolerance) {
  if (modules.empty()) throw std::invalid_argument("theoretical_range: at least one module (spacing) is needed");
  if (!(tolerance > 0.0 && tolerance < 0.5))
    throw std::invalid_argument("tolerance must be in (0, 0.5) sheet units, got " + std::to_string(tolerance));
  const double pi = 3.14159265358979323846;
  const double per_module = 2.0 * pi * tolerance * tolerance / std::sqrt(3.0);  // area fraction that matches
  double finest = kInf, fraction = 1.0;
  for (const auto& m : modules) {
    finest = std::min(finest, 1.0 / m.alpha);
    fraction *= per_module;
  }
  const double blob = pi * (tolerance * finest) * (tolerance * finest);
  return 0.5 * std::sqrt(blob / fraction);
}

}  // namespace gridnav
