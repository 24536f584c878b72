// Several grid modules: networks of different spacings and orientations driven by one velocity,
// and the position their phases encode together.
//
// The entorhinal cortex holds grid modules whose spacings grow by a ratio of about 1.4 (Stensola
// et al. 2012; sqrt(2) here) with different orientations.  One module's phase says where the
// vehicle is only modulo one spacing; together the phases encode position uniquely over a range
// far larger than any spacing (Fiete et al. 2008; Mathis et al. 2012), which PhaseDecoder reads
// without the integrated accumulator.  A place-cell readout fed back into the modules (decode,
// then re-anchor every module to the decoded position) keeps their phases consistent under
// neural noise (Sreenivasan and Fiete 2011).  See docs/model.md.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "gridnav/network.hpp"
#include "gridnav/path_integrator.hpp"
#include "gridnav/phase_decoder.hpp"

namespace gridnav {

/// One module: its gain (sheet units per metre; spacing 1/alpha m), orientation (rad) and sheet.
struct ModuleSpec {
  double alpha = 1.0;
  double beta = 0.0;
  int nx = 30, ny = 30;
};

struct ModuleSetParams {
  std::vector<ModuleSpec> modules;  ///< at least one
  NetworkParams network;            ///< I, T, sigma, tau, metric, method, noise_std; seed + m for module m
  IntegratorParams integrator;      ///< settle_steps, settle_tolerance, max_settle_steps, max_shift
  double phase_tolerance = 0.05;    ///< sheet units: a decode consistent to this is certain (PhaseDecoder)
  double decode_range_m = 500.0;    ///< m: the side of the square around the anchor the decoder searches
  /// decode_range_m is at most this many coarsest grid spacings (validate_decoding).
  static constexpr double kMaxDecodeSpacings = 1000.0;

  /// M modules (M >= 1) from the finest spacing 1/alpha (m) up, each sqrt(2) coarser and turned by
  /// orientation_step (rad), all on nx x ny sheets: the defaults behind EstimatorConfig(modules=M).
  static std::vector<ModuleSpec> default_modules(int M, double alpha = 1.0, double beta = 0.0,
                                                 double ratio = std::sqrt(2.0),
                                                 double orientation_step = 7.0 * 3.14159265358979323846 / 180.0,
                                                 int nx = 30, int ny = 30);
  void validate() const;  ///< std::invalid_argument naming the parameter
  /// phase_tolerance in (0, 0.5) and decode_range_m in (0, kMaxDecodeSpacings coarsest spacings] with several modules
  /// (part of validate; also checked with a single module, which does not decode).
  void validate_decoding() const;
};

class ModuleSet {
 public:
  /// Builds and settles every module's network (std::runtime_error if one forms no single bump)
  /// and anchors them at position (m, ENU).
  ModuleSet(const ModuleSetParams& params, const Eigen::Vector2d& position);
  ModuleSet(const ModuleSet& other);  // deep: every network copied
  ModuleSet& operator=(const ModuleSet& other);

  /// The same world velocity (m/s, ENU) over dt (s) into every module (PathIntegrator::update).
  void update(double vx, double vy, double dt);
  /// update() for every row k of velocities (n x 2, m/s) with dt[k] (s), module by module: each
  /// module runs the whole sequence while its network is in cache (the modules are independent,
  /// so the result is that of n update() calls). Inputs must be finite, dt >= 0 (not checked).
  void update_many(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>& velocities,
                   const Eigen::Ref<const Eigen::VectorXd>& dt);
  /// Every module's bump and integrated position moved by dx (m), PathIntegrator::shift: a
  /// place-cell correction.
  void shift(const Eigen::Vector2d& dx);
  /// Place-cell feedback: moves each module's bump so that its phase encodes `position` (the
  /// shortest move on its lattice), its integrated position set to it.
  void reanchor(const Eigen::Vector2d& position);

  /// The phase changes (sheet units) of every module since the anchor.
  std::vector<Eigen::Vector2d> phase_deltas() const;
  /// The position the phases encode, from a global search (PhaseDecoder::decode), m ENU.
  PhaseDecode decode() const;
  /// The same from a hint (m, ENU; the search only when the hint does not check out).
  PhaseDecode decode_near(const Eigen::Vector2d& hint) const;
  const Eigen::Vector2d& anchor() const { return anchor_; }

  int size() const { return static_cast<int>(modules_.size()); }
  PathIntegrator& module(int m) { return *modules_[static_cast<std::size_t>(m)]; }
  const PathIntegrator& module(int m) const { return *modules_[static_cast<std::size_t>(m)]; }
  const PhaseDecoder& decoder() const { return decoder_; }
  const ModuleSetParams& params() const { return params_; }

  /// The modules' geometry for PhaseDecoder (their sheet_from_world = (gamma R(beta)^-1)^-1).
  static std::vector<ModuleGeometry> geometry(const std::vector<ModuleSpec>& modules);

  /// Evolving state, for checkpoints.
  struct State {
    std::vector<PathIntegrator::State> modules;
  };
  State save() const;
  void restore(const State& state);

 private:
  ModuleSetParams params_;
  std::vector<std::unique_ptr<PathIntegrator>> modules_;
  std::vector<Eigen::Vector2d> anchor_phase_;
  Eigen::Vector2d anchor_ = Eigen::Vector2d::Zero();
  PhaseDecoder decoder_;
};

}  // namespace gridnav
