// Velocity between successive DVL samples: trapezoidal rule, the hold, and gaps.
//
// Between processed DVL samples k-1 and k (stamps t0 < t1, headings psi0, psi1) the world
// velocity is integrated with the trapezoidal rule
//     v_world = 1/2 (R(psi0) v0 + R(psi1) v1),   displacement = v_world (t1 - t0),
// where v0 is the last valid body velocity and v1 the current one (see docs/model.md, eqs. 47-49).
//
// The hold: the last valid velocity is used for at most max_gap_s after its sample, in place of
// invalid pings and of missing samples alike (as the EKF's constant-velocity prediction does).
// A gap: from the end of the hold to the next valid sample the motion is unknown.  Nothing is
// integrated over it (the estimate holds its position, it is not extrapolated), and the
// estimator grows every published covariance by the unknown motion (gap_speed_std x its
// duration).  Integration restarts at the next valid sample.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "gridnav/estimator/counters.hpp"

namespace gridnav {

/// One integrated interval, with what the covariance model needs to know about it (see docs/model.md,
/// eqs. 47-48).
struct VelocityInterval {
  enum class Kind {
    kBetweenSamples,  ///< v1 is a new valid sample: the trapezoid between v0 and v1
    kHeld,            ///< an invalid ping: v1 = v0, the held velocity, over both headings
    kHeldUntilGap,    ///< the last part of a hold before a gap: v0 at the heading psi0
  };
  Kind kind = Kind::kBetweenSamples;
  double dt = 0.0;                                    ///< s, > 0
  Eigen::Vector2d v_world = Eigen::Vector2d::Zero();  ///< m/s ENU, mean over the interval
  double cos0 = 1.0, sin0 = 0.0;                      ///< heading psi0 at the start
  double cos1 = 1.0, sin1 = 0.0;                      ///< heading psi1 at the end (psi0 for kHeldUntilGap)
  Eigen::Vector2d v0_body = Eigen::Vector2d::Zero();  ///< m/s FLU at the start (the held sample)
  Eigen::Vector2d v1_body = Eigen::Vector2d::Zero();  ///< m/s FLU at the end
  Eigen::Matrix2d cov0 = Eigen::Matrix2d::Zero();     ///< (m/s)^2 body, of v0_body's sample
  Eigen::Matrix2d cov1 = Eigen::Matrix2d::Zero();     ///< (m/s)^2 body, of v1_body's sample
};

/// A horizontal body velocity with its 2 x 2 covariance.
struct BodyVelocity {
  Eigen::Vector2d v = Eigen::Vector2d::Zero();    ///< m/s FLU
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();  ///< (m/s)^2
};

class VelocityIntegrator {
 public:
  /// What one processed DVL sample did.
  struct Step {
    std::optional<VelocityInterval> interval;  ///< set when something was integrated
    std::optional<double> gap_started;         ///< the hold ran out at this time (s): a gap began
    std::optional<DvlGap> gap_ended;           ///< this valid sample ended a gap (last valid t, this t)
  };

  explicit VelocityIntegrator(double max_gap_s) : max_gap_s_(max_gap_s) {}

  /// The next processed DVL sample: stamp t (s, later than the previous one), heading (rad),
  /// and its velocity, or nullopt for an invalid sample.  See docs/model.md, eqs. 47-49.
  Step advance(double t, double heading, const std::optional<BodyVelocity>& velocity);

  /// Stamp of the last processed sample, nullopt before the first.
  std::optional<double> last_stamp() const { return has_last_ ? std::optional<double>(last_t_) : std::nullopt; }
  /// Stamp of the last valid sample, nullopt before the first.
  std::optional<double> last_valid_stamp() const { return last_valid_t_; }
  /// Inside a gap: the time (s) the hold ran out; nullopt outside a gap.
  std::optional<double> gap_since() const { return gap_since_; }
  /// The velocity that is held now, nullopt if none (before the first valid sample, in a gap).
  const std::optional<BodyVelocity>& held() const { return hold_; }
  double max_gap_s() const { return max_gap_s_; }

 private:
  double max_gap_s_;
  bool has_last_ = false;
  double last_t_ = 0.0, last_heading_ = 0.0;
  std::optional<double> last_valid_t_;
  std::optional<BodyVelocity> hold_;
  std::optional<double> gap_since_;
};

}  // namespace gridnav
