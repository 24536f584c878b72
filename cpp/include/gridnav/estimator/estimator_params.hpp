// Every parameter of a streaming-estimator run, with units.  Python: gridnav.pipeline.EstimatorConfig
// (same names, flattened) builds one of these.  Each parameter's equation: docs/model.md, section 22 (symbols).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "gridnav/ekf.hpp"
#include "gridnav/estimator/grid_kalman_fusion.hpp"
#include "gridnav/module_set.hpp"
#include "gridnav/network.hpp"
#include "gridnav/path_integrator.hpp"

namespace gridnav {

struct EstimatorParams {
  // Upper bounds checked by validate() (docs/model.md, section 23): each keeps the squares of a
  // value finite, or the memory and time a parameter sets proportional to the data.
  /// m: no position (fix, initial_position, initial_position_std) is farther than this from the
  /// world origin: half the Earth's circumference, farther than any point on Earth from a datum.
  static constexpr double kMaxFixPositionM = 2.0e7;
  /// m: a fix's horizontal standard deviation is floored at this (1 mm, below any positioning
  /// sensor's): an exact-looking fix (std 1e-15) must not freeze the estimates it anchors.
  static constexpr double kMinFixStdM = 1.0e-3;
  static constexpr double kMaxAbsZ = 12000.0;               ///< m: |initial_z| (the deepest ocean is 11 km)
  static constexpr double kMaxSpeed = 100.0;                ///< m/s: max_speed_mps
  static constexpr double kMaxSpeedStd = 100.0;             ///< m/s: default_dvl_std, gap_speed_std
  static constexpr double kMaxYawRateStd = 100.0;           ///< rad/s: default_yaw_rate_std
  static constexpr double kMaxGapS = 3600.0;                ///< s: max_gap_s
  static constexpr double kMaxLatencyS = 60.0;              ///< s: max_latency_s, max_imu_gap_s (DVL queue length)
  static constexpr double kMaxFixDelayWindowS = 60.0;       ///< s: fix_delay_window_s (checkpoints kept)
  static constexpr double kMaxRejectionThreshold = 1.0e12;  ///< standard deviations (squares finite; large: gate off)
  static constexpr int kMaxRecoveryCount = 1000;            ///< fix_recovery_count (rejections kept)
  static constexpr double kMaxProcessNoise = 1.0e6;         ///< m^2/s: grid_process_noise
  static constexpr double kMaxDepthStd = 1000.0;            ///< m: default_depth_std
  static constexpr int kMaxModules = 12;                    ///< grid modules

  NetworkParams network;        ///< the grid-cell sheet (network.hpp)
  IntegratorParams integrator;  ///< alpha, beta, gamma, settle_steps, max_shift (path_integrator.hpp)
  bool ekf = true;              ///< run the EKF baseline beside grid cells and dead reckoning
  EkfParams ekf_params;         ///< Q, P0, gates (ekf.hpp)

  /// m/s: DVL standard deviation used where a sample has no usable covariance; > 0.
  double default_dvl_std = 0.02;
  /// rad: heading standard deviation where the IMU reports no variance (1 deg); > 0.
  double default_yaw_std = 1.0 * (kPi / 180.0);
  /// rad/s: yaw-rate standard deviation where the IMU reports none (0.5 deg/s); > 0.
  double default_yaw_rate_std = 0.5 * (kPi / 180.0);
  /// Feed the gyro's yaw rate to the EKF where present.
  bool use_yaw_rate = true;
  /// rad: constant heading error (AHRS bias, DVL mounting yaw) in the dead-reckoning covariance; >= 0.
  double heading_bias_std = 2.0 * (kPi / 180.0);
  /// Relative DVL scale-factor error in the dead-reckoning covariance; >= 0.
  double dvl_scale_std = 0.01;
  /// m/s: horizontal DVL speeds above this are implausible and treated as invalid; > 0.
  double max_speed_mps = 5.0;
  /// s: the last valid DVL velocity is held (over invalid pings and missing samples) for at most
  /// this long; beyond it the motion is unknown (a gap: positions held, covariances grown); > 0.
  double max_gap_s = 5.0;
  /// m/s: the speed uncertainty assumed over a gap: every published position covariance grows
  /// by (gap_speed_std * tau)^2 per axis over tau seconds of unknown motion (a BlueROV2's
  /// survey speed, ~0.5 m/s); > 0.
  double gap_speed_std = 0.5;
  /// s: no heading is interpolated across a longer IMU gap; > 0.
  double max_imu_gap_s = 0.5;
  /// s of DVL stamps a sample may wait for its heading; >= max_imu_gap_s.
  double max_latency_s = 0.5;
  /// m, world ENU: where grid cells, dead reckoning and the EKF start.
  Eigen::Vector2d initial_position = Eigen::Vector2d::Zero();
  /// m, per axis: how well the start is known (0: exactly, as when aligned to a reference).
  double initial_position_std = 0.0;
  /// m, up: where z starts before the first depth sample.
  double initial_z = 0.0;

