// See gridnav/estimator/streaming_estimator.hpp.
#include "gridnav/estimator/streaming_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "gridnav/estimator/attitude.hpp"

namespace gridnav {

namespace {
constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kCheckpointSpacing = 0.25;  // s

const EstimatorParams& validated(const EstimatorParams& p) {
  p.validate();
  return p;
}

// A fix is usable: finite, |x|, |y| <= kMaxFixPositionM, its horizontal covariance symmetric,
// positive definite, with variances <= kMaxFixPositionM^2 (docs/model.md, eq. 117).
bool usable_fix(const PositionFix& f) {
  constexpr double kMax = EstimatorParams::kMaxFixPositionM;
  if (!std::isfinite(f.t) || !f.position.head<2>().allFinite()) return false;
  if (f.position.head<2>().cwiseAbs().maxCoeff() > kMax) return false;
  const Eigen::Matrix2d C = f.cov.topLeftCorner<2, 2>();
  if (!C.allFinite() || std::abs(C(0, 1) - C(1, 0)) > 1e-9 * std::max(C(0, 0), C(1, 1))) return false;
  if (std::max(C(0, 0), C(1, 1)) > kMax * kMax) return false;
  return C(0, 0) > 0.0 && C(1, 1) > 0.0 && C(0, 0) * C(1, 1) - C(0, 1) * C(1, 0) > 0.0;
}

// The fix covariance with its smallest eigenvalue floored at kMinFixStdM^2 (eq. 117).
Eigen::Matrix2d floored_fix_covariance(const Eigen::Matrix2d& C) {
  constexpr double kFloor = EstimatorParams::kMinFixStdM * EstimatorParams::kMinFixStdM;
  const Eigen::Matrix2d R = 0.5 * (C + C.transpose());
  const double mean = 0.5 * (R(0, 0) + R(1, 1));
  const double half_diff = 0.5 * (R(0, 0) - R(1, 1));
  const double smallest = mean - std::sqrt(half_diff * half_diff + R(0, 1) * R(0, 1));
  return smallest >= kFloor ? R : Eigen::Matrix2d(R + Eigen::Matrix2d::Identity() * (kFloor - smallest));
}

template <class Queue, class Sample>
void insert_by_time(Queue& queue, const Sample& s) {
  auto it = queue.end();
  while (it != queue.begin() && std::prev(it)->t > s.t) --it;
  queue.insert(it, s);
}
}  // namespace

StreamingEstimator::Core StreamingEstimator::make_core(const EstimatorParams& p) {
  const double initial_var = p.initial_position_std * p.initial_position_std;
  const VerticalChannel vertical(p.initial_z, p.max_gap_s, p.gap_speed_std, p.depth_rejection_threshold,
                                 p.depth_recovery_count);
  Core core{HeadingBuffer(p.max_imu_gap_s),
            DvlQueue(),
            VelocityIntegrator(p.max_gap_s),
            DeadReckoningCovariance(),
            GridCellEstimate(p.module_set(), p.initial_position, initial_var, p.grid_process_noise, p.module_feedback),
            std::nullopt,
            std::nullopt,
            vertical,
            FixGate(p.fix_rejection_threshold, p.fix_recovery_count),
            FixGate(p.fix_rejection_threshold, p.fix_recovery_count),
            FixGate(p.fix_rejection_threshold, p.fix_recovery_count),
            {},
            {},
            p.initial_position,
            Eigen::Vector2d::Zero(),
            std::nullopt,
            std::nullopt,
            std::nullopt,
            EstimatorCounters(),
            {}};
  if (initial_var > 0.0) core.dr_cov.add_unknown_motion(initial_var);
  if (p.ekf) {
    EkfParams ekf_params = p.ekf_params;
    for (int i : {static_cast<int>(kEkfX), static_cast<int>(kEkfY)})
      ekf_params.initial_estimate_covariance(i, i) =
          std::max(ekf_params.initial_estimate_covariance(i, i), initial_var);
    core.ekf.emplace(ekf_params, p.default_yaw_std, p.default_yaw_rate_std, p.use_yaw_rate, p.max_gap_s,
                     p.gap_speed_std);
  }
  if (p.fusion) {
    FusionParams fp = p.fusion_params;
    fp.dvl_scale_std = p.dvl_scale_std;
    fp.initial_position_std = p.initial_position_std;
    core.fusion.emplace(fp);
  }
  return core;
}

StreamingEstimator::StreamingEstimator(const EstimatorParams& params)
    : params_(validated(params)), core_(make_core(params_)) {}

// ------------------------------------------------------------------------------------ inputs

void StreamingEstimator::add_imu(const ImuSample& sample) { feed(sample); }
void StreamingEstimator::add_dvl(const DvlSample& sample) { feed(sample); }
void StreamingEstimator::add_fix(const PositionFix& fix) { feed(fix); }
void StreamingEstimator::add_depth(const DepthSample& sample) { feed(sample); }

void StreamingEstimator::feed(const Input& input) {
  const bool record = keep_history_ && params_.fix_delay_window_s > 0.0;
  // A fix or a depth sample for a time already processed: re-run from before it.
  const double t = std::visit([](const auto& s) { return s.t; }, input);
  const bool late_kind = std::holds_alternative<PositionFix>(input) || std::holds_alternative<DepthSample>(input);
  if (late_kind && std::isfinite(t) && is_late(t)) {
    ++core_.counters.fixes_late;
    if (record) {
      rerun_for(input, t);
      return;
    }
  }
  if (record) {
    if (checkpoints_.empty()) {  // nothing to re-run from: no need to keep what came before
      history_.clear();
      history_base_ = input_count_;
    }
    history_.push_back(input);
  }
  current_input_ = input_count_++;
  std::visit([this](const auto& s) { this->feed_one(s); }, input);
}

void StreamingEstimator::feed_one(const ImuSample& sample) { feed_imu(sample); }
void StreamingEstimator::feed_one(const DvlSample& sample) { feed_dvl(sample); }
void StreamingEstimator::feed_one(const PositionFix& fix) { feed_fix(fix); }
void StreamingEstimator::feed_one(const DepthSample& sample) { feed_depth(sample); }

void StreamingEstimator::feed_imu(const ImuSample& sample) {
  ++core_.counters.imu_received;
  if (!(std::isfinite(sample.t) && std::isfinite(sample.yaw))) {
    ++core_.counters.nonfinite_rejected;
    return;
  }
  ImuSample s = sample;
  s.yaw = sample.yaw + params_.heading_offset;  // a known offset applies to every estimator
  const double processed_until = core_.velocity.last_stamp().value_or(kNegInf);
  switch (core_.headings.add(s, processed_until)) {
    case HeadingBuffer::AddResult::kAppended:
      drain();
      break;
    case HeadingBuffer::AddResult::kReordered:
      ++core_.counters.imu_reordered;
      break;
    case HeadingBuffer::AddResult::kOutOfOrder:
      ++core_.counters.imu_out_of_order;
      break;
  }
}

void StreamingEstimator::feed_dvl(const DvlSample& sample) {
  EstimatorCounters& c = core_.counters;
  ++c.dvl_received;
  if (!std::isfinite(sample.t)) {
    ++c.nonfinite_rejected;
    return;
  }
  DvlSample s = sample;
  if (s.valid && !s.v_body.head<2>().allFinite()) {
    ++c.nonfinite_rejected;
    s.valid = false;
  }
  if (s.valid && std::hypot(s.v_body.x(), s.v_body.y()) > params_.max_speed_mps) {
    ++c.dvl_implausible;
    s.valid = false;
  }
  const double processed_until = core_.velocity.last_stamp().value_or(kNegInf);
  switch (core_.dvl_queue.add(s, processed_until)) {
    case DvlQueue::AddResult::kAppended:
      // Bounded latency: give up on samples whose heading has not come within max_latency_s.
      c.dvl_no_heading += core_.dvl_queue.drop_stale(params_.max_latency_s, core_.headings.newest_stamp());
      drain();
      break;
    case DvlQueue::AddResult::kReordered:
      ++c.dvl_reordered;
      drain();
      break;
    case DvlQueue::AddResult::kOutOfOrder:
      ++c.dvl_out_of_order;
      break;
  }
}

void StreamingEstimator::feed_fix(const PositionFix& fix) {
  ++core_.counters.fixes_received;
  if (!usable_fix(fix)) {
    ++core_.counters.fixes_invalid;
    return;
  }
  if (is_late(fix.t)) {  // not re-run (too old, or no history): applied now, approximately
    if (!replaying_) ++core_.counters.fixes_too_old;
    apply_fix(fix, true);
    return;
  }
  insert_by_time(core_.fixes, fix);
}

void StreamingEstimator::feed_depth(const DepthSample& sample) {
  ++core_.counters.depth_received;
  if (!std::isfinite(sample.t) || !std::isfinite(sample.depth)) {
    ++core_.counters.depth_rejected;
    return;
  }
  if (is_late(sample.t)) {
    if (!replaying_) ++core_.counters.fixes_too_old;
    count_depth(core_.vertical.add_depth(core_.vertical.time(), sample.depth, depth_variance(sample)));
    return;
  }
  insert_by_time(core_.depth, sample);
}

void StreamingEstimator::count_depth(DepthDecision decision) {
  if (decision == DepthDecision::kRejected) ++core_.counters.depth_gated;
  if (decision == DepthDecision::kRecovered) ++core_.counters.depth_recoveries;
}

double StreamingEstimator::depth_variance(const DepthSample& s) const {
  return std::isfinite(s.var) && s.var > 0.0 ? s.var : params_.default_depth_std * params_.default_depth_std;
}

bool StreamingEstimator::is_late(double t) const {
  // A fix at exactly the last processed DVL stamp is not late: it comes after that sample anyway.
  const auto last = core_.velocity.last_stamp();
  return last && t < *last;
}

void StreamingEstimator::rerun_for(const Input& late, double t) {
  // The newest checkpoint taken after a DVL sample stamped at or before t.
  auto it = checkpoints_.end();
  while (it != checkpoints_.begin() && std::prev(it)->t > t) --it;
  if (it == checkpoints_.begin()) {  // older than the history: applied now, approximately
    history_.push_back(late);
    current_input_ = input_count_++;
    std::visit([this](const auto& s) { this->feed_one(s); }, late);
    return;
  }
  const Checkpoint& checkpoint = *std::prev(it);
  // The late input goes into the history right after the checkpoint, as if it had come then.
  const std::size_t position = checkpoint.next_input - history_base_;
  history_.insert(history_.begin() + static_cast<std::ptrdiff_t>(position), late);
  ++input_count_;
  const EstimatorCounters sticky = core_.counters;
  core_ = checkpoint.core;
  const std::size_t first = checkpoint.next_input;
  checkpoints_.erase(it, checkpoints_.end());
  core_.counters.fixes_late = sticky.fixes_late;
  core_.counters.fixes_too_old = sticky.fixes_too_old;
  core_.counters.reruns = sticky.reruns + 1;
  revision_ = static_cast<int>(core_.counters.reruns);
  replaying_ = true;
  for (std::size_t index = first; index < input_count_; ++index) {
    current_input_ = index;
    std::visit([this](const auto& s) { this->feed_one(s); }, history_[index - history_base_]);
    if (index == first) drain();  // what the interrupted input would have processed next
  }
  replaying_ = false;
  revision_ = 0;
}

// -------------------------------------------------------------------------------- processing

void StreamingEstimator::drain() {
  while (core_.dvl_queue.front_ready(core_.headings.newest_stamp())) process(core_.dvl_queue.pop_front());
}

Eigen::Matrix2d StreamingEstimator::horizontal_dvl_covariance(const Eigen::Matrix3d& cov) const {
  const Eigen::Matrix2d c = cov.topLeftCorner<2, 2>();
  if (c.allFinite() && c(0, 0) > 0.0 && c(1, 1) > 0.0 && c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0) > 0.0)
    return 0.5 * (c + c.transpose());
  return Eigen::Matrix2d::Identity() * (params_.default_dvl_std * params_.default_dvl_std);
}

