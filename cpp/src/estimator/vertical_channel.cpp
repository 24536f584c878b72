// See gridnav/estimator/vertical_channel.hpp.
#include "gridnav/estimator/vertical_channel.hpp"

#include <algorithm>
#include <cmath>

namespace gridnav {

void VerticalChannel::predict(double t) {
  if (!std::isfinite(t_)) {  // the first call only sets the time
    t_ = t;
    return;
  }
  if (!(t > t_)) return;
  // The held velocity serves up to max_gap_s after its sample; beyond, the motion is unknown.
  const double hold_end = w_since_ ? *w_since_ + max_gap_s_ : t_;
  const double held = std::clamp(std::min(t, hold_end) - t_, 0.0, t - t_);
  if (held > 0.0) {
    z_ += w_ * held;
    var_ += (2.0 * held_ + 1.0) * w_var_ * held * held;
    ++held_;
  }
  const double unknown = (t - t_) - held;
  if (unknown > 0.0 && (w_since_ || has_depth_)) var_ += (gap_speed_std_ * unknown) * (gap_speed_std_ * unknown);
  t_ = t;
}

void VerticalChannel::set_velocity(double t, double w, double var) {
  if (!std::isfinite(w) || !std::isfinite(var)) {
    predict(t);
    return;
  }
  // The trapezoid between the held velocity and this one over the last interval.
  if (w_since_ && std::isfinite(t_) && t > t_ && t - *w_since_ <= max_gap_s_) {
    const double dt = t - t_;
    z_ += 0.5 * (w_ + w) * dt;
    var_ += 0.25 * ((2.0 * held_ + 1.0) * w_var_ + std::max(var, 0.0)) * dt * dt;
    t_ = t;
  } else {
    predict(t);
  }
  w_ = w;
  w_var_ = std::max(var, 0.0);
  w_since_ = t;
  held_ = 0;
}

DepthDecision VerticalChannel::add_depth(double t, double depth, double var) {
  predict(t);
  const double z_meas = -depth;
  if (!has_depth_) {  // the first depth sample sets z outright
    z_ = z_meas;
    var_ = var;
    has_depth_ = true;
    return DepthDecision::kAccepted;
  }
  // The gate (eq. 84a): the squared innovation against its variance.
  const double y = z_meas - z_;
  const double s = var_ + var;
  const double t2 = threshold_ * threshold_;
  const bool inside = s > 0.0 && std::isfinite(s) && y * y < t2 * s;
  if (inside) {
    rejected_.clear();
    const double k = var_ / s;
    z_ += k * y;
    var_ = (1.0 - k) * var_;
    return DepthDecision::kAccepted;
  }
  if (recovery_count_ <= 0) return DepthDecision::kRejected;
  rejected_.push_back({y, var});
  if (static_cast<int>(rejected_.size()) > recovery_count_) rejected_.erase(rejected_.begin());
  if (static_cast<int>(rejected_.size()) < recovery_count_) return DepthDecision::kRejected;
  // Recovery (eq. 84b): the last recovery_count innovations agree with their mean.
  double mean = 0.0;
  for (const Rejected& r : rejected_) mean += r.y;
  mean /= static_cast<double>(rejected_.size());
  for (const Rejected& r : rejected_) {
    const double e = r.y - mean;
    if (!(e * e < t2 * r.var)) return DepthDecision::kRejected;
  }
  rejected_.clear();
  z_ = z_meas;
  var_ = var;
  return DepthDecision::kRecovered;
}

}  // namespace gridnav
