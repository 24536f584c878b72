// See gridnav/module_set.hpp.
#include "gridnav/module_set.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "format.hpp"
#include "gridnav/decoder.hpp"

namespace gridnav {
using detail::fmt;

std::vector<ModuleSpec> ModuleSetParams::default_modules(int M, double alpha, double beta, double ratio,
                                                         double orientation_step, int nx, int ny) {
  if (M < 1) throw std::invalid_argument("modules must be >= 1, got " + std::to_string(M));
  std::vector<ModuleSpec> out;
  for (int m = 0; m < M; ++m)
    out.push_back(ModuleSpec{alpha / std::pow(ratio, m), beta + m * orientation_step, nx, ny});
  return out;
}

void ModuleSetParams::validate() const {
  if (modules.empty()) throw std::invalid_argument("modules: at least one grid module is needed");
  for (std::size_t m = 0; m < modules.size(); ++m) {
    const ModuleSpec& s = modules[m];
    const std::string which = "module " + std::to_string(m) + ": ";
    if (!(std::isfinite(s.alpha) && s.alpha >= IntegratorParams::kMinAlpha && s.alpha <= IntegratorParams::kMaxAlpha))
      throw std::invalid_argument(which + "alpha must be in [" + fmt(IntegratorParams::kMinAlpha) + ", " +
                                  fmt(IntegratorParams::kMaxAlpha) +
                                  "] (sheet units per metre: a grid spacing of 1 mm to 1000 km), got " + fmt(s.alpha));
    if (!std::isfinite(s.beta)) throw std::invalid_argument(which + "beta must be finite (rad), got " + fmt(s.beta));
    NetworkParams n = network;
    n.nx = s.nx;
    n.ny = s.ny;
    n.validate();
  }
  integrator.validate();
  validate_decoding();
  // The search square must hold an image of the coarsest module's phase (the hexagonal lattice's
  // covering radius is 0.58 spacings): at least two coarsest spacings on a side.
  double coarsest = 0.0;
  for (const ModuleSpec& s : modules) coarsest = std::max(coarsest, 1.0 / s.alpha);
  if (modules.size() > 1 && decode_range_m < 2.0 * coarsest)
    throw std::invalid_argument("decode_range_m must be at least twice the coarsest grid spacing (" +
                                fmt(2.0 * coarsest) + " m here), got " + fmt(decode_range_m));
}

void ModuleSetParams::validate_decoding() const {
  if (!(phase_tolerance > 0.0 && phase_tolerance < 0.5))
    throw std::invalid_argument("phase_tolerance must be in (0, 0.5) sheet units, got " + fmt(phase_tolerance));
  if (!(std::isfinite(decode_range_m) && decode_range_m > 0.0))
    throw std::invalid_argument("decode_range_m must be finite and > 0 (m), got " + fmt(decode_range_m));
  // A search refines every image of the coarsest module's phase in the square: their number
  // grows as (decode_range_m / coarsest spacing)^2: at the bound 1.15 million, one search 3.1 s
  // (five modules, 4 km, on a loaded 2-core VM; 0.025 s at the default 500 m).  One
  // module does not decode: no search.
  double coarsest = 0.0;
  for (const ModuleSpec& s : modules)
    if (std::isfinite(s.alpha) && s.alpha > 0.0) coarsest = std::max(coarsest, 1.0 / s.alpha);
  if (modules.size() > 1 && coarsest > 0.0 && decode_range_m > kMaxDecodeSpacings * coarsest)
    throw std::invalid_argument("decode_range_m must be at most " + fmt(kMaxDecodeSpacings) +
                                " coarsest grid spacings (" + fmt(kMaxDecodeSpacings * coarsest) +
                                " m here: a search costs (decode_range_m / spacing)^2), got " + fmt(decode_range_m));
}

std::vector<ModuleGeometry> ModuleSet::geometry(const std::vector<ModuleSpec>& modules) {
  std::vector<ModuleGeometry> out;
  for (const ModuleSpec& s : modules) {
    const double c = std::cos(s.beta), sn = std::sin(s.beta);
    Eigen::Matrix2d R;
    R << c, -sn, sn, c;
    out.push_back(ModuleGeometry{s.alpha * R, s.alpha});  // gamma = 1/alpha: (gamma R^-1)^-1 = alpha R
  }
  return out;
}

namespace {
const ModuleSetParams& validated(const ModuleSetParams& p) {
  p.validate();
  return p;
}
}  // namespace

ModuleSet::ModuleSet(const ModuleSetParams& params, const Eigen::Vector2d& position)
    : params_(validated(params)), decoder_(geometry(params.modules), params.phase_tolerance, params.decode_range_m) {
  for (std::size_t m = 0; m < params_.modules.size(); ++m) {
    const ModuleSpec& s = params_.modules[m];
    NetworkParams n = params_.network;
    n.nx = s.nx;
    n.ny = s.ny;
    n.seed = params_.network.seed + m;  // each module its own initial activity and noise
    IntegratorParams ip = params_.integrator;
    ip.alpha = s.alpha;
    ip.beta = s.beta;
    if (params_.modules.size() > 1) ip.gamma = 0.0;  // 1/alpha: the decoder reads metres
    modules_.push_back(std::make_unique<PathIntegrator>(std::make_shared<GridCellNetwork>(n), ip));
  }
  reanchor(position);
}

ModuleSet::ModuleSet(const ModuleSet& other)
    : params_(other.params_), anchor_phase_(other.anchor_phase_), anchor_(other.anchor_), decoder_(other.decoder_) {
  for (const auto& m : other.modules_) modules_.push_back(m->deep_copy());
}

ModuleSet& ModuleSet::operator=(const ModuleSet& other) {
  if (this != &other) {
    ModuleSet copy(other);
    params_ = copy.params_;
    modules_ = std::move(copy.modules_);
    anchor_phase_ = copy.anchor_phase_;
    anchor_ = copy.anchor_;
    decoder_ = copy.decoder_;
  }
  return *this;
}

void ModuleSet::update(double vx, double vy, double dt) {
  for (auto& m : modules_) m->update(vx, vy, dt);
}

void ModuleSet::update_many(
    const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>& velocities,
    const Eigen::Ref<const Eigen::VectorXd>& dt) {
  for (auto& m : modules_)
    for (Eigen::Index k = 0; k < velocities.rows(); ++k) m->update(velocities(k, 0), velocities(k, 1), dt[k]);
}

void ModuleSet::shift(const Eigen::Vector2d& dx) {
  for (auto& m : modules_) m->shift(dx);
}

void ModuleSet::reanchor(const Eigen::Vector2d& position) {
  if (!position.allFinite()) throw std::invalid_argument("reanchor: position must be finite (m)");
  if (anchor_phase_.empty()) {  // the first anchor: the phases as they are now encode `position`
    anchor_ = position;
    for (auto& m : modules_) {
      m->reset(position);
      anchor_phase_.push_back(m->phase());
    }
    return;
  }
  // Move each bump the shortest way to the phase `position` has on its lattice.
  const std::vector<ModuleGeometry> geo = geometry(params_.modules);
  for (std::size_t k = 0; k < modules_.size(); ++k) {
    PathIntegrator& m = *modules_[k];
    const Eigen::Vector2d wanted = anchor_phase_[k] + geo[k].sheet_from_world * (position - anchor_);
    const Eigen::Vector2d move = SheetGeometry::nearest_image(wanted - m.phase());
    m.shift(geo[k].sheet_from_world.inverse() * move);
    m.reset(position);
  }
}

std::vector<Eigen::Vector2d> ModuleSet::phase_deltas() const {
  std::vector<Eigen::Vector2d> out;
  for (std::size_t k = 0; k < modules_.size(); ++k)
    out.push_back(SheetGeometry::nearest_image(modules_[k]->phase() - anchor_phase_[k]));
  return out;
}

PhaseDecode ModuleSet::decode() const {
  PhaseDecode d = decoder_.decode(phase_deltas());
  d.position = anchor_ + d.displacement;
  return d;
}

PhaseDecode ModuleSet::decode_near(const Eigen::Vector2d& hint) const {
  PhaseDecode d = decoder_.decode_near(phase_deltas(), hint - anchor_);
  d.position = anchor_ + d.displacement;
  return d;
}

ModuleSet::State ModuleSet::save() const {
  State s;
  for (const auto& m : modules_) s.modules.push_back(m->save());
  return s;
}

void ModuleSet::restore(const State& state) {
  if (state.modules.size() != modules_.size())
    throw std::invalid_argument("restore: the state holds " + std::to_string(state.modules.size()) + " modules, not " +
                                std::to_string(modules_.size()));
  for (std::size_t k = 0; k < modules_.size(); ++k) modules_[k]->restore(state.modules[k]);
}

}  // namespace gridnav