void StreamingEstimator::consume_until(double t) {
  // Attitude samples stamped at or before t, depth samples and fixes stamped before t (one at
  // exactly a DVL stamp comes after that sample, whichever arrived first), in time order:
  // attitude first on equal stamps, then depth, then fixes.
  for (;;) {
    const double t_heading = core_.headings.next_stamp();
    const double t_depth = core_.depth.empty() ? kInf : core_.depth.front().t;
    const double t_fix = core_.fixes.empty() ? kInf : core_.fixes.front().t;
    const bool heading_due = t_heading <= t && t_heading < kInf;
    const bool depth_due = t_depth < t;
    const bool fix_due = t_fix < t;
    if (!heading_due && !depth_due && !fix_due) return;
    const double next = std::min({heading_due ? t_heading : kInf, depth_due ? t_depth : kInf, fix_due ? t_fix : kInf});
    if (heading_due && t_heading == next) {
      const ImuSample& s = core_.headings.consume_next();
      if (core_.ekf && !core_.ekf->add_heading(s)) ++core_.counters.ekf_rejected;
    } else if (depth_due && t_depth == next) {
      const DepthSample d = core_.depth.front();
      core_.depth.pop_front();
      count_depth(core_.vertical.add_depth(d.t, d.depth, depth_variance(d)));
    } else {
      const PositionFix f = core_.fixes.front();
      core_.fixes.pop_front();
      apply_fix(f, false);
    }
  }
}

