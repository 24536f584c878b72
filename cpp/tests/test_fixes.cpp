// Absolute information: the fix gate, place-cell recalibration, the EKF's pose input, the
// grid-Kalman fusion, attitude, the vertical channel, and late fixes re-run to their time.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <random>
#include <vector>

#include "gridnav/decoder.hpp"
#include "gridnav/estimator/attitude.hpp"
#include "gridnav/estimator/fix_gate.hpp"
#include "gridnav/estimator/grid_cell_estimate.hpp"
#include "gridnav/estimator/grid_kalman_fusion.hpp"
#include "gridnav/estimator/procrustes.hpp"
#include "gridnav/estimator/streaming_estimator.hpp"
#include "gridnav/estimator/vertical_channel.hpp"

namespace {

using gridnav::FixDecision;
using gridnav::FixGate;
using gridnav::kPi;

const Eigen::Matrix2d kR = Eigen::Matrix2d::Identity();  // 1 m^2 fixes

// ------------------------------------------------------------------------------------- FixGate

TEST(FixGate, AcceptsInsideTheThresholdAndRejectsOutside) {
  FixGate gate(3.0, 5);
  const Eigen::Matrix2d S = Eigen::Matrix2d::Identity() * 2.0;
  EXPECT_EQ(gate.decide(Eigen::Vector2d(2.0, 2.0), S, kR).decision, FixDecision::kAccepted);  // d = 2
  const auto far = gate.decide(Eigen::Vector2d(5.0, 0.0), S, kR);                             // d = 3.54
  EXPECT_EQ(far.decision, FixDecision::kRejected);
  EXPECT_NEAR(far.mahalanobis, 5.0 / std::sqrt(2.0), 1e-12);
  EXPECT_EQ(gate.consecutive_rejections(), 1);
  gate.decide(Eigen::Vector2d::Zero(), S, kR);
  EXPECT_EQ(gate.consecutive_rejections(), 0);  // an accepted fix ends the run
}

TEST(FixGate, RecoversFromARunOfConsistentRejectionsOnly) {
  const Eigen::Matrix2d S = Eigen::Matrix2d::Identity() * 1.5;
  FixGate drifted(3.717, 5);
  // A drifted estimate: every fix says the same 20 m offset (within its 1 m noise).
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.5);
  FixDecision last = FixDecision::kNotSeen;
  for (int k = 0; k < 5; ++k)
    last = drifted.decide(Eigen::Vector2d(20.0 + noise(rng), -3.0 + noise(rng)), S, kR).decision;
  EXPECT_EQ(last, FixDecision::kRecovered);
  EXPECT_EQ(drifted.consecutive_rejections(), 0);
  // Outliers that scatter are rejected for good.
  FixGate outliers(3.717, 5);
  for (int k = 0; k < 50; ++k) {
    const double angle = 2.4 * k;
    const auto r = outliers.decide(Eigen::Vector2d(25.0 * std::cos(angle), 25.0 * std::sin(angle)), S, kR);
    ASSERT_EQ(r.decision, FixDecision::kRejected) << k;
  }
  EXPECT_LE(outliers.consecutive_rejections(), 5);  // only the last run is kept
  // recovery_count 0: never.
  FixGate never(3.717, 0);
  for (int k = 0; k < 20; ++k)
    ASSERT_EQ(never.decide(Eigen::Vector2d(20.0, 0.0), S, kR).decision, FixDecision::kRejected);
}

// ---------------------------------------------------------------------------------- place cells

gridnav::NetworkParams small_sheet() {
  gridnav::NetworkParams p;
  p.nx = 20;
  p.ny = 20;
  return p;
}

