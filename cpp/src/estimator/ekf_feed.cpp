// See gridnav/estimator/ekf_feed.hpp.
#include "gridnav/estimator/ekf_feed.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gridnav {

namespace {
// A reported variance, or the default where it is missing or not positive.
double variance_or(double reported, double fallback) {
  return std::isfinite(reported) && reported > 0.0 ? reported : fallback;
}
}  // namespace

EkfFeed::EkfFeed(const EkfParams& params, double default_yaw_std, double default_yaw_rate_std, bool use_yaw_rate,
                 double max_gap_s, double gap_speed_std)
    : ekf_(params),
      default_yaw_var_(default_yaw_std * default_yaw_std),
      default_yaw_rate_var_(default_yaw_rate_std * default_yaw_rate_std),
      use_yaw_rate_(use_yaw_rate),
      max_gap_s_(max_gap_s),
      gap_speed_std_(gap_speed_std) {}

void EkfFeed::start(double t, const Eigen::Vector2d& position, double yaw) {
  Vector6d x0;
  x0 << position.x(), position.y(), yaw, 0.0, 0.0, 0.0;
  ekf_.reset(t, x0);
}

bool EkfFeed::freeze_if_gap(double t) {
  if (frozen_ || !last_valid_t_ || t <= *last_valid_t_ + max_gap_s_) return true;
  hold_end_ = *last_valid_t_ + max_gap_s_;
  frozen_ = true;
  bool ok = true;
  try {
    if (hold_end_ > ekf_.time()) ekf_.predict(hold_end_);
  } catch (const std::runtime_error&) {
    ok = false;
  }
  ekf_.zero_velocity(gap_speed_std_ * gap_speed_std_);
  hold_end_ = std::max(hold_end_, ekf_.time());
  return ok;
}

double EkfFeed::gap_variance(double t) const {
  const double tau = std::max(0.0, t - hold_end_);
  return (gap_speed_std_ * tau) * (gap_speed_std_ * tau);
}

bool EkfFeed::add_heading(const ImuSample& s) {
  if (!ekf_.initialized()) return true;
  if (!freeze_if_gap(s.t)) return false;
  if (frozen_ || s.t < ekf_.time()) return true;
  try {
    ekf_.update_yaw(s.t, s.yaw, variance_or(s.yaw_var, default_yaw_var_));
    if (use_yaw_rate_ && std::isfinite(s.yaw_rate))
      ekf_.update_yaw_rate(s.t, s.yaw_rate, variance_or(s.yaw_rate_var, default_yaw_rate_var_));
  } catch (const std::invalid_argument&) {
    return false;
  } catch (const std::runtime_error&) {
    return false;
  } catch (const std::logic_error&) {
    return false;
  }
  return true;
}

bool EkfFeed::add_velocity(double t, const Eigen::Vector2d& v_body, const Eigen::Matrix2d& cov, double heading,
                           double heading_var) {
  bool ok = freeze_if_gap(t);
  try {
    if (frozen_) {
      ekf_.restart_motion(t, heading, heading_var, Eigen::Matrix2d::Identity() * gap_variance(t),
                          gap_speed_std_ * gap_speed_std_);
      frozen_ = false;
    }
    ekf_.update_body_velocity(t, v_body, cov);
  } catch (const std::invalid_argument&) {
    ok = false;
  } catch (const std::runtime_error&) {
    ok = false;
  } catch (const std::logic_error&) {
    ok = false;
  }
  last_valid_t_ = t;
  return ok;
}

FixGate::Result EkfFeed::add_fix(double t, const Eigen::Vector2d& z, const Eigen::Matrix2d& R, FixGate& gate) {
  if (!ekf_.initialized()) return FixGate::Result{FixDecision::kNotSeen, 0.0};
  freeze_if_gap(t);
  try {
    // While frozen the velocities are 0 with variance gap_speed_std^2: predicting holds the
    // position and grows its covariance by the gap's unknown motion (gap_speed_std dt)^2 itself.
    if (t > ekf_.time()) ekf_.predict(t);
  } catch (const std::runtime_error&) {
    return FixGate::Result{FixDecision::kNotSeen, 0.0};
  }
  if (frozen_) {
    ekf_.zero_velocity(gap_speed_std_ * gap_speed_std_);  // still holding; its growth restarts here
    hold_end_ = t;
  }
  const Eigen::Vector2d y = z - ekf_.state().head<2>();
  const Eigen::Vector2d x_pred = ekf_.state().head<2>();
  const FixGate::Result result = gate.decide(y, ekf_.covariance().topLeftCorner<2, 2>() + R, R, x_pred);
  try {
    if (result.decision == FixDecision::kAccepted) {
      ekf_.update_position(t, z, R);
      if (frozen_) ekf_.zero_velocity(gap_speed_std_ * gap_speed_std_);
    } else if (result.decision == FixDecision::kRecovered) {
      ekf_.reset_position(x_pred + result.correction, result.position_cov);  // re-aligned (eq. 108)
    }
  } catch (const std::invalid_argument&) {
    return FixGate::Result{FixDecision::kNotSeen, result.mahalanobis};
  } catch (const std::runtime_error&) {
    return FixGate::Result{FixDecision::kNotSeen, result.mahalanobis};
  }
  return result;
}

Matrix6d EkfFeed::covariance_at(double t) const {
  Matrix6d P = ekf_.covariance();
  if (frozen_) {
    const double var = gap_variance(t);
    P(kEkfX, kEkfX) += var;
    P(kEkfY, kEkfY) += var;
  }
  return P;
}

}  // namespace gridnav