void StreamingEstimator::apply_fix(const PositionFix& fix, bool late) {
  EstimatorCounters& c = core_.counters;
  FixRecord record;
  record.fix = fix;
  record.late = late;
  record.revision = revision_;
  const Eigen::Vector2d z = fix.position.head<2>();
  const Eigen::Matrix2d R = floored_fix_covariance(fix.cov.topLeftCorner<2, 2>());
  const double ahead_time = core_.last_interval_end ? fix.t - *core_.last_interval_end : 0.0;
  auto count = [](FixDecision d, std::size_t& accepted, std::size_t& rejected, std::size_t& recovered) {
    if (d == FixDecision::kAccepted) ++accepted;
    if (d == FixDecision::kRejected) ++rejected;
    if (d == FixDecision::kRecovered) ++recovered;
  };
  // The fusion first: before its first fix it copies the grid-cell network as it is.
  if (core_.fusion) {
    const FixGate::Result r = core_.fusion->apply_fix(z, R, ahead_time, core_.fusion_gate, core_.grid,
                                                      gap_variance(core_.fusion_gap_since, fix.t));
    if (core_.fusion_gap_since) core_.fusion_gap_since = fix.t;  // the growth so far is in its P now
    core_.fusion->stamp_history(fix.t);
    record.fusion = r.decision;
    record.fusion_mahalanobis = r.mahalanobis;
    count(r.decision, c.fusion_fixes_accepted, c.fusion_fixes_rejected, c.fusion_recoveries);
    c.fusion_alignments = static_cast<std::size_t>(core_.fusion->alignments());
  }
  {
    const FixGate::Result r =
        core_.grid.apply_fix(z, R, ahead_time * core_.velocity_world, core_.grid_gate, params_.heading_bias_std,
                             params_.dvl_scale_std, gap_variance(core_.grid_gap_since, fix.t));
    if (core_.grid_gap_since && r.decision != FixDecision::kRejected) core_.grid_gap_since = fix.t;
    record.grid = r.decision;
    record.grid_mahalanobis = r.mahalanobis;
    count(r.decision, c.grid_fixes_accepted, c.grid_fixes_rejected, c.grid_recoveries);
  }
  if (core_.ekf) {
    const FixGate::Result r = core_.ekf->add_fix(
        std::max(fix.t, core_.ekf->filter().initialized() ? core_.ekf->filter().time() : fix.t), z, R, core_.ekf_gate);
    record.ekf = r.decision;
    record.ekf_mahalanobis = r.mahalanobis;
    count(r.decision, c.ekf_fixes_accepted, c.ekf_fixes_rejected, c.ekf_recoveries);
  }
  fix_records_.push_back(record);
}

