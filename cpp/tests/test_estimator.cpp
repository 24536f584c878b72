// Tests of the streaming estimator's parts (heading buffer, DVL queue, velocity integrator,
// dead-reckoning covariance, EKF feed) and of their composition.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "gridnav/estimator/dead_reckoning_covariance.hpp"
#include "gridnav/estimator/dvl_queue.hpp"
#include "gridnav/estimator/ekf_feed.hpp"
#include "gridnav/estimator/heading_buffer.hpp"
#include "gridnav/estimator/streaming_estimator.hpp"
#include "gridnav/estimator/velocity_integrator.hpp"

namespace {

using gridnav::BodyVelocity;
using gridnav::DeadReckoningCovariance;
using gridnav::DvlQueue;
using gridnav::DvlSample;
using gridnav::EstimateOutput;
using gridnav::EstimatorParams;
using gridnav::HeadingBuffer;
using gridnav::ImuSample;
using gridnav::kPi;
using gridnav::StreamingEstimator;
using gridnav::VelocityIntegrator;
using gridnav::VelocityInterval;

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

ImuSample imu(double t, double yaw, double yaw_var = gridnav::kNotReported) {
  ImuSample s;
  s.t = t;
  s.yaw = yaw;
  s.yaw_var = yaw_var;
  return s;
}

DvlSample dvl(double t, double u, double v = 0.0, bool valid = true) {
  DvlSample s;
  s.t = t;
  s.v_body = Eigen::Vector3d(u, v, 0.0);
  s.valid = valid;
  s.cov = Eigen::Matrix3d::Identity() * 1e-4;
  return s;
}

// ------------------------------------------------------------------------------ HeadingBuffer

TEST(HeadingBuffer, InterpolatesOnTheCircleTheShortWay) {
  HeadingBuffer buffer(0.5);
  buffer.add(imu(0.0, kPi - 0.1), kNegInf);
  buffer.add(imu(0.2, -kPi + 0.1), kNegInf);  // 0.2 rad further, across the wrap
  buffer.consume_until(0.1, [](const ImuSample&) {});
  const auto h = buffer.at(0.1);
  ASSERT_EQ(h.status, HeadingBuffer::Heading::Status::kOk);
  EXPECT_NEAR(std::abs(h.yaw), kPi, 1e-12);  // halfway is pi, not 0
  const auto quarter = buffer.at(0.05);
  EXPECT_NEAR(quarter.yaw, kPi - 0.05, 1e-12);
}

TEST(HeadingBuffer, StatusTellsWhyThereIsNoHeading) {
  HeadingBuffer buffer(0.5);
  EXPECT_EQ(buffer.at(1.0).status, HeadingBuffer::Heading::Status::kNoSampleBefore);
  buffer.add(imu(1.0, 0.0), kNegInf);
  buffer.consume_until(1.0, [](const ImuSample&) {});
  EXPECT_EQ(buffer.at(1.0).status, HeadingBuffer::Heading::Status::kOk);  // exact stamp
  EXPECT_EQ(buffer.at(1.2).status, HeadingBuffer::Heading::Status::kNoSampleAfter);
  buffer.add(imu(2.0, 0.0), kNegInf);  // 1 s gap > max_imu_gap_s
  EXPECT_EQ(buffer.at(1.5).status, HeadingBuffer::Heading::Status::kGapTooLong);
}

TEST(HeadingBuffer, NeverExtrapolatesBeforeTheLowerBracket) {
  HeadingBuffer buffer(0.5);
  buffer.add(imu(10.0, 0.0), kNegInf);
  buffer.add(imu(10.1, 0.5), kNegInf);
  buffer.consume_until(10.05, [](const ImuSample&) {});
  EXPECT_EQ(buffer.at(9.0).status, HeadingBuffer::Heading::Status::kTooLate);
  EXPECT_EQ(buffer.at(10.05).status, HeadingBuffer::Heading::Status::kOk);
}

TEST(HeadingBuffer, LateSamplesAreReorderedWhileUsableAndRefusedAfter) {
  HeadingBuffer buffer(0.5);
  EXPECT_EQ(buffer.add(imu(0.0, 0.0), kNegInf), HeadingBuffer::AddResult::kAppended);
  EXPECT_EQ(buffer.add(imu(0.2, 0.2), kNegInf), HeadingBuffer::AddResult::kAppended);
  EXPECT_EQ(buffer.add(imu(0.1, 0.1), kNegInf), HeadingBuffer::AddResult::kReordered);
  EXPECT_EQ(buffer.add(imu(0.1, 0.1), kNegInf), HeadingBuffer::AddResult::kOutOfOrder);  // repeated stamp
  std::vector<double> order;
  buffer.consume_until(0.15, [&](const ImuSample& s) { order.push_back(s.t); });
  EXPECT_EQ(order, (std::vector<double>{0.0, 0.1}));
  // 0.05 lies before the lower bracket 0.1: refused.  0.12 and 0.18 lie after it, but a DVL
  // stamp after them was processed already: refused too.  After the processed stamp: usable.
  EXPECT_EQ(buffer.add(imu(0.05, 0.0), kNegInf), HeadingBuffer::AddResult::kOutOfOrder);
  EXPECT_EQ(buffer.add(imu(0.12, 0.0), 0.15), HeadingBuffer::AddResult::kOutOfOrder);
  EXPECT_EQ(buffer.add(imu(0.18, 0.18), 0.19), HeadingBuffer::AddResult::kOutOfOrder);
  EXPECT_EQ(buffer.add(imu(0.18, 0.18), 0.15), HeadingBuffer::AddResult::kReordered);
  EXPECT_DOUBLE_EQ(buffer.newest_stamp(), 0.2);
}

// ------------------------------------------------------------------------------------ DvlQueue

TEST(DvlQueue, DropsOnlySamplesWaitingLongerThanTheLatencyBound) {
  DvlQueue queue;
  for (double t : {1.0, 1.1, 1.2, 1.3}) queue.add(dvl(t, 0.1), kNegInf);
  EXPECT_EQ(queue.drop_stale(0.5, 0.0), 0u);  // newest 1.3: nothing older than 0.8
  queue.add(dvl(1.65, 0.1), kNegInf);
  EXPECT_EQ(queue.drop_stale(0.5, 0.0), 2u);  // 1.0 and 1.1 < 1.15 and still without heading
  EXPECT_EQ(queue.size(), 3u);
  queue.add(dvl(2.0, 0.1), kNegInf);
  EXPECT_EQ(queue.drop_stale(0.5, 1.25), 0u);  // 1.2 < 1.5 but its heading has come: kept
  EXPECT_TRUE(queue.front_ready(1.25));
  EXPECT_DOUBLE_EQ(queue.pop_front().t, 1.2);
  EXPECT_FALSE(queue.front_ready(1.25));
}

TEST(DvlQueue, KeepsStampOrderAndRefusesWhatIsTooLate) {
  DvlQueue queue;
  queue.add(dvl(1.0, 0.1), kNegInf);
  queue.add(dvl(1.2, 0.1), kNegInf);
  EXPECT_EQ(queue.add(dvl(1.1, 0.1), kNegInf), DvlQueue::AddResult::kReordered);
  EXPECT_EQ(queue.add(dvl(1.1, 0.1), kNegInf), DvlQueue::AddResult::kOutOfOrder);
  EXPECT_EQ(queue.add(dvl(0.9, 0.1), 0.95), DvlQueue::AddResult::kOutOfOrder);  // older than processed
  std::vector<double> order;
  while (queue.size()) order.push_back(queue.pop_front().t);
  EXPECT_EQ(order, (std::vector<double>{1.0, 1.1, 1.2}));
  EXPECT_EQ(queue.add(dvl(1.15, 0.1), 1.2), DvlQueue::AddResult::kOutOfOrder);
}

// -------------------------------------------------------------------------- VelocityIntegrator

BodyVelocity body(double u, double v = 0.0) {
  return BodyVelocity{Eigen::Vector2d(u, v), Eigen::Matrix2d::Identity() * 1e-4};
}

TEST(VelocityIntegrator, TrapezoidBetweenTwoHeadings) {
  VelocityIntegrator vi(5.0);
  EXPECT_FALSE(vi.advance(0.0, 0.0, body(1.0)).interval);
  const auto step = vi.advance(2.0, kPi / 2, body(3.0));
  ASSERT_TRUE(step.interval);
  // 1/2 (R(0) (1, 0) + R(pi/2) (3, 0)) = (0.5, 1.5)
  EXPECT_NEAR(step.interval->v_world.x(), 0.5, 1e-15);
  EXPECT_NEAR(step.interval->v_world.y(), 1.5, 1e-15);
  EXPECT_DOUBLE_EQ(step.interval->dt, 2.0);
  EXPECT_FALSE(step.gap_started);
  EXPECT_FALSE(step.gap_ended);
}

TEST(VelocityIntegrator, HoldsTheLastValidVelocityOverInvalidPingsUpToMaxGap) {
  VelocityIntegrator vi(1.0);
  vi.advance(0.0, 0.0, body(0.5));
  const auto held = vi.advance(0.4, 0.0, std::nullopt);
  ASSERT_TRUE(held.interval);
  EXPECT_EQ(held.interval->kind, VelocityInterval::Kind::kHeld);
  EXPECT_DOUBLE_EQ(held.interval->v_world.x(), 0.5);  // never the invalid ping's velocity
  EXPECT_TRUE(vi.advance(0.75, 0.0, std::nullopt).interval);
  // The hold ends 1 s after the last valid sample: integrated up to 1.0 s, then a gap begins.
  const auto expired = vi.advance(1.25, 0.0, std::nullopt);
  ASSERT_TRUE(expired.interval);
  EXPECT_EQ(expired.interval->kind, VelocityInterval::Kind::kHeldUntilGap);
  EXPECT_DOUBLE_EQ(expired.interval->dt, 0.25);
  ASSERT_TRUE(expired.gap_started);
  EXPECT_DOUBLE_EQ(*expired.gap_started, 1.0);
  EXPECT_DOUBLE_EQ(*vi.gap_since(), 1.0);
  const auto inside = vi.advance(1.5, 0.0, std::nullopt);  // in the gap: nothing, reported once
  EXPECT_FALSE(inside.interval);
  EXPECT_FALSE(inside.gap_started);
  // The next valid sample ends the gap; integration restarts from it (no interval back).
  const auto back = vi.advance(1.75, 0.0, body(0.2));
  EXPECT_FALSE(back.interval);
  ASSERT_TRUE(back.gap_ended);
  EXPECT_DOUBLE_EQ(back.gap_ended->last_valid_t, 0.0);
  EXPECT_DOUBLE_EQ(back.gap_ended->t, 1.75);
  EXPECT_FALSE(vi.gap_since());
  EXPECT_TRUE(vi.advance(2.0, 0.0, body(0.2)).interval);
}

TEST(VelocityIntegrator, MissingSamplesAreHeldLikeInvalidOnes) {
  // A silent interval longer than max_gap_s: the first max_gap_s are held, the rest is a gap,
  // exactly as if invalid pings had filled it.
  VelocityIntegrator silent(1.0), pinged(1.0);
  silent.advance(0.0, 0.0, body(0.5));
  pinged.advance(0.0, 0.0, body(0.5));
  const auto s = silent.advance(3.0, 0.0, body(0.5));
  ASSERT_TRUE(s.interval && s.gap_started && s.gap_ended);
  EXPECT_DOUBLE_EQ(s.interval->dt, 1.0);
  EXPECT_DOUBLE_EQ(*s.gap_started, 1.0);
  double pinged_distance = 0.0;
  for (double t = 0.5; t < 3.0; t += 0.5) {
    const auto p = pinged.advance(t, 0.0, std::nullopt);
    if (p.interval) pinged_distance += p.interval->dt * p.interval->v_world.x();
  }
  EXPECT_DOUBLE_EQ(pinged_distance, s.interval->dt * s.interval->v_world.x());
  EXPECT_TRUE(pinged.advance(3.0, 0.0, body(0.5)).gap_ended);
  const auto next = silent.advance(3.5, 0.0, body(0.5));
  ASSERT_TRUE(next.interval);
  EXPECT_DOUBLE_EQ(next.interval->dt, 0.5);
}

// --------------------------------------------------------------------- DeadReckoningCovariance

// Straight line at constant speed u, constant heading psi, n intervals of dt (n + 1 samples),
// DVL variance s2 per axis, heading variance q: the closed form (docs/model.md) is
//   P = (n - 1/2) dt^2 s2 I + n (u dt)^2 q n n^T + sigma_b^2 L^2 n n^T + sigma_s^2 L^2 t t^T,
// with t = (cos psi, sin psi), n = (-sin psi, cos psi) and L = n u dt the path length (the first
// and the last sample each weigh dt/2, the others dt).
TEST(DeadReckoningCovariance, StraightLineMatchesTheClosedForm) {
  const double psi = 0.7, u = 0.8, dt = 0.2, s2 = 4e-4, q = 3e-5, sigma_b = 0.03, sigma_s = 0.01;
  const int n = 250;
  DeadReckoningCovariance model;
  VelocityInterval iv;
  iv.dt = dt;
  iv.cos0 = iv.cos1 = std::cos(psi);
  iv.sin0 = iv.sin1 = std::sin(psi);
  iv.v0_body = iv.v1_body = Eigen::Vector2d(u, 0.0);
  iv.cov0 = iv.cov1 = Eigen::Matrix2d::Identity() * s2;
  iv.v_world = u * Eigen::Vector2d(std::cos(psi), std::sin(psi));
  for (int k = 0; k < n; ++k) model.add(iv, q);
  const Eigen::Vector2d along(std::cos(psi), std::sin(psi)), across(-std::sin(psi), std::cos(psi));
  const double L = n * u * dt;
  const Eigen::Matrix2d expected = (n - 0.5) * dt * dt * s2 * Eigen::Matrix2d::Identity() +
                                   n * (u * dt) * (u * dt) * q * across * across.transpose() +
                                   sigma_b * sigma_b * L * L * across * across.transpose() +
                                   sigma_s * sigma_s * L * L * along * along.transpose();
  const Eigen::Matrix2d got = model.covariance(sigma_b, sigma_s);
  EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
  // Along the track only the white DVL noise and the scale error; across it the heading terms.
  EXPECT_NEAR(along.dot(got * along), (n - 0.5) * dt * dt * s2 + sigma_s * sigma_s * L * L, 1e-12);
  EXPECT_NEAR(across.dot(got * across), (n - 0.5) * dt * dt * s2 + n * dt * dt * u * u * q + sigma_b * sigma_b * L * L,
              1e-12);
}

TEST(DeadReckoningCovariance, AHeldVelocityErrorAddsUpCoherently) {
  // One valid sample, then k invalid pings it is held over: its error moves the position by
  // (dt/2 + k dt) e, so the variance is (dt/2 + k dt)^2 s2, not a sum of k independent terms.
  const double dt = 0.1, s2 = 1e-4;
  const int k = 20;
  DeadReckoningCovariance model;
  VelocityInterval first;  // the interval ending at the valid sample (from an earlier one)
  first.dt = dt;
  first.cov0 = first.cov1 = Eigen::Matrix2d::Identity() * s2;
  model.add(first, 1e-30);
  const double before = model.white()(0, 0);
  VelocityInterval held = first;
  held.kind = VelocityInterval::Kind::kHeld;
  for (int i = 0; i < k; ++i) model.add(held, 1e-30);
  const double expected = (0.5 * dt) * (0.5 * dt) * s2 + (0.5 * dt + k * dt) * (0.5 * dt + k * dt) * s2;
  EXPECT_NEAR(model.white()(0, 0), expected, 1e-15);
  EXPECT_GT(model.white()(0, 0) - before, 20.0 * (k * dt * dt * s2));
  // A gap's unknown motion adds on both axes and stays.
  model.end_sample();
  model.add_unknown_motion(4.0);
  EXPECT_NEAR(model.white()(1, 1) - model.white()(0, 0) + expected, expected, 1e-12);
  EXPECT_NEAR(model.white()(0, 0), expected + 4.0, 1e-12);
}

// ------------------------------------------------------------------------------------ EkfFeed

TEST(EkfFeed, FeedsHeadingsFromItsStartWithDefaultVariances) {
  const double yaw_std = 0.02, rate_std = 0.01;
  gridnav::EkfFeed feed(gridnav::EkfParams(), yaw_std, rate_std, true, 5.0, 0.5);  // max_gap_s, gap_speed_std
  EXPECT_TRUE(feed.add_heading(imu(0.5, 0.3)));                                    // before start: ignored
  EXPECT_FALSE(feed.started());
  feed.start(1.0, Eigen::Vector2d(2.0, 3.0), 0.1);
  ImuSample s = imu(1.2, 0.15);
  s.yaw_rate = 0.05;  // no variances reported: the defaults are used
  ASSERT_TRUE(feed.add_heading(s));
  gridnav::Ekf direct;
  gridnav::Vector6d x0;
  x0 << 2.0, 3.0, 0.1, 0.0, 0.0, 0.0;
  direct.reset(1.0, x0);
  direct.update_yaw(1.2, 0.15, yaw_std * yaw_std);
  direct.update_yaw_rate(1.2, 0.05, rate_std * rate_std);
  EXPECT_EQ(feed.filter().state(), direct.state());
  EXPECT_EQ(feed.filter().covariance(), direct.covariance());
  EXPECT_TRUE(feed.add_heading(imu(1.1, 0.9)));  // older than the filter: ignored
  EXPECT_EQ(feed.filter().state(), direct.state());
  // A refused update (a negative variance) is reported, and leaves the filter as it was.
  EXPECT_FALSE(feed.add_velocity(1.3, Eigen::Vector2d(0.1, 0.0), -Eigen::Matrix2d::Identity(), 0.15, 1e-4));
  EXPECT_EQ(feed.filter().state(), direct.state());
}

// -------------------------------------------------------------------------- StreamingEstimator

EstimatorParams small_params(bool ekf = true) {
  EstimatorParams p;
  p.network.nx = 16;
  p.network.ny = 16;
  p.integrator.settle_steps = 200;
  p.ekf = ekf;
  return p;
}

// A straight run east at 0.3 m/s: DVL at 10 Hz, heading at 50 Hz, heading 0.
struct Recording {
  std::vector<ImuSample> imu;
  std::vector<DvlSample> dvl;
};
Recording straight_run(double seconds) {
  Recording r;
  for (int k = 0; k <= static_cast<int>(seconds * 50); ++k) r.imu.push_back(imu(k * 0.02, 0.0));
  for (int k = 1; k < static_cast<int>(seconds * 10); ++k) r.dvl.push_back(dvl(k * 0.1 + 0.005, 0.3));
  return r;
}

std::vector<EstimateOutput> feed_in_stamp_order(StreamingEstimator& est, const Recording& r, double imu_delay = 0.0) {
  // Arrival order: by arrival time (IMU delivered imu_delay late), DVL first on ties.
  struct Arrival {
    double at;
    int kind;
    std::size_t i;
  };
  std::vector<Arrival> arrivals;
  for (std::size_t i = 0; i < r.imu.size(); ++i) arrivals.push_back({r.imu[i].t + imu_delay, 1, i});
  for (std::size_t i = 0; i < r.dvl.size(); ++i) arrivals.push_back({r.dvl[i].t, 0, i});
  std::stable_sort(arrivals.begin(), arrivals.end(),
                   [](const Arrival& a, const Arrival& b) { return a.at < b.at || (a.at == b.at && a.kind < b.kind); });
  std::vector<EstimateOutput> out;
  for (const Arrival& a : arrivals) {
    if (a.kind == 1)
      est.add_imu(r.imu[a.i]);
    else
      est.add_dvl(r.dvl[a.i]);
    for (auto& o : est.poll()) out.push_back(o);
  }
  for (auto& o : est.flush()) out.push_back(o);
  return out;
}

TEST(StreamingEstimator, OneOutputPerProcessedSampleAndTheRightPath) {
  const Recording r = straight_run(10.0);
  StreamingEstimator est(small_params());
  const auto out = feed_in_stamp_order(est, r);
  ASSERT_EQ(out.size(), r.dvl.size());
  EXPECT_EQ(est.counters().dvl_processed, r.dvl.size());
  const double distance = 0.3 * (out.back().t - out.front().t);
  EXPECT_NEAR(out.back().dr_xy.x(), distance, 1e-9);
  EXPECT_NEAR(out.back().grid_xy.x(), distance, 2e-3 * distance);
  EXPECT_NEAR(out.back().ekf_state(gridnav::kEkfX), distance, 0.05 * distance);
  EXPECT_TRUE(out.back().has_ekf);
  EXPECT_GT(out.back().grid_cov(1, 1), out.back().grid_cov(0, 0));  // heading error: across track
}

TEST(StreamingEstimator, OutputsDoNotDependOnHowTheStreamsInterleave) {
  const Recording r = straight_run(5.0);
  StreamingEstimator a(small_params()), b(small_params());
  const auto in_order = feed_in_stamp_order(a, r);
  const auto delayed = feed_in_stamp_order(b, r, 0.3);  // heading 0.3 s late, under max_latency_s
  ASSERT_EQ(in_order.size(), delayed.size());
  for (std::size_t i = 0; i < in_order.size(); ++i) {
    EXPECT_EQ(in_order[i].grid_xy, delayed[i].grid_xy);
    EXPECT_EQ(in_order[i].ekf_state, delayed[i].ekf_state);
  }
}

TEST(StreamingEstimator, BatchEqualsPerMessage) {
  const Recording r = straight_run(5.0);
  StreamingEstimator per_message(small_params()), batch(small_params());
  const auto want = feed_in_stamp_order(per_message, r);
  const Eigen::Index m = static_cast<Eigen::Index>(r.imu.size()), n = static_cast<Eigen::Index>(r.dvl.size());
  Eigen::VectorXd it(m), iy(m), nan = Eigen::VectorXd::Constant(m, gridnav::kNotReported), dt(n);
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> v(n, 3);
  Eigen::Matrix<std::uint8_t, Eigen::Dynamic, 1> valid(n);
  Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor> cov(n, 9);
  for (Eigen::Index i = 0; i < m; ++i) {
    it[i] = r.imu[i].t;
    iy[i] = r.imu[i].yaw;
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    dt[j] = r.dvl[j].t;
    v.row(j) = r.dvl[j].v_body.transpose();
    valid[j] = 1;
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(cov.row(j).data()) = r.dvl[j].cov;
  }
  std::vector<gridnav::ActivitySnapshot> snapshots;
  const Eigen::VectorXd none;
  const auto got = batch.run(gridnav::ImuSeries{it, iy, nan, nan, nan, none, none},
                             gridnav::DvlSeries{dt, v, valid, cov}, {}, {}, {1.0, 1.0, 3.0, 100.0}, &snapshots);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].t, want[i].t);
    EXPECT_EQ(got[i].grid_xy, want[i].grid_xy);
    EXPECT_EQ(got[i].ekf_cov, want[i].ekf_cov);
  }
  ASSERT_EQ(snapshots.size(), 3u);  // two at the first output after 1 s, one after 3 s, none after 100 s
  EXPECT_EQ(snapshots[0].t, snapshots[1].t);
  EXPECT_GE(snapshots[2].t, 3.0);
  EXPECT_NEAR(snapshots[2].activity.sum(), 1.0, 1e-9);
  EXPECT_TRUE(batch.poll().empty());
}

