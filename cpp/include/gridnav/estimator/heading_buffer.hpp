// Heading samples waiting to be used: ordering, late samples, interpolation at a DVL stamp.
//
// Heading samples arrive in stamp order, usually.  The buffer keeps the samples newer than the
// last DVL stamp the estimator processed, plus the newest one at or before it (the lower
// bracket of the next interpolation).  A late sample (stamped at or before the newest one) is
// put back in stamp order while nothing processed depended on its interval, and refused
// otherwise.  The heading at a stamp t is interpolated on the circle between the samples that
// bracket t, never across a gap longer than max_imu_gap_s; roll and pitch, where the samples
// report them, linearly (they stay small on an underwater vehicle, far from the +-pi wrap).
// See docs/model.md, eq. 41.
#pragma once

#include <deque>
#include <limits>

#include "gridnav/estimator/samples.hpp"

namespace gridnav {

class HeadingBuffer {
 public:
  enum class AddResult {
    kAppended,    ///< newer than every sample so far
    kReordered,   ///< late, but still usable: inserted in stamp order
    kOutOfOrder,  ///< late and no longer usable (or a repeated stamp): not stored
  };
  /// Interpolated heading at a stamp.
  struct Heading {
    enum class Status {
      kOk,
      kNoSampleBefore,  ///< no attitude sample yet
      kNoSampleAfter,   ///< none at or after t yet
      kGapTooLong,      ///< the samples around t are further apart than max_imu_gap_s
      kTooLate,         ///< t lies before the lower bracket: its samples were consumed already
    } status;
    double yaw = 0.0;                     ///< rad in (-pi, pi] when status == kOk
    double lower_yaw_var = kNotReported;  ///< reported variance of the lower bracket (rad^2), NaN if none
    /// rad, interpolated linearly where both brackets report them (or the exact sample's), else NaN
    double roll = kNotReported, pitch = kNotReported;
  };

  /// max_imu_gap_s > 0 (not checked here: EstimatorParams::validate does).
  explicit HeadingBuffer(double max_imu_gap_s) : max_gap_s_(max_imu_gap_s) {}

  /// Stores a sample with finite t and yaw (the caller rejects the others); yaw is wrapped.
  /// processed_until: the last DVL stamp already processed (-inf if none); a late sample at
  /// or before it, or at or before the lower bracket, can no longer be used.
  AddResult add(const ImuSample& sample, double processed_until);

  /// Moves every sample stamped <= t out of the buffer, oldest first; each becomes the lower
  /// bracket in turn and is passed to on_consumed (the EKF feed takes them).
  template <class OnConsumed>
  void consume_until(double t, OnConsumed&& on_consumed) {
    while (!pending_.empty() && pending_.front().t <= t) {
      lower_ = pending_.front();
      has_lower_ = true;
      pending_.pop_front();
      on_consumed(lower_);
    }
  }

  /// Stamp of the oldest waiting sample, +inf if none.
  double next_stamp() const { return pending_.empty() ? std::numeric_limits<double>::infinity() : pending_.front().t; }
  /// Moves the oldest waiting sample out (it becomes the lower bracket) and returns it; there
  /// must be one.
  const ImuSample& consume_next() {
    lower_ = pending_.front();
    has_lower_ = true;
    pending_.pop_front();
    return lower_;
  }

  /// Heading at t, after consume_until(t): between the lower bracket and the oldest pending sample
  /// (see docs/model.md, eq. 41).
  Heading at(double t) const;

  /// Stamp of the newest sample added (appended), -inf before the first.
  double newest_stamp() const { return newest_t_; }
  /// The lower bracket (the newest consumed sample), or nullptr before the first.
  const ImuSample* lower() const { return has_lower_ ? &lower_ : nullptr; }
  std::size_t pending_count() const { return pending_.size(); }

 private:
  double max_gap_s_;
  std::deque<ImuSample> pending_;  // stamp order
  ImuSample lower_;
  bool has_lower_ = false;
  double newest_t_ = -std::numeric_limits<double>::infinity();
};

}  // namespace gridnav