double StreamingEstimator::gap_variance(const std::optional<double>& since, double t) const {
  if (!since) return 0.0;
  const double tau = std::max(0.0, t - *since);
  return (params_.gap_speed_std * tau) * (params_.gap_speed_std * tau);
}

double StreamingEstimator::gap_variance_now() const {
  const auto last = core_.velocity.last_stamp();
  return last ? gap_variance(core_.velocity.gap_since(), *last) : 0.0;
}

void StreamingEstimator::process(const DvlSample& s) {
  EstimatorCounters& c = core_.counters;
  consume_until(s.t);
  const HeadingBuffer::Heading heading = core_.headings.at(s.t);
  switch (heading.status) {
    case HeadingBuffer::Heading::Status::kOk:
      break;
    case HeadingBuffer::Heading::Status::kNoSampleBefore:
      ++c.dvl_before_heading;
      return;
    case HeadingBuffer::Heading::Status::kTooLate:
      ++c.dvl_out_of_order;
      return;  // came too late to be used
    default:
      ++c.dvl_no_heading;
      return;
  }
  ++c.dvl_processed;
  const Eigen::Matrix2d cov2 = horizontal_dvl_covariance(s.cov);
  if (core_.ekf && !core_.ekf->started()) {
    core_.ekf->start(s.t, core_.grid.position(), heading.yaw);
    const ImuSample* lower = core_.headings.lower();
    if (lower && lower->t == s.t && !core_.ekf->add_heading(*lower)) ++c.ekf_rejected;
  }
  if (!s.valid) ++c.dvl_invalid;

  // Into the level frame with roll and pitch where they are known (attitude.hpp).
  const LevelVelocity level = to_level_frame(s.v_body, s.cov, cov2, heading.roll, heading.pitch,
                                             params_.attitude == EstimatorParams::Attitude::kAuto);
  std::optional<BodyVelocity> velocity;
  if (s.valid) {
    velocity = BodyVelocity{level.horizontal, level.horizontal_cov};
    ++c.dvl_integrated;
    core_.vertical.set_velocity(s.t, level.vertical, level.vertical_var);
  } else {
    core_.vertical.predict(s.t);
  }
  const VelocityIntegrator::Step step = core_.velocity.advance(s.t, heading.yaw, velocity);
  double interval_dt = 0.0;
  Eigen::Vector2d interval_velocity = Eigen::Vector2d::Zero();
  const double heading_var = std::isfinite(heading.lower_yaw_var) && heading.lower_yaw_var > 0.0
                                 ? heading.lower_yaw_var
                                 : params_.default_yaw_std * params_.default_yaw_std;
  if (step.interval) {
    const VelocityInterval& iv = *step.interval;
    core_.grid.apply(iv, heading_var);
    if (core_.fusion) core_.fusion->apply(iv, heading_var, core_.grid);
    core_.dr_xy += iv.dt * iv.v_world;
    core_.dr_cov.add(iv, heading_var);
    core_.velocity_world = iv.v_world;
    core_.last_interval_end = s.t;
    interval_dt = iv.dt;
    interval_velocity = iv.v_world;
  }
  if (step.gap_started) {
    ++c.dvl_gaps;
    core_.grid_gap_since = core_.fusion_gap_since = *step.gap_started;
    core_.dr_cov.end_sample();
    core_.grid.covariance_model().end_sample();
    core_.velocity_world.setZero();
    if (core_.fusion) core_.fusion->stop();
  }
  if (step.gap_ended) {
    // The unknown motion of the gap stays in every covariance.
    core_.dr_cov.add_unknown_motion(gap_variance(step.gap_ended->last_valid_t + params_.max_gap_s, s.t));
    core_.grid.covariance_model().add_unknown_motion(gap_variance(core_.grid_gap_since, s.t));
    if (core_.fusion) core_.fusion->add_unknown_motion(gap_variance(core_.fusion_gap_since, s.t));
    core_.grid_gap_since.reset();
    core_.fusion_gap_since.reset();
    core_.gaps.push_back(*step.gap_ended);
    core_.last_interval_end = s.t;
  }
  if (core_.ekf) {
    if (!core_.ekf->reach(s.t)) ++c.ekf_rejected;
    if (s.valid && !core_.ekf->add_velocity(s.t, level.horizontal, level.horizontal_cov, heading.yaw, heading_var))
      ++c.ekf_rejected;
  }

  EstimateOutput out;
  out.t = s.t;
  out.valid = s.valid;
  out.heading = heading.yaw;
  out.heading_var = heading_var;
  out.v_body = s.v_body;
  out.dvl_cov = s.cov;
  out.grid_xy = core_.grid.position();
  out.dr_xy = core_.dr_xy;
  out.in_gap = core_.velocity.gap_since().has_value();
  out.grid_cov = position_covariance();
  out.dr_cov = dead_reckoning_covariance();
  if (core_.ekf) {
    out.has_ekf = true;
    out.ekf_state = core_.ekf->state();
    out.ekf_cov = core_.ekf->covariance_at(s.t);
  }
  if (core_.fusion) {
    core_.fusion->stamp_history(s.t);  // the interval and the gap's end of this sample
    const GridKalmanFusion& f = *core_.fusion;
    out.has_fusion = true;
    out.fusion_xy = f.position(core_.grid);
    out.fusion_cov = f.position_covariance() + Eigen::Matrix2d::Identity() * gap_variance(core_.fusion_gap_since, s.t);
    out.heading_offset = f.heading_offset();
    out.heading_offset_var = f.heading_offset_var();
    out.dvl_scale = f.dvl_scale();
    out.dvl_scale_var = f.dvl_scale_var();
  }
  out.z = core_.vertical.z();
  out.z_var = core_.vertical.variance();
  out.revision = revision_;
  out.phase_residual = core_.grid.phase_residual();
  out.interval_dt = interval_dt;
  out.interval_velocity = interval_velocity;
  if (!params_.record_cells.empty()) {
    const ModuleSet& modules = core_.grid.modules();
    out.cell_activity.resize(static_cast<Eigen::Index>(params_.record_cells.size()));
    for (std::size_t i = 0; i < params_.record_cells.size(); ++i) {
      int cell = params_.record_cells[i], m = 0;  // flat over the modules, one after the other
      while (cell >= modules.module(m).network()->size()) cell -= modules.module(m).network()->size(), ++m;
      out.cell_activity[static_cast<Eigen::Index>(i)] = modules.module(m).network()->activity()[cell];
    }
  }
  outputs_.push_back(out);

  // A checkpoint every kCheckpointSpacing s of DVL stamps: a re-run starts at most that much
  // earlier than it must (still exact), and copying the state stays cheap.
  if (keep_history_ && params_.fix_delay_window_s > 0.0 &&
      (checkpoints_.empty() || s.t - checkpoints_.back().t >= kCheckpointSpacing)) {
    checkpoints_.push_back(Checkpoint{s.t, current_input_ + 1, core_});
    // Keep one checkpoint at or before the window's start, so that any fix up to
    // fix_delay_window_s late finds one before it.
    while (checkpoints_.size() > 1 && checkpoints_[1].t <= s.t - params_.fix_delay_window_s) checkpoints_.pop_front();
    const std::size_t keep_from = checkpoints_.front().next_input;
    while (history_base_ < keep_from && !history_.empty()) {
      history_.pop_front();
      ++history_base_;
    }
  }
}