TEST(StreamingEstimator, InvalidAndImplausibleSamplesAreCountedNotIntegrated) {
  Recording r = straight_run(5.0);
  r.dvl[10].valid = false;
  r.dvl[10].v_body.x() = 50.0;  // garbage an invalid ping may carry
  r.dvl[20].v_body.x() = 9.0;   // implausible: above max_speed_mps
  r.dvl[30].v_body.y() = std::numeric_limits<double>::quiet_NaN();
  StreamingEstimator est(small_params(false));
  const auto out = feed_in_stamp_order(est, r);
  ASSERT_EQ(out.size(), r.dvl.size());
  EXPECT_EQ(est.counters().dvl_invalid, 3u);
  EXPECT_EQ(est.counters().dvl_implausible, 1u);
  EXPECT_EQ(est.counters().nonfinite_rejected, 1u);
  EXPECT_FALSE(out[20].valid);
  const double distance = 0.3 * (out.back().t - out.front().t);  // held velocity: still 0.3 m/s
  EXPECT_NEAR(out.back().dr_xy.x(), distance, 1e-9);
  EXPECT_FALSE(out.back().has_ekf);
}

TEST(StreamingEstimator, DvlWithoutHeadingIsDroppedAfterTheLatencyBound) {
  StreamingEstimator est(small_params());
  est.add_imu(imu(0.0, 0.0));
  // The IMU stalls after t = 0; DVL at 0.125 ... 1.25 s (exact binary fractions).
  for (int k = 1; k <= 10; ++k) est.add_dvl(dvl(k * 0.125, 0.3));
  // Newest 1.25 s: the samples older than 0.75 s (0.125 ... 0.625) waited too long; 0.75 did not.
  EXPECT_EQ(est.counters().dvl_no_heading, 5u);
  EXPECT_EQ(est.pending_count(), 5u);
  EXPECT_EQ(est.counters().dvl_processed, 0u);
  est.flush();
  EXPECT_EQ(est.counters().dvl_no_heading, 10u);
}