TEST(PlaceCells, AFixAsUncertainAsTheEstimateMovesItHalfwayAndKeepsOneBump) {
  gridnav::IntegratorParams ip;
  gridnav::GridCellEstimate grid(small_sheet(), ip, Eigen::Vector2d(1.0, 2.0), 4.0);  // P = 4 I
  FixGate gate(1e9, 0);
  const Eigen::Vector2d z(1.3, 1.8);  // 0.36 m away: inside one grid period (1 m)
  const Eigen::Vector2d phase_before = grid.integrator().phase();
  const auto r = grid.apply_fix(z, Eigen::Matrix2d::Identity() * 4.0, Eigen::Vector2d::Zero(), gate, 0.0, 0.0);
  ASSERT_EQ(r.decision, FixDecision::kAccepted);
  EXPECT_NEAR(grid.position().x(), 1.15, 1e-12);  // halfway, K = 0.5
  EXPECT_NEAR(grid.position().y(), 1.9, 1e-12);
  EXPECT_NEAR(grid.covariance(0.0, 0.0)(0, 0), 2.0, 1e-12);  // Joseph: (1/2)^2 4 + (1/2)^2 4
  gridnav::BumpDecoder decoder(grid.network().sheet());
  EXPECT_EQ(decoder.bump_count(grid.network().activity()), 1);
  // The bump moved by alpha R_beta of the correction (alpha = 1, beta = 0) on the sheet, to the
  // network's own translation accuracy (~1e-4 sheet units on a 20 x 20 sheet).
  const Eigen::Vector2d moved = gridnav::BumpDecoder::displacement(phase_before, grid.integrator().phase());
  EXPECT_NEAR(moved.x(), 0.15, 5e-4);
  EXPECT_NEAR(moved.y(), -0.1, 5e-4);
}

TEST(PlaceCells, ACorrectionOfManyPeriodsMovesTheReadoutUnwrappedAndTheBumpModuloTheLattice) {
  gridnav::IntegratorParams ip;
  ip.alpha = 2.0;                                                                   // 0.5 m grid spacing
  gridnav::GridCellEstimate grid(small_sheet(), ip, Eigen::Vector2d::Zero(), 1e6);  // knows nothing
  FixGate gate(1e9, 0);
  const Eigen::Vector2d phase_before = grid.integrator().phase();
  const Eigen::Vector2d z(10.3, -7.1);
  grid.apply_fix(z, Eigen::Matrix2d::Identity() * 1e-6, Eigen::Vector2d::Zero(), gate, 0.0, 0.0);
  EXPECT_NEAR(grid.position().x(), 10.3, 1e-5);  // K ~ 1: the readout takes the whole correction
  EXPECT_NEAR(grid.position().y(), -7.1, 1e-5);
  // The bump is where alpha * position says, modulo the lattice.
  const Eigen::Vector2d moved = gridnav::BumpDecoder::displacement(phase_before, grid.integrator().phase());
  const Eigen::Vector2d expected = gridnav::SheetGeometry::nearest_image(2.0 * grid.position());
  EXPECT_LT((moved - expected).norm(), 5e-4);  // the network's translation accuracy
  EXPECT_EQ(gridnav::BumpDecoder(grid.network().sheet()).bump_count(grid.network().activity()), 1);
}

TEST(PlaceCells, ShiftKeepsTheReadoutConsistentForAnyGamma) {
  auto network = std::make_shared<gridnav::GridCellNetwork>(small_sheet());
  gridnav::IntegratorParams ip;
  ip.alpha = 1.0;
  ip.gamma = 2.0;  // the readout doubles sheet displacements
  gridnav::PathIntegrator pi(network, ip);
  pi.shift(Eigen::Vector2d(0.3, 0.0));
  EXPECT_NEAR(pi.position().x(), 0.3, 1e-12);
  // Moving on by a velocity: the readout grows by gamma alpha v dt, from the shifted position.
  pi.update(0.1, 0.0, 1.0);
  EXPECT_NEAR(pi.position().x(), 0.3 + 0.2, 1e-6);
}

// -------------------------------------------------------------------------------- EKF pose input