void StreamingEstimator::end_of_input() {
  core_.counters.dvl_no_heading += core_.dvl_queue.clear();
  // Fixes and depth still waiting: decided now (no output follows them).
  consume_until(kInf);
  // A gap still open at the end: recorded up to the last processed sample.
  const VelocityIntegrator& v = core_.velocity;
  if (v.gap_since() && v.last_valid_stamp() && v.last_stamp()) {
    const bool recorded = !core_.gaps.empty() && core_.gaps.back().last_valid_t == *v.last_valid_stamp();
    if (!recorded) core_.gaps.push_back(DvlGap{*v.last_valid_stamp(), *v.last_stamp()});
  }
  checkpoints_.clear();
  history_.clear();
  history_base_ = input_count_;
}

// ----------------------------------------------------------------------------------- outputs

std::vector<EstimateOutput> StreamingEstimator::poll() {
  std::vector<EstimateOutput> out;
  out.swap(outputs_);
  return out;
}

std::vector<FixRecord> StreamingEstimator::poll_fixes() {
  std::vector<FixRecord> out;
  out.swap(fix_records_);
  return out;
}

std::vector<EstimateOutput> StreamingEstimator::flush() {
  end_of_input();
  return poll();
}

Eigen::Matrix2d StreamingEstimator::position_covariance() const {
  const auto last = core_.velocity.last_stamp();
  return core_.grid.covariance(params_.heading_bias_std, params_.dvl_scale_std) +
         Eigen::Matrix2d::Identity() * (last ? gap_variance(core_.grid_gap_since, *last) : 0.0);
}