TEST(StreamingEstimator, AllThreeHoldTheirPositionOverAGapAndTheirCovariancesGrow) {
  // 10 s of 0.3 m/s east, then 60 s of invalid pings (the DVL lost bottom lock), then valid again.
  Recording r = straight_run(100.0);
  for (auto& d : r.dvl)
    if (d.t > 10.0 && d.t < 70.0) d.valid = false;
  EstimatorParams p = small_params();
  StreamingEstimator est(p);
  const auto out = feed_in_stamp_order(est, r);
  ASSERT_EQ(out.size(), r.dvl.size());
  double last_valid = 0.0;
  for (const auto& d : r.dvl)
    if (d.valid && d.t < 20.0) last_valid = d.t;
  const double hold_end = last_valid + p.max_gap_s;
  std::size_t first_gap = 0, last_gap = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const bool expect_gap = out[i].t > hold_end && out[i].t < 70.0;
    EXPECT_EQ(out[i].in_gap, expect_gap) << out[i].t;
    if (expect_gap && !first_gap) first_gap = i;
    if (expect_gap) last_gap = i;
  }
  ASSERT_GT(last_gap, first_gap + 100);
  const EstimateOutput& a = out[first_gap];
  const EstimateOutput& b = out[last_gap];
  // No estimator extrapolates across the gap.
  EXPECT_EQ(a.grid_xy, b.grid_xy);
  EXPECT_EQ(a.dr_xy, b.dr_xy);
  EXPECT_EQ(a.ekf_state.head<2>(), b.ekf_state.head<2>());
  EXPECT_NEAR(b.dr_xy.x(), 0.3 * hold_end, 0.3 * 0.15);  // moved until the hold ended, then held
  EXPECT_NEAR(b.ekf_state(gridnav::kEkfX), b.dr_xy.x(), 0.1);
  // Every published covariance grows by (gap_speed_std tau)^2, the same for all.
  const double grow = std::pow(p.gap_speed_std * (b.t - hold_end), 2) - std::pow(p.gap_speed_std * (a.t - hold_end), 2);
  EXPECT_NEAR(b.grid_cov(0, 0) - a.grid_cov(0, 0), grow, 1e-9 * grow);
  EXPECT_NEAR(b.grid_cov(1, 1) - a.grid_cov(1, 1), grow, 1e-9 * grow);
  EXPECT_NEAR(b.ekf_cov(0, 0) - a.ekf_cov(0, 0), grow, 1e-9 * grow);
  // After the gap: moving again at 0.3 m/s, the grown covariance kept.
  const EstimateOutput& end = out.back();
  EXPECT_NEAR(end.dr_xy.x() - b.dr_xy.x(), 0.3 * (end.t - 70.0), 0.05);
  EXPECT_NEAR(end.ekf_state(gridnav::kEkfX) - b.ekf_state(gridnav::kEkfX), 0.3 * (end.t - 70.0), 0.5);
  const double total = std::pow(p.gap_speed_std * (70.005 - hold_end), 2);
  EXPECT_GT(end.grid_cov(0, 0), total);
  EXPECT_GT(end.ekf_cov(0, 0), total);
  EXPECT_NEAR(end.ekf_state(gridnav::kEkfVx), 0.3, 0.02);
  EXPECT_EQ(est.counters().dvl_gaps, 1u);
  ASSERT_EQ(est.gaps().size(), 1u);
  EXPECT_DOUBLE_EQ(est.gaps()[0].last_valid_t, last_valid);
  EXPECT_NEAR(est.gaps()[0].t, 70.005, 1e-9);
}