TEST(EkfPosition, UpdateResetAndHold) {
  gridnav::Ekf ekf;
  gridnav::Vector6d x0;
  x0 << 0.0, 0.0, 0.0, 0.5, 0.0, 0.0;
  ekf.reset(0.0, x0);
  ekf.predict(10.0);  // P grows by Q dt: 0.5 m^2 on x, y
  const double P = ekf.covariance()(0, 0);
  ASSERT_TRUE(ekf.update_position(10.0, Eigen::Vector2d(6.0, 1.0), Eigen::Matrix2d::Identity() * P));
  EXPECT_NEAR(ekf.state()(0), 5.5, 1e-6);  // halfway between 5 and 6 (nearly equal variances)
  ekf.reset_position(Eigen::Vector2d(100.0, -4.0), Eigen::Matrix2d::Identity() * 2.0);
  EXPECT_EQ(ekf.state().head<2>(), Eigen::Vector2d(100.0, -4.0));
  EXPECT_EQ(ekf.covariance()(0, 0), 2.0);
  EXPECT_EQ(ekf.covariance()(0, 3), 0.0);
  ekf.zero_velocity(0.25);
  ekf.predict(20.0);  // holding: no motion, the covariance grows by 0.25 dt^2 (+ Q dt)
  EXPECT_NEAR(ekf.state()(0), 100.0, 1e-12);
  EXPECT_NEAR(ekf.covariance()(0, 0), 2.0 + 0.25 * 100.0 + 0.05 * 10.0, 1e-9);
  gridnav::Ekf gated;
  gridnav::EkfParams params;
  params.position_rejection_threshold = 3.0;
  gated = gridnav::Ekf(params);
  gated.reset(0.0, x0);
  EXPECT_FALSE(gated.update_position(0.0, Eigen::Vector2d(50.0, 0.0), Eigen::Matrix2d::Identity()));
  EXPECT_EQ(gated.rejected_count(gridnav::EkfMeasurementKind::kPosition), 1u);
}

// ------------------------------------------------------------------------------------- attitude

TEST(Attitude, PitchTakesTheForwardVelocityOutOfTheHorizontal) {
  const double pitch = 10.0 * kPi / 180.0;
  const Eigen::Matrix3d C = Eigen::Matrix3d::Identity() * 1e-4;
  const auto level =
      gridnav::to_level_frame(Eigen::Vector3d(1.0, 0.0, 0.0), C, C.topLeftCorner<2, 2>(), 0.0, pitch, true);
  EXPECT_TRUE(level.used_attitude);
  EXPECT_NEAR(level.horizontal.x(), std::cos(pitch), 1e-15);  // FLU: positive pitch is nose down
  EXPECT_NEAR(level.vertical, -std::sin(pitch), 1e-15);
  EXPECT_NEAR(level.horizontal_cov(0, 0), 1e-4, 1e-18);  // an isotropic covariance stays isotropic
  const auto planar =
      gridnav::to_level_frame(Eigen::Vector3d(1.0, 0.0, 0.0), C, C.topLeftCorner<2, 2>(), 0.0, pitch, false);
  EXPECT_FALSE(planar.used_attitude);
  EXPECT_EQ(planar.horizontal.x(), 1.0);  // the yaw-only mode reads 1 / cos(10 deg) = 1.5 % high
  // Roll moves the body's left axis: a sideways velocity gets a vertical part.
  const double roll = 0.2;
  const auto rolled =
      gridnav::to_level_frame(Eigen::Vector3d(0.0, 1.0, 0.0), C, C.topLeftCorner<2, 2>(), roll, 0.0, true);
  EXPECT_NEAR(rolled.horizontal.y(), std::cos(roll), 1e-15);
  EXPECT_NEAR(rolled.vertical, std::sin(roll), 1e-15);
  // Without roll or pitch reported, the body velocity as it is.
  const auto unknown = gridnav::to_level_frame(Eigen::Vector3d(1.0, 0.0, 0.2), C, C.topLeftCorner<2, 2>(), std::nan(""),
                                               std::nan(""), true);
  EXPECT_FALSE(unknown.used_attitude);
  EXPECT_EQ(unknown.vertical, 0.2);
}

// ------------------------------------------------------------------------------ vertical channel

TEST(VerticalChannel, DepthAndVerticalVelocityMakeZ) {
  gridnav::VerticalChannel z(0.0, 5.0, 0.5);
  // Descending at 0.2 m/s for 10 s, no depth yet: integrated.
  for (int k = 0; k <= 100; ++k) z.set_velocity(0.1 * k, -0.2, 1e-4);
  EXPECT_NEAR(z.z(), -2.0, 1e-9);
  // The first depth sample sets z; later ones are filtered with the velocity between them.
  z.add_depth(10.0, 2.5, 1e-4);
  EXPECT_DOUBLE_EQ(z.z(), -2.5);
  z.set_velocity(10.1, -0.2, 1e-4);
  z.add_depth(10.1, 2.52, 1e-4);
  EXPECT_NEAR(z.z(), -2.52, 0.005);
  EXPECT_LT(z.variance(), 1e-4);
  // No velocity for longer than max_gap_s: the vertical motion is unknown and the variance grows.
  const double before = z.variance();
  z.predict(30.0);
  EXPECT_GT(z.variance() - before, (0.5 * 10.0) * (0.5 * 10.0));
}

