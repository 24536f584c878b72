// See gridnav/estimator/heading_buffer.hpp.
#include "gridnav/estimator/heading_buffer.hpp"

#include <algorithm>

#include "gridnav/ekf.hpp"

namespace gridnav {

HeadingBuffer::AddResult HeadingBuffer::add(const ImuSample& sample, double processed_until) {
  ImuSample s = sample;
  s.yaw = Ekf::wrap_angle(sample.yaw);
  if (s.t <= newest_t_) {
    // Still usable while nothing processed depended on its interval: insert it where the
    // offline reader's sort would have placed it.
    const double floor = std::max(has_lower_ ? lower_.t : -std::numeric_limits<double>::infinity(), processed_until);
    const bool repeated = std::any_of(pending_.begin(), pending_.end(), [&](const ImuSample& p) { return p.t == s.t; });
    if (s.t > floor && !repeated) {
      auto it = pending_.end();
      while (it != pending_.begin() && std::prev(it)->t > s.t) --it;
      pending_.insert(it, s);
      return AddResult::kReordered;
    }
    return AddResult::kOutOfOrder;
  }
  newest_t_ = s.t;
  pending_.push_back(s);
  return AddResult::kAppended;
}

HeadingBuffer::Heading HeadingBuffer::at(double t) const {
  Heading h{Heading::Status::kOk};
  if (!has_lower_) {
    h.status = Heading::Status::kNoSampleBefore;
    return h;
  }
  h.lower_yaw_var = lower_.yaw_var;
  if (lower_.t > t) {  // never extrapolate backwards (a DVL sample older than what was consumed)
    h.status = Heading::Status::kTooLate;
    return h;
  }
  if (lower_.t == t) {
    h.yaw = lower_.yaw;
    h.roll = lower_.roll;
    h.pitch = lower_.pitch;
    return h;
  }
  if (pending_.empty()) {
    h.status = Heading::Status::kNoSampleAfter;
    return h;
  }
  const ImuSample& upper = pending_.front();
  if (upper.t - lower_.t > max_gap_s_) {
    h.status = Heading::Status::kGapTooLong;
    return h;
  }
  // On the circle: the short way from the lower to the upper heading.
  const double frac = (t - lower_.t) / (upper.t - lower_.t);
  h.yaw = Ekf::wrap_angle(lower_.yaw + frac * Ekf::wrap_angle(upper.yaw - lower_.yaw));
  h.roll = lower_.roll + frac * (upper.roll - lower_.roll);  // NaN if either lacks it
  h.pitch = lower_.pitch + frac * (upper.pitch - lower_.pitch);
  return h;
}

}  // namespace gridnav