TEST(StreamingEstimator, ImplausibleFixesAreInvalidAndAnExactOneIsFloored) {
  // docs/model.md, eq. 117: |x| beyond kMaxFixPositionM or a variance beyond its square is
  // refused (counted), a std below kMinFixStdM is floored to it.
  const Recording r = straight_run(5.0);
  StreamingEstimator est(small_params());
  for (const auto& s : r.imu) est.add_imu(s);
  for (std::size_t i = 0; i < r.dvl.size(); ++i) {
    est.add_dvl(r.dvl[i]);
    if (i == 20) {
      gridnav::PositionFix far;
      far.t = r.dvl[i].t;
      far.position = Eigen::Vector3d(1e200, 0.0, std::nan(""));
      far.cov = Eigen::Matrix3d::Identity();
      est.add_fix(far);
      gridnav::PositionFix vague = far;
      vague.position.x() = 0.3 * (far.t - r.dvl.front().t);  // on the dead-reckoned path
      vague.cov = Eigen::Matrix3d::Identity() * 1.7e308;
      est.add_fix(vague);
      gridnav::PositionFix exact = vague;
      exact.cov = Eigen::Matrix3d::Identity() * 1e-30;
      est.add_fix(exact);
    }
  }
  est.flush();
  EXPECT_EQ(est.counters().fixes_invalid, 2u);
  EXPECT_EQ(est.counters().grid_fixes_accepted, 1u);
  const auto records = est.poll_fixes();
  ASSERT_EQ(records.size(), 1u);
  // Right after the exact fix the grid covariance was (1 mm)^2 (plus the growth since), not 1e-30.
  const Eigen::Matrix2d P = est.position_covariance();
  const double half_diff = 0.5 * (P(0, 0) - P(1, 1));
  EXPECT_GT(0.5 * (P(0, 0) + P(1, 1)) - std::sqrt(half_diff * half_diff + P(0, 1) * P(0, 1)), 0.5e-6);
}

TEST(StreamingEstimator, RejectsInvalidParametersByName) {
  EstimatorParams p = small_params();
  p.max_latency_s = 0.1;  // < max_imu_gap_s
  EXPECT_THROW({ StreamingEstimator e(p); }, std::invalid_argument);
  p = small_params();
  p.integrator.alpha = 100.0;  // 100 * 5 m/s * 5 s / 0.1 = 25,000 sub-steps > 10,000
  try {
    StreamingEstimator e(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_gap_s"), std::string::npos) << e.what();
  }
  p = small_params();
  p.default_dvl_std = -1.0;
  try {
    StreamingEstimator e(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("default_dvl_std"), std::string::npos) << e.what();
  }
  p = small_params();
  p.fix_delay_window_s = 1e9;  // upper bounds: memory proportional to the data
  try {
    StreamingEstimator e(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fix_delay_window_s must be in [0, 60]"), std::string::npos) << e.what();
  }
}

}  // namespace
