// One streaming estimator for offline replay, the demo and the ROS node: grid cells (with
// place-cell recalibration), the EKF baseline, dead reckoning and the grid-Kalman fusion, on
// identical DVL, attitude, fix and depth inputs.
//
// Contract (the same messages give the same outputs whatever their interleaving):
//  * Attitude samples are buffered (HeadingBuffer).  A DVL sample stamped t is processed once
//    an attitude sample stamped at or after t has arrived, with the heading interpolated on the
//    circle between the samples around t (never across an IMU gap longer than max_imu_gap_s),
//    roll and pitch linearly; the velocity is rotated into the level frame with them (attitude.hpp).
//    See docs/model.md, eqs. 41 and 44-46.
//  * Each sensor's samples should arrive in stamp order; a late DVL or attitude sample is put
//    back in order while the samples around it still wait, and dropped (counted) once a newer
//    one was processed.
//  * Bounded latency (DvlQueue): a DVL sample still waiting when one max_latency_s newer arrives
//    is dropped and counted, never integrated with an extrapolated heading (docs/model.md, eq. 42).
//  * Grid cells and dead reckoning integrate the trapezoidal world velocity between successive
//    processed DVL samples, holding the last valid velocity over invalid pings and missing
//    samples for at most max_gap_s (VelocityIntegrator).  Dead reckoning publishes the
//    covariance of its inputs (DeadReckoningCovariance), the grid estimate the same until a fix.
//    See docs/model.md, eqs. 47-58.
//  * The EKF receives every attitude sample stamped at or before t, then the DVL update at t (EkfFeed).
//  * Gaps, one rule for all: beyond max_gap_s after the last valid DVL sample the motion is
//    unknown; every estimate holds its position, outputs are flagged in_gap, and every published
//    position covariance grows by (gap_speed_std tau)^2 per axis, kept when the gap ends (eqs. 49-50).
//  * Fixes are applied at their measurement time: after the DVL samples stamped at or before it,
//    between the attitude samples around it, each estimator through its own FixGate (grid cells:
//    place cells, GridCellEstimate; EKF: a pose input; fusion: GridKalmanFusion).  Dead reckoning
//    takes none.  A fix that arrives after its time was processed (acoustic fixes lag by up to
//    ~2 s) re-runs the history from the last checkpoint before it (kept per processed DVL sample
//    for fix_delay_window_s, per-message use only: a batch run is in stamp order), so that the
//    result equals that of the fix delivered on time; the re-run's outputs have revision > 0.
//    Depth samples (VerticalChannel) follow the same rule.  See docs/model.md, eqs. 68-88.
//  * Every processed DVL sample, valid or not, gives exactly one EstimateOutput (per revision);
//    every fix one FixRecord.
//
// Two entry points over the same object: per message (add_imu / add_dvl / add_fix / add_depth,
// then poll and poll_fixes) and batch (run: arrays in, merged by stamp with attitude first, then
// depth, then fixes, then DVL on equal stamps; docs/model.md, eq. 86).  Not thread-safe: one estimator per thread.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "gridnav/estimator/counters.hpp"
#include "gridnav/estimator/dead_reckoning_covariance.hpp"
#include "gridnav/estimator/dvl_queue.hpp"
#include "gridnav/estimator/ekf_feed.hpp"
#include "gridnav/estimator/estimate_output.hpp"
#include "gridnav/estimator/estimator_params.hpp"
#include "gridnav/estimator/fix_gate.hpp"
#include "gridnav/estimator/grid_cell_estimate.hpp"
#include "gridnav/estimator/grid_kalman_fusion.hpp"
#include "gridnav/estimator/heading_buffer.hpp"
#include "gridnav/estimator/samples.hpp"
#include "gridnav/estimator/velocity_integrator.hpp"
#include "gridnav/estimator/vertical_channel.hpp"

