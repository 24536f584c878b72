// See gridnav/estimator/estimator_params.hpp.
#include "gridnav/estimator/estimator_params.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "../format.hpp"

namespace gridnav {
using detail::fmt;

namespace {
// (0, upper] or [0, upper]: the bound keeps every square of the value finite, or the memory and
// time the parameter sets proportional to the data (docs/model.md, section 23).
void require_positive_at_most(double value, double upper, const char* name, const char* unit) {
  if (!(std::isfinite(value) && value > 0.0 && value <= upper))
    throw std::invalid_argument(std::string(name) + " must be in (0, " + fmt(upper) + "] (" + unit + "), got " +
                                fmt(value));
}
void require_non_negative_at_most(double value, double upper, const char* name, const char* unit) {
  if (!(std::isfinite(value) && value >= 0.0 && value <= upper))
    throw std::invalid_argument(std::string(name) + " must be in [0, " + fmt(upper) + "] (" + unit + "), got " +
                                fmt(value));
}
}  // namespace

ModuleSetParams EstimatorParams::module_set() const {
  ModuleSetParams p;
  p.modules = modules.empty()
                  ? std::vector<ModuleSpec>{ModuleSpec{integrator.alpha, integrator.beta, network.nx, network.ny}}
                  : modules;
  p.network = network;
  p.integrator = integrator;
  p.phase_tolerance = phase_tolerance;
  p.decode_range_m = decode_range_m;
  return p;
}

void EstimatorParams::validate() const {
  network.validate();
  integrator.validate();
  if (ekf) ekf_params.validate();
  require_positive_at_most(default_dvl_std, kMaxSpeedStd, "default_dvl_std", "m/s");
  require_positive_at_most(default_yaw_std, kPi, "default_yaw_std", "rad");
  require_positive_at_most(default_yaw_rate_std, kMaxYawRateStd, "default_yaw_rate_std", "rad/s");
  require_positive_at_most(max_speed_mps, kMaxSpeed, "max_speed_mps", "m/s");
  require_positive_at_most(max_gap_s, kMaxGapS, "max_gap_s", "s");
  require_positive_at_most(gap_speed_std, kMaxSpeedStd, "gap_speed_std", "m/s");
  require_positive_at_most(max_imu_gap_s, kMaxLatencyS, "max_imu_gap_s", "s");
  require_positive_at_most(max_latency_s, kMaxLatencyS, "max_latency_s", "s");
  require_non_negative_at_most(heading_bias_std, kPi, "heading_bias_std", "rad");
  require_non_negative_at_most(dvl_scale_std, 1.0, "dvl_scale_std", "relative");
  if (max_latency_s < max_imu_gap_s)
    throw std::invalid_argument("max_latency_s (" + fmt(max_latency_s) + " s) must be >= max_imu_gap_s (" +
                                fmt(max_imu_gap_s) +
                                " s): a DVL sample inside an accepted IMU gap must be allowed to wait for "
                                "the heading after it");
  require_non_negative_at_most(initial_position_std, kMaxFixPositionM, "initial_position_std", "m");
  if (!(std::isfinite(initial_z) && std::abs(initial_z) <= kMaxAbsZ))
    throw std::invalid_argument("initial_z must be in [-" + fmt(kMaxAbsZ) + ", " + fmt(kMaxAbsZ) + "] (m, up), got " +
                                fmt(initial_z));
  if (!(std::isfinite(heading_offset) && std::abs(heading_offset) <= 2.0 * kPi))
    throw std::invalid_argument("heading_offset must be in [-2 pi, 2 pi] (rad), got " + fmt(heading_offset));
  require_positive_at_most(fix_rejection_threshold, kMaxRejectionThreshold, "fix_rejection_threshold",
                           "standard deviations");
  if (fix_recovery_count < 0 || fix_recovery_count > kMaxRecoveryCount)
    throw std::invalid_argument("fix_recovery_count must be in [0, " + std::to_string(kMaxRecoveryCount) +
                                "] (0: never recover), got " + std::to_string(fix_recovery_count));
  require_non_negative_at_most(fix_delay_window_s, kMaxFixDelayWindowS, "fix_delay_window_s", "s");
  require_non_negative_at_most(grid_process_noise, kMaxProcessNoise, "grid_process_noise", "m^2/s");
  require_positive_at_most(default_depth_std, kMaxDepthStd, "default_depth_std", "m");
  if (modules.size() > static_cast<std::size_t>(kMaxModules))
    throw std::invalid_argument("modules: at most " + std::to_string(kMaxModules) + " grid modules, got " +
                                std::to_string(modules.size()));
  require_positive_at_most(depth_rejection_threshold, kMaxRejectionThreshold, "depth_rejection_threshold",
                           "standard deviations");
  if (depth_recovery_count < 0 || depth_recovery_count > kMaxRecoveryCount)
    throw std::invalid_argument("depth_recovery_count must be in [0, " + std::to_string(kMaxRecoveryCount) +
                                "] (0: never recover), got " + std::to_string(depth_recovery_count));
  if (!modules.empty()) {
    module_set().validate();
  } else {
    module_set().validate_decoding();
  }
  // Several modules: their cells are numbered one module after the other (module 0 first).
  int cells = 0;
  for (const ModuleSpec& m : module_set().modules) cells += m.nx * m.ny;
  if (record_cells.size() > static_cast<std::size_t>(cells))
    throw std::invalid_argument("record_cells: at most " + std::to_string(cells) + " cells (nx * ny per module), got " +
                                std::to_string(record_cells.size()));
  for (int cell : record_cells)
    if (cell < 0 || cell >= cells)
      throw std::invalid_argument("record_cells: cell " + std::to_string(cell) + " is outside [0, " +
                                  std::to_string(cells) + ") (nx * ny per module, modules one after the other)");
  require_positive_at_most(fusion_params.heading_offset_std, kPi, "heading_offset_std", "rad");
  require_non_negative_at_most(fusion_params.heading_offset_random_walk, 1.0, "heading_offset_random_walk",
                               "rad/sqrt(s)");
  require_non_negative_at_most(fusion_params.dvl_scale_random_walk, 1.0, "dvl_scale_random_walk", "1/sqrt(s)");
  if (!(std::isfinite(fusion_params.heading_offset_random_walk_max) &&
        fusion_params.heading_offset_random_walk_max >= fusion_params.heading_offset_random_walk &&
        fusion_params.heading_offset_random_walk_max <= 1.0))
    throw std::invalid_argument(
        "heading_offset_random_walk_max must be a finite number >= heading_offset_random_walk (" +
        fmt(fusion_params.heading_offset_random_walk) + " rad/sqrt(s)) and <= 1, got " +
        fmt(fusion_params.heading_offset_random_walk_max));
  if (!(std::isfinite(fusion_params.align_heading_std) && fusion_params.align_heading_std > 0.0 &&
        fusion_params.align_heading_std <= kPi))
    throw std::invalid_argument("align_heading_std must be a number in (0, pi] (rad), got " +
                                fmt(fusion_params.align_heading_std));
  if (!(initial_position.allFinite() && initial_position.cwiseAbs().maxCoeff() <= kMaxFixPositionM))
    throw std::invalid_argument("initial_position must be 2 numbers in [-" + fmt(kMaxFixPositionM) + ", " +
                                fmt(kMaxFixPositionM) + "] (m, ENU), got (" + fmt(initial_position.x()) + ", " +
                                fmt(initial_position.y()) + ")");
  // The longest interval the estimator integrates moves the vehicle at most max_speed_mps *
  // max_gap_s: the network must be able to take it in sub-steps of max_shift.
  double finest_alpha = 0.0;  // the finest module takes the most sub-steps
  for (const ModuleSpec& m : module_set().modules) finest_alpha = std::max(finest_alpha, m.alpha);
  const double longest_shift = finest_alpha * max_speed_mps * max_gap_s;
  if (longest_shift / integrator.max_shift > PathIntegrator::kMaxSubsteps)
    throw std::invalid_argument(
        "alpha * max_speed_mps * max_gap_s / max_shift = " + fmt(longest_shift / integrator.max_shift) +
        " network sub-steps for the longest "
        "interval, more than " +
        std::to_string(PathIntegrator::kMaxSubsteps) + ": lower max_gap_s or max_speed_mps, or raise max_shift");
}

}  // namespace gridnav
