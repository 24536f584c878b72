// See gridnav/estimator/grid_cell_estimate.hpp.
#include "gridnav/estimator/grid_cell_estimate.hpp"

#include <Eigen/LU>

namespace gridnav {

namespace {
ModuleSetParams one_module(const NetworkParams& network, const IntegratorParams& integrator) {
  ModuleSetParams p;
  p.modules = {ModuleSpec{integrator.alpha, integrator.beta, network.nx, network.ny}};
  p.network = network;
  p.integrator = integrator;
  return p;
}
}  // namespace

GridCellEstimate::GridCellEstimate(const NetworkParams& network, const IntegratorParams& integrator,
                                   const Eigen::Vector2d& initial_position, double initial_variance,
                                   double process_noise)
    : GridCellEstimate(one_module(network, integrator), initial_position, initial_variance, process_noise, false) {}

GridCellEstimate::GridCellEstimate(const ModuleSetParams& modules, const Eigen::Vector2d& initial_position,
                                   double initial_variance, double process_noise, bool feedback)
    : modules_(modules, initial_position),
      decoded_(initial_position),
      feedback_(feedback),
      process_noise_(process_noise) {
  if (initial_variance > 0.0) cov_.add_unknown_motion(initial_variance);
}

void GridCellEstimate::read_out(const Eigen::Vector2d& hint) {
  if (modules_.size() == 1) return;
  const PhaseDecode d = modules_.decode_near(hint);
  residual_ = d.max_residual;  // as decoded, before any feedback
  if (!d.confident) {
    // The phases no longer agree on any position: never output a guess. Carry on from the last
    // decoded position with the velocity (the hint), and with feedback make the modules agree on it.
    decoded_ = hint;
    ++decode_failures_;
    if (feedback_) {
      modules_.reanchor(decoded_);
      ++reanchors_;
    }
    return;
  }
  decoded_ = d.position;
  if (feedback_ && d.max_residual > 0.25 * modules_.params().phase_tolerance) {
    modules_.reanchor(decoded_);  // place-cell feedback: every module to the consensus
    ++reanchors_;
  }
}

void GridCellEstimate::move(const Eigen::Vector2d& dx) {
  modules_.shift(dx);
  if (modules_.size() > 1) read_out(decoded_ + dx);
}

void GridCellEstimate::apply(const VelocityInterval& interval, double heading_var) {
  apply(interval.v_world, interval, heading_var);
}

void GridCellEstimate::apply(const Eigen::Vector2d& velocity_world, const VelocityInterval& interval,
                             double heading_var) {
  modules_.update(velocity_world.x(), velocity_world.y(), interval.dt);
  read_out(decoded_ + interval.dt * velocity_world);
  cov_.add(interval, heading_var);
  if (anchored_ && process_noise_ > 0.0) cov_.add_unknown_motion(process_noise_ * interval.dt);
}

FixGate::Result GridCellEstimate::apply_fix(const Eigen::Vector2d& z, const Eigen::Matrix2d& R,
                                            const Eigen::Vector2d& ahead, FixGate& gate, double heading_bias_std,
                                            double dvl_scale_std, double open_gap_variance) {
  const Eigen::Matrix2d P =
      covariance(heading_bias_std, dvl_scale_std) + Eigen::Matrix2d::Identity() * open_gap_variance;
  const Eigen::Vector2d y = z - (position() + ahead);
  const Eigen::Matrix2d S = P + R;
  const FixGate::Result result = gate.decide(y, S, R, position() + ahead);
  if (result.decision == FixDecision::kAccepted) {
    const Eigen::Matrix2d K = P * S.inverse();
    const Eigen::Matrix2d I_K = Eigen::Matrix2d::Identity() - K;
    Eigen::Matrix2d P_after = (I_K * P).eval() * I_K.transpose() + (K * R).eval() * K.transpose();
    move(K * y);
    cov_.reset(0.5 * (P_after + P_after.transpose()));
    anchored_ = true;
  } else if (result.decision == FixDecision::kRecovered) {
    move(result.correction);  // re-align: the fitted position of the run's rigid motion (eq. 108)
    cov_.reset(result.position_cov);
    anchored_ = true;
  }
  return result;
}

}  // namespace gridnav