TEST(VerticalChannel, DepthGateRefusesAnOutlierAndRecoversFromAStep) {
  using gridnav::DepthDecision;
  gridnav::VerticalChannel z(0.0, 5.0, 0.5, 5.0, 3);
  for (int k = 0; k <= 10; ++k) {
    z.set_velocity(0.1 * k, 0.0, 1e-6);
    EXPECT_EQ(z.add_depth(0.1 * k, 10.0, 4e-4), DepthDecision::kAccepted);
  }
  // One sample 4.2e6 m deep (a 1e12 Pa glitch) is refused: z does not move.
  z.set_velocity(1.1, 0.0, 1e-6);
  EXPECT_EQ(z.add_depth(1.1, 4.2e6, 4e-4), DepthDecision::kRejected);
  EXPECT_NEAR(z.z(), -10.0, 1e-9);
  // A good sample after it is accepted and ends the run.
  z.set_velocity(1.2, 0.0, 1e-6);
  EXPECT_EQ(z.add_depth(1.2, 10.0, 4e-4), DepthDecision::kAccepted);
  // The sensor steps 2 m (re-zeroed): three agreeing rejections, then z follows it.
  EXPECT_EQ(z.add_depth(1.3, 12.0, 4e-4), DepthDecision::kRejected);
  EXPECT_EQ(z.add_depth(1.4, 12.01, 4e-4), DepthDecision::kRejected);
  EXPECT_EQ(z.add_depth(1.5, 11.99, 4e-4), DepthDecision::kRecovered);
  EXPECT_DOUBLE_EQ(z.z(), -11.99);
  EXPECT_EQ(z.add_depth(1.6, 12.0, 4e-4), DepthDecision::kAccepted);
  // Scattered outliers never agree: no recovery.
  EXPECT_EQ(z.add_depth(1.7, 100.0, 4e-4), DepthDecision::kRejected);
  EXPECT_EQ(z.add_depth(1.8, -50.0, 4e-4), DepthDecision::kRejected);
  EXPECT_EQ(z.add_depth(1.9, 300.0, 4e-4), DepthDecision::kRejected);
  EXPECT_EQ(z.add_depth(2.0, 7.0, 4e-4), DepthDecision::kRejected);
  EXPECT_NEAR(z.z(), -12.0, 0.01);
}

TEST(VerticalChannel, StreamingEstimatorCountsGatedDepth) {
  gridnav::EstimatorParams p;
  p.fusion = false;
  p.ekf = false;
  gridnav::StreamingEstimator est(p);
  std::vector<gridnav::EstimateOutput> out;
  for (int k = 0; k <= 20; ++k) {
    const double t = 0.1 * k;
    gridnav::ImuSample imu;
    imu.t = t;
    est.add_imu(imu);
    gridnav::DepthSample d;
    d.t = t;
    d.depth = k == 10 ? 4.2e6 : 5.0;
    d.var = 4e-4;
    est.add_depth(d);
    gridnav::DvlSample v;
    v.t = t + 0.01;
    est.add_dvl(v);
    for (auto& o : est.poll()) out.push_back(o);
  }
  for (auto& o : est.flush()) out.push_back(o);
  EXPECT_EQ(est.counters().depth_gated, 1u);
  EXPECT_EQ(est.counters().depth_recoveries, 0u);
  ASSERT_FALSE(out.empty());
  for (const auto& o : out) EXPECT_NEAR(o.z, -5.0, 0.01);
}

// ------------------------------------------------------------------------ fusion and late fixes

// A lawnmower at 0.5 m/s with 60 s legs; the IMU reads the heading 8 deg low, the DVL 1 % slow.
struct Mission {
  std::vector<gridnav::ImuSample> imu;
  std::vector<gridnav::DvlSample> dvl;
  std::vector<gridnav::PositionFix> fixes;
  std::vector<Eigen::Vector2d> truth_at_dvl;
};