Eigen::Matrix2d StreamingEstimator::dead_reckoning_covariance() const {
  return core_.dr_cov.covariance(params_.heading_bias_std, params_.dvl_scale_std) +
         Eigen::Matrix2d::Identity() * gap_variance_now();
}

Eigen::MatrixXd StreamingEstimator::activity_grid(int module) const {
  if (module < 0 || module >= core_.grid.modules().size())
    throw std::invalid_argument("activity_grid: module " + std::to_string(module) + " is outside [0, " +
                                std::to_string(core_.grid.modules().size()) + ")");
  const GridCellNetwork& net = *core_.grid.modules().module(module).network();
  const int nx = net.params().nx, ny = net.params().ny;
  const Eigen::VectorXd& a = net.activity();
  Eigen::MatrixXd grid(ny, nx);
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) grid(iy, ix) = a[iy * nx + ix];
  return grid;
}

// --------------------------------------------------------------------------------------- batch

namespace {
// NaN stamps sort last (as NumPy's sort); they are rejected when fed, so their place is moot.
bool stamp_less(double a, double b) { return a < b || (std::isnan(b) && !std::isnan(a)); }

struct Event {
  double t;
  int kind;  // 0 attitude, 1 depth, 2 fix, 3 DVL: this order on equal stamps
  Eigen::Index index;
};
}  // namespace

