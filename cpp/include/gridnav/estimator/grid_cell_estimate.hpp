// The grid-cell position estimate: the network driven by the integrated world velocity, its
// covariance, and its recalibration by absolute fixes through place cells.
//
// Place cells: a fix z (covariance R) becomes a place-cell pattern on the sheet centred on the
// phase of the fixed position, alpha R_beta z wrapped on the lattice.  It is mixed into the
// activity with the Kalman-like gain K = P (P + R)^-1 of the grid estimate's covariance P: a fix
// as uncertain as the estimate moves it halfway.  The mixture is a displacement interpolation
// between the bump and the place-cell pattern (the pattern has the bump's own shape): the bump
// moves by K (z - x) on the sheet (PathIntegrator::shift, the network's own input), which keeps
// it single at any distance, where a linear mixture (1 - w) a + w p of two bumps further apart
// than their width would leave two.  The position read out moves by the same, lattice-unwrapped
// amount, so it stays consistent with the bump.  P becomes (I - K) P (I - K)^T + K R K^T (Joseph
// form), the constant-error sensitivities restart from there.  Once anchored by a fix, P also
// grows by process_noise (m^2/s) per axis between fixes, as the EKF's does, for the errors the
// dead-reckoning model does not know (a heading bias that drifts or exceeds heading_bias_std):
// without it a drifting estimate would trust itself and gate the fixes out.  Before the first
// fix P is the dead-reckoning covariance alone.  See docs/model.md, eqs. 71-74.
//
// Several modules (ModuleSet): every module gets the velocity and the place-cell corrections; the
// position read out is the one their phases encode (PhaseDecoder, warm-started from the last
// decode moved by the interval), not an integrated accumulator.  Place-cell feedback: when the
// modules' phases disagree by more than a quarter of the decode tolerance (neural noise, the
// networks' own integration errors), every module is re-anchored to the decoded position.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "gridnav/estimator/dead_reckoning_covariance.hpp"
#include "gridnav/estimator/fix_gate.hpp"
#include "gridnav/estimator/velocity_integrator.hpp"
#include "gridnav/module_set.hpp"
#include "gridnav/network.hpp"
#include "gridnav/path_integrator.hpp"

namespace gridnav {

class GridCellEstimate {
 public:
  /// Builds and settles the network (PathIntegrator's constructor; std::runtime_error if no
  /// single bump forms), then starts at initial_position (m, ENU) with covariance
  /// initial_variance I (m^2).
  GridCellEstimate(const NetworkParams& network, const IntegratorParams& integrator,
                   const Eigen::Vector2d& initial_position, double initial_variance = 0.0, double process_noise = 0.0);
  /// Several modules (modules.modules.size() > 1: the phase-decoded estimate; one: as above).
  /// feedback: re-anchor the modules to the decoded position when their phases disagree.
  GridCellEstimate(const ModuleSetParams& modules, const Eigen::Vector2d& initial_position, double initial_variance,
                   double process_noise, bool feedback);

  /// Moves the bump by the interval's displacement v_world dt (PathIntegrator::update) and adds
  /// the interval to the covariance model (see docs/model.md, eqs. 47, 52-55 and 74).
  void apply(const VelocityInterval& interval, double heading_var);
  /// Moves the bump by a displacement given directly (m, world), e.g. a corrected one, with the
  /// interval for the covariance model.
  void apply(const Eigen::Vector2d& velocity_world, const VelocityInterval& interval, double heading_var);
  DeadReckoningCovariance& covariance_model() { return cov_; }

  /// A fix z (m, ENU) with covariance R (m^2), measured when the estimate had moved on by
  /// `ahead` (m) from its current position: gate, then place-cell recalibration (see above).
  /// See docs/model.md, eqs. 68 and 71-73.
  /// open_gap_variance (m^2 per axis): the unknown motion of a gap still open, part of P here.
  FixGate::Result apply_fix(const Eigen::Vector2d& z, const Eigen::Matrix2d& R, const Eigen::Vector2d& ahead,
                            FixGate& gate, double heading_bias_std, double dvl_scale_std,
                            double open_gap_variance = 0.0);

  /// A correction dx (m, ENU): every module's bump and the position read out move by dx (with
  /// several modules, the phases are decoded again near the moved position). See docs/model.md, eq. 72.
  void move(const Eigen::Vector2d& dx);

  Eigen::Matrix2d covariance(double heading_bias_std, double dvl_scale_std) const {
    return cov_.covariance(heading_bias_std, dvl_scale_std);
  }
  /// m, ENU: the integrated position (one module) or the phase-decoded one (several).
  const Eigen::Vector2d& position() const { return modules_.size() > 1 ? decoded_ : modules_.module(0).position(); }
  /// Module 0's integrator and network (the finest for modules = M; the first of a spacing list).
  PathIntegrator& integrator() { return modules_.module(0); }
  const PathIntegrator& integrator() const { return modules_.module(0); }
  const GridCellNetwork& network() const { return *modules_.module(0).network(); }
  const ModuleSet& modules() const { return modules_; }
  /// The last decode's largest phase residual (sheet units; 0 with one module).
  double phase_residual() const { return residual_; }
  /// Times the modules were re-anchored to their decoded position (place-cell feedback).
  long reanchors() const { return reanchors_; }
  /// Decodes that found no position consistent with every phase (the estimate then carried on
  /// from the last decoded position with the velocity).
  long decode_failures() const { return decode_failures_; }

  /// Evolving state for checkpoints (the network's activity, the position, the covariance model).
  struct State {
    ModuleSet::State modules;
    DeadReckoningCovariance cov;
    bool anchored;
    Eigen::Vector2d decoded;
    double residual;
    long reanchors, decode_failures;
  };
  State save() const {
    return State{modules_.save(), cov_, anchored_, decoded_, residual_, reanchors_, decode_failures_};
  }
  void restore(const State& s) {
    modules_.restore(s.modules);
    cov_ = s.cov;
    anchored_ = s.anchored;
    decoded_ = s.decoded;
    residual_ = s.residual;
    reanchors_ = s.reanchors;
    decode_failures_ = s.decode_failures;
  }

 private:
  void read_out(const Eigen::Vector2d& hint);

  ModuleSet modules_;
  Eigen::Vector2d decoded_ = Eigen::Vector2d::Zero();
  double residual_ = 0.0;
  long reanchors_ = 0;
  long decode_failures_ = 0;
  bool feedback_ = true;
  DeadReckoningCovariance cov_;
  double process_noise_ = 0.0;  // m^2/s per axis, once anchored
  bool anchored_ = false;       // a fix has been applied
};

}  // namespace gridnav