  /// How the DVL velocity is rotated into the world: with roll and pitch where the AHRS gives
  /// them (kAuto), or by yaw alone (kYawOnly, the paper's planar model).
  enum class Attitude { kAuto, kYawOnly } attitude = Attitude::kAuto;
  /// rad: a known offset added to every IMU yaw (magnetic declination, mounting), for every
  /// estimator; the fusion estimates what remains.
  double heading_offset = 0.0;

  /// Absolute fixes: the gate in standard deviations (robot_localization's
  /// pose0_rejection_threshold; the default is the chi-square 2-dof 99.9 % quantile, sqrt(13.82)),
  /// > 0; and the run of consistent rejections that triggers a recovery, >= 1 (0: never).
  double fix_rejection_threshold = 3.717;
  int fix_recovery_count = 5;
  /// m^2/s per axis: how fast the grid-cell estimate's covariance grows between fixes beyond the
  /// dead-reckoning model, once a fix has anchored it (robot_localization's template value for
  /// x and y, which the EKF baseline uses too, so that both weigh fixes alike); >= 0.
  double grid_process_noise = 0.05;
  /// s: how long the recent history is kept so that a fix (or depth sample) that arrives late
  /// is applied at its measurement time by re-running it (acoustic fixes come up to ~2 s late), >= 0.
  double fix_delay_window_s = 3.0;
  /// m: depth standard deviation where a sample reports none (Bar30 class), > 0.
  double default_depth_std = 0.02;
  /// Depth samples: the innovation gate in standard deviations (> 0; the default 5 refuses a
  /// consistent sample with probability 6e-7) and the run of consistent rejections that resets z
  /// to the depth sensor (>= 0; 0: never).  See docs/model.md, eqs. 84a-84b.
  double depth_rejection_threshold = 5.0;
  int depth_recovery_count = 5;
  /// Grid modules of the grid-cell estimate.  Empty (the default): one module from `network` and
  /// `integrator`, the paper's; else these (ModuleSetParams::default_modules gives a set), whose
  /// phases give the position (PhaseDecoder), with phase_tolerance (sheet units) and
  /// decode_range_m (m) for the decoder and module_feedback to re-anchor them when they disagree.
  std::vector<ModuleSpec> modules;
  double phase_tolerance = 0.05;
  double decode_range_m = 500.0;
  bool module_feedback = true;
  /// Cells (flat indices iy * nx + ix, each in [0, nx * ny)) whose activity every output carries,
  /// for rate maps along a run (EstimateOutput::cell_activity).  With several modules the cells
  /// are numbered one module after the other: module m's cell j is sum_{k<m} nx_k ny_k + j.
  std::vector<int> record_cells;
  /// Run the grid-Kalman fusion (grid_kalman_fusion.hpp) with these parameters.
  bool fusion = true;
  FusionParams fusion_params;

  /// The grid-cell estimate's modules as ModuleSet parameters (one module when `modules` is empty).
  ModuleSetParams module_set() const;

  /// Throws std::invalid_argument naming the first invalid parameter and its accepted range
  /// (the network, integrator and EKF parameters included).
  void validate() const;
};

}  // namespace gridnav
