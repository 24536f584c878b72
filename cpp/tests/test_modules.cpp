// Several grid modules: stepped together, decoded from their phases alone, kept consistent.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

#include "gridnav/module_set.hpp"

namespace {

using gridnav::ModuleSet;
using gridnav::ModuleSetParams;
using gridnav::PhaseDecoder;

ModuleSetParams small_modules(int M) {
  ModuleSetParams p;
  p.modules = ModuleSetParams::default_modules(M, 1.0, 0.0, std::sqrt(2.0), 7.0 * 3.141592653589793 / 180.0, 16, 16);
  p.integrator.settle_steps = 200;
  return p;
}

TEST(PhaseDecoder, DefaultModulesAreUnambiguousOverMoreThan500m) {
  const auto geo = ModuleSet::geometry(ModuleSetParams::default_modules(5));
  const double range = PhaseDecoder::unambiguous_range(geo, 0.05, 3000.0);
  EXPECT_GT(range, 500.0);
  // Fewer modules: shorter, as the count of accidental matches predicts.
  const auto three = ModuleSet::geometry(ModuleSetParams::default_modules(3));
  const double range3 = PhaseDecoder::unambiguous_range(three, 0.05, 3000.0);
  EXPECT_LT(range3, 200.0);
  EXPECT_GT(range3, 10.0);
  EXPECT_NEAR(std::log(range3), std::log(PhaseDecoder::theoretical_range(three, 0.05)), std::log(3.0));
  // One module repeats within its own spacing.
  const auto one = ModuleSet::geometry(ModuleSetParams::default_modules(1));
  EXPECT_LT(PhaseDecoder::unambiguous_range(one, 0.05, 100.0), 1.01);
}

TEST(PhaseDecoder, FindsADisplacementFromExactPhases) {
  const auto geo = ModuleSet::geometry(ModuleSetParams::default_modules(5));
  PhaseDecoder decoder(geo, 0.05, 500.0);
  const Eigen::Vector2d d(173.2, -88.9);
  std::vector<Eigen::Vector2d> deltas;
  for (const auto& g : geo) deltas.push_back(gridnav::SheetGeometry::nearest_image(g.sheet_from_world * d));
  const auto found = decoder.decode(deltas);
  EXPECT_LT((found.displacement - d).norm(), 1e-9);
  EXPECT_TRUE(found.confident);
  EXPECT_GT(found.candidates, 1000);
  EXPECT_GT(found.runner_up, 100.0 * found.sum_squares + 1e-6);
  // A good hint needs no search; a bad one falls back to the search around it and gets the same
  // answer; a hint further than half the square from the truth finds nothing consistent.
  const auto near = decoder.decode_near(deltas, d + Eigen::Vector2d(0.2, -0.1));
  EXPECT_EQ(near.candidates, 1);
  EXPECT_LT((near.displacement - d).norm(), 1e-9);
  const auto far_hint = decoder.decode_near(deltas, d + Eigen::Vector2d(-180.0, 120.0));
  EXPECT_GT(far_hint.candidates, 1000);
  EXPECT_LT((far_hint.displacement - d).norm(), 1e-9);
  EXPECT_TRUE(far_hint.confident);
  const auto lost = decoder.decode_near(deltas, d + Eigen::Vector2d(-300.0, 0.0));
  EXPECT_FALSE(lost.confident);
  EXPECT_FALSE(lost.ambiguous);
}

TEST(PhaseDecoder, ASquareLargerThanTheRangeIsAmbiguousAndEmptyIsNotConfident) {
  // Three modules repeat within 22.5 m (docs/model.md, section 20): a 500 m search holds aliases.
  const auto geo = ModuleSet::geometry(ModuleSetParams::default_modules(3));
  const double range = PhaseDecoder::unambiguous_range(geo, 0.05, 100.0);
  ASSERT_GT(range, 10.0);
  ASSERT_LT(range, 40.0);
  const Eigen::Vector2d d(3.3, -2.1);
  std::vector<Eigen::Vector2d> deltas;
  for (const auto& g : geo) deltas.push_back(gridnav::SheetGeometry::nearest_image(g.sheet_from_world * d));
  const auto wide = PhaseDecoder(geo, 0.05, 500.0).decode(deltas);
  EXPECT_TRUE(wide.ambiguous);
  EXPECT_FALSE(wide.confident);
  const auto inside = PhaseDecoder(geo, 0.05, 0.9 * range).decode(deltas);
  EXPECT_FALSE(inside.ambiguous);
  EXPECT_TRUE(inside.confident);
  EXPECT_LT((inside.displacement - d).norm(), 1e-9);
  // A square too small to hold any image of the coarsest module: no candidate, not confident.
  const auto empty = PhaseDecoder(geo, 0.05, 0.2).decode(deltas);
  EXPECT_EQ(empty.candidates, 0);
  EXPECT_FALSE(empty.confident);
  EXPECT_THROW(PhaseDecoder::unambiguous_range(geo, 0.05, std::nan("")), std::invalid_argument);
  EXPECT_THROW(PhaseDecoder::theoretical_range(geo, 0.7), std::invalid_argument);
}

TEST(ModuleSet, TracksAPathAndItsPhasesAloneSayWhereItIs) {
  ModuleSet set(small_modules(4), Eigen::Vector2d(10.0, -5.0));
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> turn(-0.3, 0.3);
  double psi = 0.0;
  Eigen::Vector2d x(10.0, -5.0);
  for (int k = 0; k < 2000; ++k) {  // 200 s at 0.5 m/s, 10 Hz
    psi += turn(rng) * 0.1;
    const Eigen::Vector2d v(0.5 * std::cos(psi), 0.5 * std::sin(psi));
    set.update(v.x(), v.y(), 0.1);
    x += 0.1 * v;
  }
  const auto decoded = set.decode();
  EXPECT_TRUE(decoded.confident);
  EXPECT_LT((decoded.position - x).norm(), 0.05);  // within the network's integration accuracy
  for (int m = 0; m < set.size(); ++m) EXPECT_LT((set.module(m).position() - x).norm(), 0.05);
  // A place-cell correction moves every module, and so the decoded position, by the same amount.
  set.shift(Eigen::Vector2d(3.0, 4.0));
  EXPECT_LT((set.decode_near(x).position - (x + Eigen::Vector2d(3.0, 4.0))).norm(), 0.05);
}

TEST(ModuleSet, ReanchoringMakesEveryModuleEncodeThePosition) {
  ModuleSet set(small_modules(3), Eigen::Vector2d::Zero());
  const Eigen::Vector2d target(2.3, -1.7);
  set.reanchor(target);
  const auto deltas = set.phase_deltas();
  const auto geo = ModuleSet::geometry(set.params().modules);
  for (std::size_t k = 0; k < deltas.size(); ++k)
    EXPECT_LT((gridnav::SheetGeometry::nearest_image(geo[k].sheet_from_world * target - deltas[k])).norm(), 1e-3);
  EXPECT_LT((set.decode().position - target).norm(), 0.01);
}

}  // namespace
