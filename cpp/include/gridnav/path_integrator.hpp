// Path integration: world-frame velocity drives the bump; the bump's displacement, scaled,
// integrates into an x-y position in metres.  See docs/model.md, eqs. 34-40.
#pragma once

#include <memory>

#include <Eigen/Core>

#include "gridnav/decoder.hpp"
#include "gridnav/network.hpp"

namespace gridnav {

struct IntegratorParams {
  // Bounds of validate(): a grid spacing 1/alpha of 1 mm to 1000 km; settling (network steps
  // when the estimator is built) of at most kMaxSettleSteps.
  static constexpr double kMinAlpha = 1.0e-6, kMaxAlpha = 1.0e3;
  static constexpr int kMaxSettleSteps = 1000000;
  double alpha = 1.0;      // gain, sheet units per metre (grid spacing 1/alpha m); in [kMinAlpha, kMaxAlpha]
  double beta = 0.0;       // bias angle of the velocity input, rad
  double gamma = 0.0;      // output scale, metres per sheet unit; 0 means 1/alpha
  int settle_steps = 300;  // zero-velocity iterations before integrating (at least); >= 0
  // After settle_steps, settling goes on until kQuietSteps successive zero-velocity iterations
  // each move the bump by less than settle_tolerance sheet units, so that zero input gives zero
  // motion (the residual of a geometric convergence: below 1e-9 sheet units in total).  0 stops
  // after exactly settle_steps (the bump then still creeps by up to ~2e-3 sheet units).  See docs/model.md,
  // eqs. 38-39.
  double settle_tolerance = 1e-12;
  int max_settle_steps = 50000;  // give up (std::runtime_error) after this many; >= settle_steps
  double max_shift = 0.1;        // largest bump shift per network iteration, sheet units, (0, 0.25]
  void validate() const;         // throws std::invalid_argument naming the parameter
  double effective_gamma() const { return gamma > 0.0 ? gamma : 1.0 / alpha; }
};

class PathIntegrator {
 public:
  static constexpr int kMaxSubsteps = 10000;
  static constexpr int kQuietSteps = 10;  // successive steps below settle_tolerance that end settling

  // Settles the network (at least settle_steps zero-velocity steps, then until converged to
  // settle_tolerance) and checks that a single bump has formed; throws std::runtime_error if not.
  // See docs/model.md, eqs. 38-39.
  PathIntegrator(std::shared_ptr<GridCellNetwork> network, const IntegratorParams& params);

  // World-frame (ENU) velocity (vx, vy) in m/s held over dt seconds (dt >= 0; dt = 0 is a no-op).
  // The network input u = alpha R_beta v dt is split into equal sub-steps of |u| <= max_shift;
  // an input needing more than kMaxSubsteps sub-steps is rejected (std::invalid_argument) as
  // implausible rather than stalling the caller.  Not thread-safe: one integrator per thread.
  // See docs/model.md, eqs. 34-36.
  const Eigen::Vector2d& update(double vx, double vy, double dt);
  // Body-frame (FLU) velocity (u forward, v left) with heading (rad, ENU, CCW from x); docs/model.md, eq. 37.
  const Eigen::Vector2d& update_body(double u, double v, double heading, double dt);
  // Rows of velocities (n x 2, m/s, world) with per-row dt; returns the position after each row.
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> run(
      const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>& velocities,
      const Eigen::Ref<const Eigen::VectorXd>& dt);

  // Sets the position estimate (m) and re-anchors to the bump's current phase.
  void reset(const Eigen::Vector2d& position);

  // Moves the estimate by dx (m, world ENU) at once, for a correction from an absolute fix:
  // the bump by u = (gamma R_beta^-1)^-1 dx (alpha R_beta dx when gamma = 1/alpha) reduced to its
  // shortest lattice representative (a whole
  // lattice period is the same bump), in sub-steps of at most max_shift with no other input,
  // and the position by dx exactly, so the position stays consistent with the bump modulo the
  // lattice (see docs/model.md, eq. 40).  Throws std::invalid_argument for a non-finite dx.
  const Eigen::Vector2d& shift(const Eigen::Vector2d& dx);

  // Evolving state (the network's and the position), for checkpoints; restore() needs a state
  // saved from this integrator (or a deep copy of it).
  struct State {
    GridCellNetwork::State network;
    Eigen::Vector2d position, phase;
  };
  State save() const { return State{network_->save_state(), position_, phase_}; }
  void restore(const State& state);
  // An independent copy: the network is copied too (the copy constructor shares it).
  std::unique_ptr<PathIntegrator> deep_copy() const;

  const Eigen::Vector2d& position() const { return position_; }
  const Eigen::Vector2d& phase() const { return phase_; }
  long network_steps() const { return network_->steps(); }
  // Zero-velocity iterations the constructor ran (settle_steps, plus those until converged).
  long settled_steps() const { return settled_steps_; }
  const IntegratorParams& params() const { return params_; }
  const std::shared_ptr<GridCellNetwork>& network() const { return network_; }
  const BumpDecoder& decoder() const { return decoder_; }

 private:
  int substeps_for(const Eigen::Vector2d& u) const;  // throws for implausible inputs
  static int xmajor_stride(const GridCellNetwork* network);
  Eigen::Vector2d bump_phase() const;  // decoded from the network's current state

  std::shared_ptr<GridCellNetwork> network_;
  IntegratorParams params_;
  BumpDecoder decoder_;
  Eigen::Matrix2d R_sheet_world_;  // alpha R_beta
  Eigen::Matrix2d R_world_sheet_;  // gamma R_beta^-1
  Eigen::Vector2d position_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d phase_ = Eigen::Vector2d::Zero();
  long settled_steps_ = 0;
};

}  // namespace gridnav