std::vector<EstimateOutput> StreamingEstimator::run(const ImuSeries& imu, const DvlSeries& dvl,
                                                    const std::vector<PositionFix>& fixes,
                                                    const std::vector<DepthSample>& depth,
                                                    const std::vector<double>& snapshot_times,
                                                    std::vector<ActivitySnapshot>* snapshots, bool flush_at_end,
                                                    std::vector<FixRecord>* fix_records) {
  const Eigen::Index m = imu.t.size(), n = dvl.t.size();
  auto same_length = [](const char* name, Eigen::Index got, Eigen::Index want, const char* like) {
    if (got != want)
      throw std::invalid_argument(std::string(name) + " has " + std::to_string(got) + " rows but " + like + " has " +
                                  std::to_string(want));
  };
  same_length("imu yaw", imu.yaw.size(), m, "imu t");
  same_length("imu yaw_rate", imu.yaw_rate.size(), m, "imu t");
  same_length("imu yaw_var", imu.yaw_var.size(), m, "imu t");
  same_length("imu yaw_rate_var", imu.yaw_rate_var.size(), m, "imu t");
  const bool has_roll = imu.roll.size() > 0, has_pitch = imu.pitch.size() > 0;
  if (has_roll) same_length("imu roll", imu.roll.size(), m, "imu t");
  if (has_pitch) same_length("imu pitch", imu.pitch.size(), m, "imu t");
  same_length("dvl v_body", dvl.v_body.rows(), n, "dvl t");
  same_length("dvl valid", dvl.valid.size(), n, "dvl t");
  same_length("dvl cov", dvl.cov.rows(), n, "dvl t");

  // Merge by stamp (a stable sort keeps each series' own order on equal stamps).
  std::vector<Event> events;
  events.reserve(static_cast<std::size_t>(m + n) + fixes.size() + depth.size());
  for (Eigen::Index i = 0; i < m; ++i) events.push_back({imu.t[i], 0, i});
  for (std::size_t i = 0; i < depth.size(); ++i) events.push_back({depth[i].t, 1, static_cast<Eigen::Index>(i)});
  for (std::size_t i = 0; i < fixes.size(); ++i) events.push_back({fixes[i].t, 2, static_cast<Eigen::Index>(i)});
  for (Eigen::Index j = 0; j < n; ++j) events.push_back({dvl.t[j], 3, j});
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
    if (stamp_less(a.t, b.t)) return true;
    if (stamp_less(b.t, a.t)) return false;
    return a.kind < b.kind;
  });

  const bool kept = keep_history_;
  keep_history_ = false;  // in stamp order nothing comes late: no checkpoints needed
  const std::size_t first_new = outputs_.size(), first_record = fix_records_.size();
  std::size_t next_snapshot = 0;
  try {
    for (const Event& e : events) {
      const std::size_t before = outputs_.size();
      switch (e.kind) {
        case 0: {
          ImuSample s;
          s.t = imu.t[e.index];
          s.yaw = imu.yaw[e.index];
          s.yaw_rate = imu.yaw_rate[e.index];
          s.yaw_var = imu.yaw_var[e.index];
          s.yaw_rate_var = imu.yaw_rate_var[e.index];
          if (has_roll) s.roll = imu.roll[e.index];
          if (has_pitch) s.pitch = imu.pitch[e.index];
          feed(s);
          break;
        }
        case 1:
          feed(depth[static_cast<std::size_t>(e.index)]);
          break;
        case 2:
          feed(fixes[static_cast<std::size_t>(e.index)]);
          break;
        default: {
          DvlSample s;
          s.t = dvl.t[e.index];
          s.v_body = dvl.v_body.row(e.index).transpose();
          s.valid = dvl.valid[e.index] != 0;
          s.cov = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(dvl.cov.row(e.index).data());
          feed(s);
        }
      }
      if (snapshots && outputs_.size() > before) {
        const double t_out = outputs_.back().t;
        while (next_snapshot < snapshot_times.size() && t_out >= snapshot_times[next_snapshot]) {
          snapshots->push_back({t_out, activity_grid()});
          ++next_snapshot;
        }
      }
    }
    if (flush_at_end) end_of_input();
  } catch (...) {
    keep_history_ = kept;
    throw;
  }
  keep_history_ = kept;
  std::vector<EstimateOutput> produced(outputs_.begin() + static_cast<std::ptrdiff_t>(first_new), outputs_.end());
  outputs_.resize(first_new);
  if (fix_records) {
    fix_records->assign(fix_records_.begin() + static_cast<std::ptrdiff_t>(first_record), fix_records_.end());
    fix_records_.resize(first_record);
  }
  return produced;
}

}  // namespace gridnav