namespace gridnav {

/// Attitude samples as arrays, each of length m (see ImuSample for units; roll and pitch may be
/// empty (size 0) when the source has none).
struct ImuSeries {
  Eigen::Ref<const Eigen::VectorXd> t, yaw, yaw_rate, yaw_var, yaw_rate_var, roll, pitch;
};
/// DVL samples as arrays of n rows: t (n), v_body (n x 3, m/s FLU), valid (n), cov (n x 9, the
/// 3 x 3 body covariance row-major; NaN rows: unknown).
struct DvlSeries {
  Eigen::Ref<const Eigen::VectorXd> t;
  Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> v_body;
  Eigen::Ref<const Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1>> valid;
  Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>> cov;
};

/// The network activity at one moment: (ny x nx), row iy, column ix; sums to 1.
struct ActivitySnapshot {
  double t = 0.0;  ///< stamp of the output after which it was taken, s
  Eigen::MatrixXd activity;
};

class StreamingEstimator {
 public:
  /// Validates params (std::invalid_argument naming the parameter), builds and settles the
  /// network (std::runtime_error if it forms no single bump).
  explicit StreamingEstimator(const EstimatorParams& params);

  /// An attitude sample.  A non-finite stamp or yaw is counted (nonfinite_rejected) and ignored.
  void add_imu(const ImuSample& sample);
  /// A DVL sample.  A non-finite stamp is counted and ignored; a valid sample with a
  /// non-finite horizontal velocity or one faster than max_speed_mps is counted and treated as
  /// invalid.
  void add_dvl(const DvlSample& sample);
  /// A position fix, stamped at its measurement time.  Non-finite values, |x| or |y| beyond
  /// EstimatorParams::kMaxFixPositionM, a horizontal covariance that is not positive definite or
  /// has a variance beyond kMaxFixPositionM^2: counted (fixes_invalid) and ignored.  A horizontal
  /// std below kMinFixStdM is floored to it (docs/model.md, eq. 117).
  void add_fix(const PositionFix& fix);
  /// A depth sample.  Non-finite: counted (depth_rejected) and ignored; outside the depth gate:
  /// counted (depth_gated, depth_recoveries; VerticalChannel::add_depth).
  void add_depth(const DepthSample& sample);

  /// Outputs produced since the last poll (or run), oldest first.
  std::vector<EstimateOutput> poll();
  /// Fix records produced since the last poll_fixes (or run).
  std::vector<FixRecord> poll_fixes();
  /// End of input: drops the samples that can never get a heading (counted), decides on the
  /// fixes still waiting (no output follows them), then poll().
  std::vector<EstimateOutput> flush();

  /// Batch replay: feeds the samples of all series merged by stamp (attitude, depth, fixes, DVL
  /// on equal stamps; each series in its own order on equal stamps), exactly as the add_*
  /// calls one by one would, and returns the outputs they produced (outputs waiting from
  /// earlier calls stay for poll()); fix records go to *fix_records if given.  snapshot_times
  /// (s, ascending): after the first output stamped at or after each, the activity is recorded
  /// into *snapshots (if given).  flush_at_end: end_of_input after the last sample.  Throws
  /// std::invalid_argument if a series' arrays differ in length (nothing is fed then).
  std::vector<EstimateOutput> run(const ImuSeries& imu, const DvlSeries& dvl,
                                  const std::vector<PositionFix>& fixes = {},
                                  const std::vector<DepthSample>& depth = {},
                                  const std::vector<double>& snapshot_times = {},
                                  std::vector<ActivitySnapshot>* snapshots = nullptr, bool flush_at_end = true,
                                  std::vector<FixRecord>* fix_records = nullptr);

  /// DVL samples waiting for a heading at or after their stamp.
  std::size_t pending_count() const { return core_.dvl_queue.size(); }
  EstimatorCounters counters() const {
    EstimatorCounters c = core_.counters;
    c.module_reanchors = static_cast<std::size_t>(core_.grid.reanchors());
    c.phase_decode_failures = static_cast<std::size_t>(core_.grid.decode_failures());
    return c;
  }
  const std::vector<DvlGap>& gaps() const { return core_.gaps; }
  const EstimatorParams& params() const { return params_; }

