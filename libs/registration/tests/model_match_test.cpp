// SPDX-License-Identifier: BSD-3-Clause
// The model's points among candidates: missing points, extra candidates, the shifted labelling of
// a regular spiral, a symmetric model, and bad input.
#include "ignav/registration/model_match.hpp"
#include "ignav/registration/study_baseline.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/needle_holder.hpp"

namespace ignav::registration {
namespace {

std::vector<Eigen::Vector3d> spiral(std::size_t count, double irregularity = 0.4) { return sim::spiral_bead_model(count, 9.0, 54.0, 1.25, irregularity); }

Rigid3 pose(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Rigid3 T = Rigid3::Identity();
  T.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(30 * g(rng), 30 * g(rng), 30 * g(rng));
  return T;
}

/// The model moved to a random pose, with 0.05 mm of noise on every point.
std::vector<Eigen::Vector3d> seen(const std::vector<Eigen::Vector3d>& model, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const Rigid3 T = pose(rng);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<Eigen::Vector3d> candidates;
  for (const auto& p : model) candidates.push_back(T * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  return candidates;
}

TEST(ModelMatch, LabelsTheFoundBeadsAmongExtraCandidatesWithMissingOnes) {
  const auto model = spiral(19);
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    const Rigid3 T = pose(rng);
    std::normal_distribution<double> noise(0.0, 0.07);
    std::uniform_real_distribution<double> u(-40, 40);
    std::vector<Eigen::Vector3d> candidates;
    std::vector<int> truth(model.size(), -1);
    const std::set<std::size_t> missing{2, 9, 15};
    for (std::size_t j = 0; j < model.size(); ++j) {
      if (missing.contains(j)) continue;
      truth[j] = static_cast<int>(candidates.size());
      candidates.push_back(T * model[j] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    for (int extra = 0; extra < 4; ++extra) candidates.push_back(T * Eigen::Vector3d(u(rng), u(rng), u(rng)));
    std::shuffle(candidates.begin(), candidates.end(), rng);  // which is which is unknown
    const auto m = match_model(candidates, model);
    ASSERT_TRUE(m) << m.error().message;
    EXPECT_EQ(m->matched, 16u) << "seed " << seed;
    EXPECT_EQ(m->unmatched_model, std::vector<std::size_t>(missing.begin(), missing.end()));
    EXPECT_LT(m->rms_mm, 0.2);
    EXPECT_FALSE(m->ambiguous) << "seed " << seed;
    EXPECT_LT(m->second_best.matched + 1, m->matched) << "seed " << seed;
    EXPECT_GT(m->second_best.score_mm2, m->score_mm2);
    for (std::size_t j = 0; j < model.size(); ++j) {
      if (m->correspondence[j] < 0) continue;
      EXPECT_LT((candidates[static_cast<std::size_t>(m->correspondence[j])] - T * model[j]).norm(), 0.4) << "seed " << seed << " point " << j;
    }
    EXPECT_LT(rotation_angle_rad(m->T_candidates_model, T), 0.01);
  }
}

TEST(ModelMatch, AShiftedSpiralFitsManyBeadsButScoresWorse) {
  // A near-regular spiral: the labelling shifted by one bead puts many beads close to others.
  const auto model = spiral(19);
  std::mt19937 rng(3);
  const Rigid3 T = pose(rng);
  std::vector<Eigen::Vector3d> candidates;
  for (const auto& p : model) candidates.push_back(T * p);
  const auto m = match_model(candidates, model, {.tolerance_mm = 1.0, .min_matched = 4});
  ASSERT_TRUE(m);
  EXPECT_EQ(m->matched, 19u);
  EXPECT_LT(m->rms_mm, 1e-6);
  EXPECT_GT(m->second_best.score_mm2, m->score_mm2);
  EXPECT_FALSE(m->ambiguous);
  RecordProperty("second_best_matched", std::to_string(m->second_best.matched));
}

TEST(ModelMatch, AnEvenlyBeadedHelixIsSymmetricAndSaidToBe) {
  // The study's flaw, named: evenly spaced beads on a helix fit reversed as well as forwards.
  const auto model = spiral(19, 0.0);
  const auto m = match_model(seen(model, 4), model);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_EQ(m->matched, 19u);
  EXPECT_TRUE(m->ambiguous);
  EXPECT_EQ(m->second_best.matched, 19u);
}

TEST(ModelMatch, ASymmetricModelIsReportedAsAmbiguous) {
  // Six points of a regular hexagon and one above its centre: turned by 60 degrees it is itself.
  std::vector<Eigen::Vector3d> model;
  for (int k = 0; k < 6; ++k) model.emplace_back(20 * std::cos(k * std::numbers::pi / 3), 20 * std::sin(k * std::numbers::pi / 3), 0);
  model.emplace_back(0, 0, 15);
  const auto m = match_model(seen(model, 5), model);
  ASSERT_TRUE(m) << m.error().message;
  EXPECT_TRUE(m->ambiguous);
  ASSERT_FALSE(m->warnings.empty());
  EXPECT_NE(m->warnings.front().find("symmetry"), std::string::npos) << m->warnings.front();
}

TEST(ModelMatch, BadInputIsNamed) {
  const auto model = spiral(19);
  EXPECT_EQ(match_model(model, std::span(model).first(2)).error().code, Errc::invalid_argument);
  const std::vector<Eigen::Vector3d> line{{0, 0, 0}, {10, 0, 0}, {20, 0, 0}, {30, 0, 0}};
  const auto collinear = match_model(line, line);
  ASSERT_FALSE(collinear);
  EXPECT_EQ(collinear.error().code, Errc::ill_conditioned);
  EXPECT_NE(collinear.error().message.find("collinear"), std::string::npos);
  EXPECT_EQ(match_model(std::span(model).first(2), model).error().code, Errc::ill_conditioned);
  std::vector<Eigen::Vector3d> with_nan = model;
  with_nan[3].x() = NAN;
  EXPECT_EQ(match_model(with_nan, model).error().code, Errc::invalid_argument);
  EXPECT_EQ(match_model(model, model, {.tolerance_mm = 0.0, .min_matched = 4}).error().code, Errc::invalid_argument);
  // Candidates that are not the model at all.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-50, 50);
  std::vector<Eigen::Vector3d> noise_only;
  for (int i = 0; i < 12; ++i) noise_only.emplace_back(u(rng), u(rng), u(rng));
  const auto none = match_model(noise_only, model, {.tolerance_mm = 0.3, .min_matched = 8});
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::ill_conditioned);
}

}  // namespace
}  // namespace ignav::registration

// ------------------------------------------------------------------------------------------------
// The study's baseline (study_baseline.hpp), against the same candidates
// ------------------------------------------------------------------------------------------------

namespace ignav::registration {
namespace {

std::size_t right_labels(const std::vector<int>& correspondence, const std::vector<int>& truth) {
  std::size_t n = 0;
  for (std::size_t j = 0; j < truth.size(); ++j) n += correspondence[j] >= 0 && correspondence[j] == truth[j] ? 1 : 0;
  return n;
}

TEST(StudyBaseline, LabelsEveryBeadWhenAllAreFoundAndNothingElse) {
  const auto model = spiral(19);
  std::vector<int> truth(19);
  for (int j = 0; j < 19; ++j) truth[static_cast<std::size_t>(j)] = j;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    auto b = principal_axis_match(seen(model, seed), model);
    ASSERT_TRUE(b) << b.error().message;
    EXPECT_EQ(right_labels(b->correspondence, truth), 19u) << "seed " << seed;
    EXPECT_LT(b->rms_mm, 0.15);
  }
}

TEST(StudyBaseline, OneMissingBeadAndOneExtraShiftItsLabelsButNotMatchModels) {
  const auto model = spiral(19);
  std::size_t baseline_right = 0, ours_right = 0, runs = 0;
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    auto candidates = seen(model, seed);
    // Bead 6 not found, and a speck beside bead 15, within the holder's extent.
    const Eigen::Vector3d speck = candidates[15] + Eigen::Vector3d(3, -2, 1);
    candidates.erase(candidates.begin() + 6);
    candidates.push_back(speck);
    std::vector<int> truth(19);
    for (int j = 0; j < 19; ++j) truth[static_cast<std::size_t>(j)] = j < 6 ? j : j == 6 ? -1 : j - 1;
    auto b = principal_axis_match(candidates, model);
    auto m = match_model(candidates, model);
    ASSERT_TRUE(b && m);
    baseline_right += right_labels(b->correspondence, truth);
    ours_right += right_labels(m->correspondence, truth);
    runs += 18;
  }
  EXPECT_EQ(ours_right, runs) << "match_model labels every bead that was found";
  EXPECT_LT(baseline_right, runs * 8 / 10) << "the sort shifts the labels past the gap: " << baseline_right << " of " << runs;
}

TEST(StudyBaseline, TheOutlierRuleDropsWhatLiesBeyondTheModelsExtentOnly) {
  const auto model = spiral(19);
  auto candidates = seen(model, 3);
  const Eigen::Vector3d centre = (candidates.front() + candidates.back()) / 2;
  candidates.push_back(centre + Eigen::Vector3d(80, 0, 0));  // a stray bead far away
  candidates.push_back(centre + Eigen::Vector3d(2, 1, 0));   // a speck within the holder
  double extent = 0;
  for (const auto& a : model)
    for (const auto& b : model) extent = std::max(extent, (a - b).norm());
  const auto kept = drop_outliers_by_extent(candidates, extent, 0.5);
  EXPECT_EQ(kept.size(), 20u);
  EXPECT_EQ(std::find(kept.begin(), kept.end(), 19u) == kept.end(), true) << "the far one is dropped";
  EXPECT_NE(std::find(kept.begin(), kept.end(), 20u), kept.end()) << "the near one is kept: the rule cannot see it";
  EXPECT_FALSE(principal_axis_match(std::vector<Eigen::Vector3d>{{0, 0, 0}, {1, 0, 0}}, model));
}

}  // namespace
}  // namespace ignav::registration
