// What the streaming estimator received, used, reordered and dropped.
#pragma once

#include <cstddef>

namespace gridnav {

/// Counters of one StreamingEstimator since construction (every field starts at 0).
struct EstimatorCounters {
  std::size_t imu_received = 0;        ///< add_imu calls
  std::size_t dvl_received = 0;        ///< add_dvl calls
  std::size_t dvl_processed = 0;       ///< DVL samples that got a heading and produced an output
  std::size_t dvl_integrated = 0;      ///< processed samples whose velocity was used (valid ones)
  std::size_t dvl_invalid = 0;         ///< processed samples flagged invalid (velocity not used)
  std::size_t dvl_before_heading = 0;  ///< dropped: stamped before the first heading sample
  std::size_t dvl_no_heading = 0;      ///< dropped: no heading within max_imu_gap_s / max_latency_s
  std::size_t dvl_gaps = 0;            ///< gaps longer than max_gap_s that were not bridged
  std::size_t imu_out_of_order = 0;    ///< late IMU samples that could no longer be used
  std::size_t dvl_out_of_order = 0;    ///< late DVL samples that could no longer be used
  std::size_t imu_reordered = 0;       ///< late IMU samples put back in stamp order
  std::size_t dvl_reordered = 0;       ///< late DVL samples put back in stamp order
  std::size_t dvl_implausible = 0;     ///< DVL samples faster than max_speed_mps, treated as invalid
  std::size_t nonfinite_rejected = 0;  ///< samples with a non-finite stamp, yaw or (valid) velocity
  std::size_t ekf_rejected = 0;        ///< EKF updates that failed (invalid input or overflow)
  std::size_t fixes_received = 0;      ///< add_fix calls
  std::size_t fixes_invalid = 0;       ///< fixes refused: non-finite values, unusable covariance
  std::size_t fixes_late = 0;          ///< fixes (and depth samples) that came after their time: re-run
  std::size_t fixes_too_old = 0;       ///< ... older than fix_delay_window_s: applied late, approximately
  std::size_t grid_fixes_accepted = 0, grid_fixes_rejected = 0, grid_recoveries = 0;
  std::size_t ekf_fixes_accepted = 0, ekf_fixes_rejected = 0, ekf_recoveries = 0;
  std::size_t fusion_fixes_accepted = 0, fusion_fixes_rejected = 0, fusion_recoveries = 0;
  std::size_t fusion_alignments = 0;      ///< the fusion's start by alignment (0 or 1)
  std::size_t depth_received = 0;         ///< add_depth calls
  std::size_t depth_rejected = 0;         ///< non-finite depth samples
  std::size_t depth_gated = 0;            ///< depth samples that failed the depth gate (not used)
  std::size_t depth_recoveries = 0;       ///< ... runs of consistent gated samples that reset z
  std::size_t reruns = 0;                 ///< times the recent history was re-run for a late sample
  std::size_t module_reanchors = 0;       ///< several grid modules: place-cell feedback re-anchorings
  std::size_t phase_decode_failures = 0;  ///< ... decodes with no position consistent with every phase
};

/// A DVL gap that was not bridged: from the last valid sample to the sample that ended it (s).
struct DvlGap {
  double last_valid_t = 0.0;
  double t = 0.0;
};

}  // namespace gridnav