Mission lawnmower(double seconds, double fix_period, const std::function<double(double)>& offset_deg_at) {
  Mission m;
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  auto heading = [](double t) {
    const int leg = static_cast<int>(t / 70.0);
    const double into = std::fmod(t, 70.0);
    const double turn = std::clamp((into - 60.0) / 10.0, 0.0, 1.0) * kPi;
    return leg % 2 == 0 ? turn : kPi - turn;
  };
  const double dt = 0.02;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double next_dvl = 0.01, next_fix = fix_period;
  for (double t = 0.0; t < seconds; t += dt) {
    const double psi = heading(t);
    gridnav::ImuSample s;
    s.t = t;
    s.yaw = psi - offset_deg_at(t) * kPi / 180.0;
    m.imu.push_back(s);
    if (t >= next_dvl) {
      gridnav::DvlSample d;
      d.t = t;
      d.v_body = Eigen::Vector3d(0.5 / 1.01 + 0.005 * n(rng), 0.005 * n(rng), 0.0);
      d.cov = Eigen::Matrix3d::Identity() * 2.5e-5;
      m.dvl.push_back(d);
      m.truth_at_dvl.push_back(x);
      next_dvl += 0.2;
    }
    if (t >= next_fix) {
      gridnav::PositionFix f;
      f.t = t;
      f.position = Eigen::Vector3d(x.x() + n(rng), x.y() + n(rng), std::nan(""));
      f.cov = Eigen::Matrix3d::Identity();
      m.fixes.push_back(f);
      next_fix += fix_period;
    }
    x += 0.5 * dt * Eigen::Vector2d(std::cos(psi), std::sin(psi));
  }
  return m;
}

Mission lawnmower(double seconds, double fix_period, double offset_deg) {
  return lawnmower(seconds, fix_period, [offset_deg](double) { return offset_deg; });
}

gridnav::EstimatorParams mission_params() {
  gridnav::EstimatorParams p;
  p.network = small_sheet();
  p.integrator.alpha = 0.1;
  return p;
}

// Feeds per message, each fix arriving `delay` s after its measurement; the last version of every output.
std::map<double, gridnav::EstimateOutput> feed(const Mission& m, double delay, gridnav::EstimatorCounters* counters,
                                               const gridnav::EstimatorParams& params = mission_params()) {
  gridnav::StreamingEstimator est(params);
  struct Event {
    double at;
    int kind;
    std::size_t i;
  };
  std::vector<Event> events;
  for (std::size_t i = 0; i < m.imu.size(); ++i) events.push_back({m.imu[i].t, 0, i});
  for (std::size_t i = 0; i < m.fixes.size(); ++i) events.push_back({m.fixes[i].t + delay, 1, i});
  for (std::size_t i = 0; i < m.dvl.size(); ++i) events.push_back({m.dvl[i].t, 2, i});
  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.at < b.at || (a.at == b.at && a.kind < b.kind); });
  std::map<double, gridnav::EstimateOutput> out;
  for (const Event& e : events) {
    if (e.kind == 0)
      est.add_imu(m.imu[e.i]);
    else if (e.kind == 1)
      est.add_fix(m.fixes[e.i]);
    else
      est.add_dvl(m.dvl[e.i]);
    for (auto& o : est.poll()) out[o.t] = o;
  }
  for (auto& o : est.flush()) out[o.t] = o;
  if (counters) *counters = est.counters();
  return out;
}

TEST(Fusion, EstimatesTheHeadingOffsetAndBeatsTheEkf) {
  const Mission m = lawnmower(600.0, 10.0, 8.0);
  const auto out = feed(m, 0.0, nullptr);
  ASSERT_EQ(out.size(), m.dvl.size());
  double se_fusion = 0.0, se_ekf = 0.0, se_dr = 0.0;
  std::size_t k = 0;
  for (const auto& [t, o] : out) {
    const Eigen::Vector2d truth = m.truth_at_dvl[k++];
    se_fusion += (o.fusion_xy - truth).squaredNorm();
    se_ekf += (o.ekf_state.head<2>() - truth).squaredNorm();
    se_dr += (o.dr_xy - truth).squaredNorm();
  }
  const double n = static_cast<double>(out.size());
  const double rmse_fusion = std::sqrt(se_fusion / n), rmse_ekf = std::sqrt(se_ekf / n), rmse_dr = std::sqrt(se_dr / n);
  const gridnav::EstimateOutput& last = out.rbegin()->second;
  EXPECT_NEAR(last.heading_offset * 180.0 / kPi, 8.0, 1.5);  // true heading = IMU yaw + 8 deg
  EXPECT_LT(std::sqrt(last.heading_offset_var) * 180.0 / kPi, 3.0);
  EXPECT_LT(rmse_fusion, 0.7 * rmse_ekf);
  EXPECT_LT(rmse_ekf, rmse_dr);
}

