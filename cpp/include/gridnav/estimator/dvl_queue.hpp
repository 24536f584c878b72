// DVL samples waiting for their heading: stamp order, late samples, the latency bound.
//
// A DVL sample stamped t can be processed once a heading stamped at or after t has arrived.
// Until then it waits here, in stamp order.  A late sample is put back in order while no newer
// one was processed.  Bounded latency: a sample still waiting when a sample max_latency_s newer
// arrives, and whose heading has not come, is dropped (the IMU stalled or lags too much), never
// integrated with an extrapolated heading.  See docs/model.md, eq. 42.
#pragma once

#include <cstddef>
#include <deque>
#include <limits>

#include "gridnav/estimator/samples.hpp"

namespace gridnav {

class DvlQueue {
 public:
  enum class AddResult {
    kAppended,    ///< newer than every sample so far
    kReordered,   ///< late, but still usable: inserted in stamp order
    kOutOfOrder,  ///< late and no longer usable (or a repeated stamp): not stored
  };

  /// Stores a sample with a finite stamp.  processed_until: the last DVL stamp processed
  /// (-inf if none).
  AddResult add(const DvlSample& sample, double processed_until);

  /// After an append: drops (and returns the number of) waiting samples older than
  /// newest_stamp() - max_latency_s whose heading has not arrived (stamped after heading_until);
  /// see docs/model.md, eq. 42.
  std::size_t drop_stale(double max_latency_s, double heading_until);

  /// True if the oldest waiting sample has its heading (stamp <= heading_until).
  bool front_ready(double heading_until) const { return !waiting_.empty() && waiting_.front().t <= heading_until; }
  DvlSample pop_front();
  /// Drops every waiting sample; returns how many.
  std::size_t clear();

  double newest_stamp() const { return newest_t_; }
  std::size_t size() const { return waiting_.size(); }

 private:
  std::deque<DvlSample> waiting_;  // stamp order
  double newest_t_ = -std::numeric_limits<double>::infinity();
};

}  // namespace gridnav
