#include "gridnav/path_integrator.hpp"

#include "format.hpp"

#include <cmath>

#include <Eigen/LU>
#include <sstream>
#include <stdexcept>
#include <string>

namespace gridnav {
using detail::fmt;

void IntegratorParams::validate() const {
  if (!(std::isfinite(alpha) && alpha >= kMinAlpha && alpha <= kMaxAlpha))
    throw std::invalid_argument("alpha must be in [" + fmt(kMinAlpha) + ", " + fmt(kMaxAlpha) +
                                "] (sheet units per metre: a grid spacing of 1 mm to 1000 km), got " + fmt(alpha));
  if (!std::isfinite(beta)) throw std::invalid_argument("beta must be finite (rad), got " + fmt(beta));
  if (!(std::isfinite(gamma) && gamma >= 0.0 && gamma <= 1.0 / kMinAlpha))
    throw std::invalid_argument("gamma must be in [0, " + fmt(1.0 / kMinAlpha) +
                                "] (metres per sheet unit; 0 selects 1/alpha), got " + fmt(gamma));
  if (settle_steps < 0 || settle_steps > kMaxSettleSteps)
    throw std::invalid_argument("settle_steps must be in [0, " + std::to_string(kMaxSettleSteps) + "], got " +
                                std::to_string(settle_steps));
  // Below 1e-15 sheet units per step (the resolution of a position on a unit sheet) no bump
  // ever counts as settled.
  if (!(std::isfinite(settle_tolerance) &&
        (settle_tolerance == 0.0 || (settle_tolerance >= 1e-15 && settle_tolerance <= 1.0))))
    throw std::invalid_argument(
        "settle_tolerance must be 0 (settle for exactly settle_steps) or in [1e-15, 1] sheet units per step, got " +
        fmt(settle_tolerance));
  if (max_settle_steps < settle_steps || max_settle_steps > kMaxSettleSteps)
    throw std::invalid_argument("max_settle_steps must be in [settle_steps, " + std::to_string(kMaxSettleSteps) +
                                "] = [" + std::to_string(settle_steps) + ", " + std::to_string(kMaxSettleSteps) +
                                "], got " + std::to_string(max_settle_steps));
  if (!(std::isfinite(max_shift) && max_shift > 0.0 && max_shift <= 0.25))
    throw std::invalid_argument("max_shift must be in (0, 0.25] sheet units, got " + fmt(max_shift));
}

PathIntegrator::PathIntegrator(std::shared_ptr<GridCellNetwork> network, const IntegratorParams& params)
    : network_((params.validate(), std::move(network))),
      params_(params),
      decoder_(network_ ? network_->sheet() : throw std::invalid_argument("network must not be null"),
               xmajor_stride(network_.get())) {
  const double c = std::cos(params_.beta), s = std::sin(params_.beta);
  Eigen::Matrix2d R_beta;
  R_beta << c, -s, s, c;
  R_sheet_world_ = params_.alpha * R_beta;
  R_world_sheet_ = params_.effective_gamma() * R_beta.transpose();
  const long start = network_->steps();
  network_->set_noise_enabled(false);  // the bump forms and settles without the neural noise
  for (int k = 0; k < params_.settle_steps; ++k) network_->step(Eigen::Vector2d::Zero());
  if (params_.settle_tolerance > 0.0) {
    // The bump converges geometrically; stop once it has stopped creeping.
    Eigen::Vector2d p = bump_phase();
    int quiet = 0;
    while (quiet < kQuietSteps) {
      if (network_->steps() - start >= params_.max_settle_steps)
        throw std::runtime_error(
            "the network did not settle within max_settle_steps = " + std::to_string(params_.max_settle_steps) +
            " zero-velocity steps (the bump still "
            "moves by more than settle_tolerance = " +
            fmt(params_.settle_tolerance) + " sheet units per step): raise max_settle_steps or settle_tolerance");
      network_->step(Eigen::Vector2d::Zero());
      const Eigen::Vector2d q = bump_phase();
      quiet = BumpDecoder::displacement(p, q).norm() < params_.settle_tolerance ? quiet + 1 : 0;
      p = q;
    }
  }
  settled_steps_ = network_->steps() - start;
  network_->set_noise_enabled(true);
  const int bumps = decoder_.bump_count(network_->activity());
  if (bumps != 1)
    throw std::runtime_error("the network did not settle into a single bump after " +
                             std::to_string(network_->steps()) + " steps (found " + std::to_string(bumps) +
                             " groups above half the peak): increase settle_steps or change sigma/seed");
  phase_ = bump_phase();
}

int PathIntegrator::xmajor_stride(const GridCellNetwork* network) {
  // May run before the null check of the decoder's first argument (unspecified order).
  int stride = 0;
  return network && network->activity_xmajor(&stride) ? stride : 0;
}

Eigen::Vector2d PathIntegrator::bump_phase() const {
  // Straight from the network's own layout: no transpose per step.
  int stride = 0;
  if (const double* ax = network_->activity_xmajor(&stride)) return decoder_.phase_xmajor(ax);
  return decoder_.phase(network_->activity());
}

int PathIntegrator::substeps_for(const Eigen::Vector2d& u) const {
  const double norm = u.norm();
  const double needed = std::ceil(norm / params_.max_shift);
  if (!(needed <= kMaxSubsteps))
    throw std::invalid_argument("velocity * dt too large: it moves the bump by " + fmt(norm) + " sheet units (" +
                                fmt(norm / params_.alpha) + " m), more than " + std::to_string(kMaxSubsteps) +
                                " sub-steps of max_shift = " + fmt(params_.max_shift) +
                                "; check the velocity (m/s) and dt (s)");
  return norm > params_.max_shift ? static_cast<int>(needed) : 1;
}

const Eigen::Vector2d& PathIntegrator::update(double vx, double vy, double dt) {
  if (!std::isfinite(vx) || !std::isfinite(vy))
    throw std::invalid_argument("velocity must be finite, got (" + fmt(vx) + ", " + fmt(vy) + ")");
  if (!(std::isfinite(dt) && dt >= 0.0)) throw std::invalid_argument("dt must be finite and >= 0 s, got " + fmt(dt));
  if (dt == 0.0) return position_;
  const Eigen::Vector2d u = R_sheet_world_ * Eigen::Vector2d(vx, vy) * dt;
  const int substeps = substeps_for(u);
  const Eigen::Vector2d u_step = u / substeps;
  Eigen::Vector2d moved = Eigen::Vector2d::Zero();
  for (int k = 0; k < substeps; ++k) {
    network_->step(u_step);
    const Eigen::Vector2d p = bump_phase();
    moved += BumpDecoder::displacement(phase_, p);
    phase_ = p;
  }
  position_ += R_world_sheet_ * moved;
  return position_;
}

const Eigen::Vector2d& PathIntegrator::update_body(double u, double v, double heading, double dt) {
  if (!std::isfinite(heading)) throw std::invalid_argument("heading must be finite (rad), got " + fmt(heading));
  if (!std::isfinite(u) || !std::isfinite(v))
    throw std::invalid_argument("body velocity must be finite, got (" + fmt(u) + ", " + fmt(v) + ")");
  const double c = std::cos(heading), s = std::sin(heading);
  return update(c * u - s * v, s * u + c * v, dt);
}

Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> PathIntegrator::run(
    const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>& velocities,
    const Eigen::Ref<const Eigen::VectorXd>& dt) {
  const Eigen::Index n = velocities.rows();
  if (dt.size() != n)
    throw std::invalid_argument("dt must have one entry per velocity row (" + std::to_string(n) + "), got " +
                                std::to_string(dt.size()));
  // Validate everything first so a bad row leaves the state untouched.
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!velocities.row(k).allFinite())
      throw std::invalid_argument("velocities must be finite; row " + std::to_string(k) + " is not");
    if (!(std::isfinite(dt[k]) && dt[k] >= 0.0))
      throw std::invalid_argument("dt must be finite and >= 0; entry " + std::to_string(k) + " is " + fmt(dt[k]));
    try {
      substeps_for(R_sheet_world_ * velocities.row(k).transpose() * dt[k]);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("row " + std::to_string(k) + ": " + e.what());
    }
  }
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> positions(n, 2);
  for (Eigen::Index k = 0; k < n; ++k) {
    positions.row(k) = update(velocities(k, 0), velocities(k, 1), dt[k]).transpose();
  }
  return positions;
}