TEST(LateFixes, AreRerunToTheirTimeAndGiveTheOnTimeResultExactly) {
  const Mission m = lawnmower(120.0, 1.0, 5.0);
  gridnav::EstimatorCounters on_time_counters, late_counters;
  const auto on_time = feed(m, 0.0, &on_time_counters);
  const auto late = feed(m, 1.7, &late_counters);
  ASSERT_EQ(on_time.size(), late.size());
  for (const auto& [t, o] : on_time) {
    const auto& l = late.at(t);
    ASSERT_EQ(o.grid_xy, l.grid_xy) << t;
    ASSERT_EQ(o.ekf_state, l.ekf_state) << t;
    ASSERT_EQ(o.fusion_xy, l.fusion_xy) << t;
  }
  EXPECT_EQ(on_time_counters.reruns, 0u);
  EXPECT_GT(late_counters.reruns, 100u);
  EXPECT_EQ(late_counters.fixes_too_old, 0u);
  // Later than the window: applied late, approximately, and counted.
  gridnav::EstimatorCounters too_old;
  feed(m, 4.0, &too_old);
  EXPECT_GT(too_old.fixes_too_old, 100u);
}

// ----------------------------------------------------------------------------------- Procrustes

Eigen::Matrix2d rot2(double a) {
  return (Eigen::Matrix2d() << std::cos(a), -std::sin(a), std::sin(a), std::cos(a)).finished();
}

TEST(Procrustes, RecoversAnyRotationTranslationAndScaleExactlyFromNoiselessPoints) {
  const std::vector<Eigen::Vector2d> q = {{0.0, 0.0}, {10.0, 0.0}, {10.0, 5.0}, {3.0, 8.0}};
  for (double deg : {0.0, 90.0, 179.0, -135.0, 180.0, -1.0}) {
    const double a = deg * kPi / 180.0, c = 1.03;
    const Eigen::Vector2d t(-4.0, 7.5);
    std::vector<Eigen::Vector2d> z;
    for (const auto& p : q) z.push_back(c * (rot2(a) * p) + t);
    const std::vector<Eigen::Matrix2d> R(q.size(), Eigen::Matrix2d::Identity() * 0.25);
    const gridnav::RigidFit fit = gridnav::fit_rigid_2d(q, z, R, true);
    ASSERT_TRUE(fit.ok) << deg;
    EXPECT_NEAR(std::remainder(fit.angle - a, 2.0 * kPi), 0.0, 1e-9) << deg;
    EXPECT_NEAR(fit.scale, c, 1e-9);
    EXPECT_LT((fit.translation - t).norm(), 1e-8);
    EXPECT_NEAR(fit.chi2, 0.0, 1e-12);
    EXPECT_EQ(fit.dof, 4);
    // Without the scale, the rotation is still exact (the closed form's angle does not depend on c).
    const gridnav::RigidFit rigid = gridnav::fit_rigid_2d(q, z, R, false);
    EXPECT_NEAR(std::remainder(rigid.angle - a, 2.0 * kPi), 0.0, 1e-6) << deg;
    EXPECT_DOUBLE_EQ(rigid.scale, 1.0);
    EXPECT_EQ(rigid.covariance(3, 3), 0.0);
  }
}