  /// (2, 2) m^2: covariance of the grid-cell position now (world ENU), at the last processed
  /// sample (a gap's unknown motion included).
  Eigen::Matrix2d position_covariance() const;
  /// (2, 2) m^2: covariance of the dead-reckoning position now.
  Eigen::Matrix2d dead_reckoning_covariance() const;
  const Eigen::Vector2d& grid_position() const { return core_.grid.position(); }
  const Eigen::Vector2d& dead_reckoning_position() const { return core_.dr_xy; }
  /// The grid-cell estimate (its PathIntegrator and network).
  GridCellEstimate& grid() { return core_.grid; }
  const GridCellEstimate& grid() const { return core_.grid; }
  /// The EKF, or nullptr when params().ekf is false.
  const Ekf* ekf() const { return core_.ekf ? &core_.ekf->filter() : nullptr; }
  /// The fusion, or nullptr when params().fusion is false.
  const GridKalmanFusion* fusion() const { return core_.fusion ? &*core_.fusion : nullptr; }
  /// Turns the fusion's history recorder on or off (GridKalmanFusion::record_history; no effect
  /// without the fusion).  For the offline smoother: switch it on before the first input.  Each
  /// step is stamped with the time of the fix or DVL sample that made it.
  void record_fusion_history(bool on) {
    if (core_.fusion) core_.fusion->record_history(on);
  }
  /// The current activity of one of the grid-cell estimate's modules (in the order of the modules:
  /// 0 is the finest for modules = M, the only one by default) as (ny x nx), row iy, column ix.
  Eigen::MatrixXd activity_grid(int module = 0) const;
  int module_count() const { return core_.grid.modules().size(); }

 private:
  // Everything that evolves with the input: copied whole for a checkpoint.
  struct Core {
    HeadingBuffer headings;
    DvlQueue dvl_queue;
    VelocityIntegrator velocity;
    DeadReckoningCovariance dr_cov;
    GridCellEstimate grid;
    std::optional<EkfFeed> ekf;
    std::optional<GridKalmanFusion> fusion;
    VerticalChannel vertical;
    FixGate grid_gate, ekf_gate, fusion_gate;
    std::deque<PositionFix> fixes;  // waiting for their time, by measurement time
    std::deque<DepthSample> depth;  // likewise
    Eigen::Vector2d dr_xy;
    Eigen::Vector2d velocity_world = Eigen::Vector2d::Zero();  // of the last interval, for fixes
    std::optional<double> last_interval_end;
    // Inside a gap: since when each estimate's covariance grows by the unknown motion (the end of
    // the hold; a fix the estimate took inside the gap restarts its clock).
    std::optional<double> grid_gap_since, fusion_gap_since;
    EstimatorCounters counters;
    std::vector<DvlGap> gaps;
  };
  using Input = std::variant<ImuSample, DvlSample, PositionFix, DepthSample>;
  struct Checkpoint {
    double t;                // the processed DVL stamp the state is after
    std::size_t next_input;  // index (into the input history) of the first input after it
    Core core;
  };

  static Core make_core(const EstimatorParams& params);
  void feed(const Input& input);  // records it, re-runs for a late fix or depth sample
  void feed_one(const ImuSample& sample);
  void feed_one(const DvlSample& sample);
  void feed_one(const PositionFix& fix);
  void feed_one(const DepthSample& sample);
  void feed_imu(const ImuSample& sample);
  void feed_dvl(const DvlSample& sample);
  void feed_fix(const PositionFix& fix);
  void feed_depth(const DepthSample& sample);
  bool is_late(double t) const;
  void rerun_for(const Input& late, double t);
  void drain();
  void process(const DvlSample& sample);
  void consume_until(double t);
  void apply_fix(const PositionFix& fix, bool late);
  void end_of_input();
  Eigen::Matrix2d horizontal_dvl_covariance(const Eigen::Matrix3d& cov) const;
  double depth_variance(const DepthSample& sample) const;
  void count_depth(DepthDecision decision);  // depth_gated, depth_recoveries
  double gap_variance_now() const;
  double gap_variance(const std::optional<double>& since, double t) const;

  EstimatorParams params_;
  Core core_;
  std::vector<EstimateOutput> outputs_;
  std::vector<FixRecord> fix_records_;
  // Late samples (per-message use): recent inputs and checkpoints, for re-runs.
  bool keep_history_ = true;       // off during run(): a batch is fed in stamp order
  bool replaying_ = false;         // re-feeding the history: sticky counters are not counted again
  int revision_ = 0;               // of the outputs being produced
  std::deque<Input> history_;      // inputs since the oldest checkpoint, in arrival order
  std::size_t history_base_ = 0;   // input index of history_.front()
  std::size_t input_count_ = 0;    // inputs fed so far (the next one's index)
  std::size_t current_input_ = 0;  // index of the input being fed
  std::deque<Checkpoint> checkpoints_;
};

}  // namespace gridnav