const Eigen::Vector2d& PathIntegrator::shift(const Eigen::Vector2d& dx) {
  if (!dx.allFinite())
    throw std::invalid_argument("shift: dx must be finite (m), got (" + fmt(dx.x()) + ", " + fmt(dx.y()) + ")");
  // The sheet displacement the readout maps to dx (gamma R_beta^-1 u = dx), reduced to the lattice.
  const Eigen::Vector2d u = SheetGeometry::nearest_image(R_world_sheet_.inverse() * dx);
  const int substeps = u.norm() > params_.max_shift ? static_cast<int>(std::ceil(u.norm() / params_.max_shift)) : 1;
  if (u.norm() > 0.0) {
    const Eigen::Vector2d u_step = u / substeps;
    for (int k = 0; k < substeps; ++k) network_->step(u_step);
  }
  phase_ = bump_phase();
  position_ += dx;
  return position_;
}

void PathIntegrator::restore(const State& state) {
  network_->restore_state(state.network);
  position_ = state.position;
  phase_ = state.phase;
}

std::unique_ptr<PathIntegrator> PathIntegrator::deep_copy() const {
  auto copy = std::make_unique<PathIntegrator>(*this);
  copy->network_ = std::make_shared<GridCellNetwork>(*network_);
  return copy;
}

void PathIntegrator::reset(const Eigen::Vector2d& position) {
  if (!position.allFinite()) throw std::invalid_argument("position must be finite");
  position_ = position;
  phase_ = bump_phase();
}

}  // namespace gridnav