TEST(Procrustes, CovarianceMatchesTheScatterOfNoisyFits) {
  // Monte Carlo: the rotation std the fit reports against the scatter of the fitted rotations.
  const std::vector<Eigen::Vector2d> q = {{0.0, 0.0}, {20.0, 0.0}, {20.0, 10.0}, {0.0, 10.0}, {10.0, 5.0}};
  Eigen::Matrix2d R;
  R << 1.0, 0.3, 0.3, 0.5;  // full covariance: the Gauss-Newton refinement uses it
  const Eigen::LLT<Eigen::Matrix2d> chol(R);
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  const double a = 2.0;
  double sum = 0.0, sum2 = 0.0, reported = 0.0;
  const int trials = 2000;
  for (int k = 0; k < trials; ++k) {
    std::vector<Eigen::Vector2d> z;
    for (const auto& p : q)
      z.push_back(rot2(a) * p + Eigen::Vector2d(3.0, -2.0) + chol.matrixL() * Eigen::Vector2d(n(rng), n(rng)));
    const gridnav::RigidFit fit = gridnav::fit_rigid_2d(q, z, std::vector<Eigen::Matrix2d>(q.size(), R), false);
    ASSERT_TRUE(fit.ok);
    const double e = std::remainder(fit.angle - a, 2.0 * kPi);
    sum += e;
    sum2 += e * e;
    reported += fit.covariance(2, 2) / fit.variance_factor;  // the information's own variance
  }
  const double mean = sum / trials, var = sum2 / trials - mean * mean;
  EXPECT_NEAR(mean, 0.0, 3.0 * std::sqrt(var / trials));
  EXPECT_NEAR(std::sqrt(var), std::sqrt(reported / trials), 0.08 * std::sqrt(var));
}

TEST(Procrustes, RefusesATrackWithoutSpreadAndChecksSizes) {
  const std::vector<Eigen::Vector2d> q = {{1.0, 1.0}, {1.0, 1.0}, {1.0, 1.0}};
  const std::vector<Eigen::Vector2d> z = {{0.0, 0.0}, {5.0, 0.0}, {0.0, 5.0}};
  const std::vector<Eigen::Matrix2d> R(3, Eigen::Matrix2d::Identity());
  EXPECT_FALSE(gridnav::fit_rigid_2d(q, z, R, false).ok);
  EXPECT_FALSE(gridnav::fit_rigid_2d({q[0]}, {z[0]}, {R[0]}, false).ok);
  EXPECT_THROW(gridnav::fit_rigid_2d(q, {z[0]}, R, false), std::invalid_argument);
}

TEST(FixGate, ReAlignsARunThatARotationExplainsWhichNoTranslationDoes) {
  // The estimate's track is the truth turned by 40 deg about the run's start: the innovations
  // differ along the track (no one translation), a rotation explains them all.
  const double a = 40.0 * kPi / 180.0;
  const Eigen::Matrix2d S = Eigen::Matrix2d::Identity() * 2.0;
  FixGate gate(3.717, 5), translation_only(3.717, 5);
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 0.3);
  FixGate::Result last{FixDecision::kNotSeen, 0.0};
  Eigen::Vector2d x_last;
  for (int k = 0; k < 5; ++k) {
    const Eigen::Vector2d x(100.0 + 8.0 * k, 50.0 + 3.0 * k);  // estimate
    const Eigen::Vector2d z = rot2(a) * (x - Eigen::Vector2d(100.0, 50.0)) + Eigen::Vector2d(130.0, 20.0) +
                              Eigen::Vector2d(n(rng), n(rng));  // fix
    last = gate.decide(z - x, S, kR, x);
    x_last = x;
    ASSERT_EQ(translation_only.decide(z - x, S, kR).decision, FixDecision::kRejected) << k;
  }
  ASSERT_EQ(last.decision, FixDecision::kRecovered);
  EXPECT_TRUE(last.rotated);
  EXPECT_NEAR(last.rotation * 180.0 / kPi, 40.0, 3.0);
  const Eigen::Vector2d fitted = x_last + last.correction;
  const Eigen::Vector2d truth = rot2(a) * (x_last - Eigen::Vector2d(100.0, 50.0)) + Eigen::Vector2d(130.0, 20.0);
  EXPECT_LT((fitted - truth).norm(), 1.0);
  EXPECT_LT(last.position_cov.trace(), 2.0);  // better than one fix's own covariance
}

// The fusion without a heading prior: the IMU's heading is off by any angle.
TEST(Fusion, AlignsOverTheWholeCircle) {
  // Ten minutes: the one or two fixes rejected just after the alignment from two fixes raise the
  // random walk for a while (the offset's std grows to 5-8 deg, the error stays inside it), and
  // it settles again.
  for (double offset : {0.0, 90.0, 179.0, -135.0}) {
    const Mission m = lawnmower(600.0, 10.0, offset);
    gridnav::EstimatorCounters c;
    const auto out = feed(m, 0.0, &c);
    const gridnav::EstimateOutput& last = out.rbegin()->second;
    EXPECT_NEAR(std::remainder(last.heading_offset - offset * kPi / 180.0, 2.0 * kPi) * 180.0 / kPi, 0.0, 2.0)
        << offset;
    EXPECT_EQ(c.fusion_alignments, 1u) << offset;
    EXPECT_EQ(c.fusion_recoveries, 0u) << offset;
    EXPECT_GE(c.fusion_fixes_accepted, m.fixes.size() - 2) << offset;
    EXPECT_LT(std::sqrt(last.heading_offset_var) * 180.0 / kPi, 2.0) << offset;
    EXPECT_LT((last.fusion_xy - m.truth_at_dvl.back()).norm(), 2.0) << offset;
  }
}

TEST(Fusion, ReAlignsAfterARotationJump) {
  // The compass jumps by 70 deg at 200 s (a magnet put beside it); no random walk to absorb it.
  const Mission m = lawnmower(500.0, 5.0, [](double t) { return t < 200.0 ? 10.0 : 80.0; });
  gridnav::EstimatorParams p = mission_params();
  p.fusion_params.heading_offset_random_walk_max = p.fusion_params.heading_offset_random_walk;
  gridnav::EstimatorCounters c;
  const auto out = feed(m, 0.0, &c, p);
  const gridnav::EstimateOutput& last = out.rbegin()->second;
  EXPECT_GE(c.fusion_recoveries, 1u);
  EXPECT_NEAR(last.heading_offset * 180.0 / kPi, 80.0, 2.0);
  EXPECT_LT((last.fusion_xy - m.truth_at_dvl.back()).norm(), 2.0);
}

// The mean normalized squared error of the heading offset after 100 s, against the truth.
double offset_nees(const std::map<double, gridnav::EstimateOutput>& out, const std::function<double(double)>& truth_deg,
                   double* std_min) {
  double nees = 0.0;
  int count = 0;
  *std_min = 1e9;
  for (const auto& [t, o] : out) {
    if (t < 100.0) continue;
    const double e = std::remainder(o.heading_offset - truth_deg(t) * kPi / 180.0, 2.0 * kPi);
    nees += e * e / o.heading_offset_var;
    *std_min = std::min(*std_min, std::sqrt(o.heading_offset_var));
    ++count;
  }
  return nees / count;
}

TEST(Fusion, TracksAWanderingOffsetWithAStdTheInnovationsAllow) {
  // 25 deg of slow wander around 30 deg: the adapted random walk keeps the offset's std honest.
  const auto truth = [](double t) { return 30.0 + 25.0 * std::sin(2.0 * kPi * t / 300.0); };
  const Mission m = lawnmower(900.0, 10.0, truth);
  gridnav::EstimatorCounters c;
  double std_min = 0.0, std_min_frozen = 0.0;
  const double nees = offset_nees(feed(m, 0.0, &c), truth, &std_min);
  // The same wander with the random walk held at its floor: the std freezes, the errors do not.
  gridnav::EstimatorParams frozen = mission_params();
  frozen.fusion_params.heading_offset_random_walk_max = frozen.fusion_params.heading_offset_random_walk;
  gridnav::EstimatorCounters cf;
  const double nees_frozen = offset_nees(feed(m, 0.0, &cf, frozen), truth, &std_min_frozen);
  std::printf("nees %.2f (frozen %.2f), std_min %.2f (frozen %.2f) deg, rejected %zu + %zu (frozen %zu + %zu)\n", nees,
              nees_frozen, std_min * 180.0 / kPi, std_min_frozen * 180.0 / kPi, c.fusion_fixes_rejected,
              c.fusion_recoveries, cf.fusion_fixes_rejected, cf.fusion_recoveries);
  EXPECT_LT(nees, 6.0);  // ideal 1; the floor and the one-sided matching keep it a little high
  EXPECT_LT(nees, 0.2 * nees_frozen);
  EXPECT_GT(std_min * 180.0 / kPi, 0.5);    // not frozen
  EXPECT_GE(c.fusion_fixes_accepted, 85u);  // of 89
  EXPECT_GT(cf.fusion_fixes_rejected + cf.fusion_recoveries, c.fusion_fixes_rejected + c.fusion_recoveries);
}

}  // namespace
