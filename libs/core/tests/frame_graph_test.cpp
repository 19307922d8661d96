// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/frame_graph.hpp"

#include <random>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav {
namespace {

Rigid3 random_rigid(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector6d xi;
  for (int i = 0; i < 6; ++i) xi(i) = n(rng) * (i < 3 ? 200.0 : 1.0);
  return se3_exp(xi);
}

TEST(FrameGraph, ChainsAndInvertsAlongThePath) {
  std::mt19937 rng(7);
  const Rigid3 T_tracker_stylus = random_rigid(rng);
  const Rigid3 T_tracker_reference = random_rigid(rng);
  const Rigid3 T_stylus_tip = random_rigid(rng);
  const Rigid3 T_ct_reference = random_rigid(rng);

  FrameGraph graph;
  const auto t0 = Clock::time_point(std::chrono::seconds(10));
  const auto t1 = Clock::time_point(std::chrono::seconds(11));
  ASSERT_TRUE(graph.set("StylusToTracker", T_tracker_stylus, t1));
  ASSERT_TRUE(graph.set("ReferenceToTracker", T_tracker_reference, t0));
  ASSERT_TRUE(graph.set("StylusTipToStylus", T_stylus_tip));  // static calibration
  graph.set(FrameTransform{FrameId{"CT"}, FrameId{"Reference"}, T_ct_reference});

  const auto tip_in_ct = graph.get(FrameId{"CT"}, FrameId{"StylusTip"});
  ASSERT_TRUE(tip_in_ct) << tip_in_ct.error().message;
  const Rigid3 expected = T_ct_reference * T_tracker_reference.inverse() * T_tracker_stylus * T_stylus_tip;
  EXPECT_LT(translation_distance_mm(tip_in_ct->T_to_from, expected), 1e-9);
  EXPECT_LT(rotation_angle_rad(tip_in_ct->T_to_from, expected), 1e-12);
  ASSERT_EQ(tip_in_ct->path.size(), 5u);
  EXPECT_EQ(tip_in_ct->path.front().name, "StylusTip");
  EXPECT_EQ(tip_in_ct->path.back().name, "CT");
  ASSERT_TRUE(tip_in_ct->oldest);
  EXPECT_EQ(*tip_in_ct->oldest, t0);

  const auto reverse = graph.get("CTToStylusTip");
  ASSERT_TRUE(reverse);
  EXPECT_LT((reverse->T_to_from * tip_in_ct->T_to_from).translation().norm(), 1e-9);

  const auto static_only = graph.get("StylusTipToStylus");
  ASSERT_TRUE(static_only);
  EXPECT_FALSE(static_only->oldest);
}

TEST(FrameGraph, ReplacingALinkInEitherDirection) {
  FrameGraph graph;
  Rigid3 T = Rigid3::Identity();
  T.translation() = Eigen::Vector3d(1, 2, 3);
  ASSERT_TRUE(graph.set("AToB", T));
  ASSERT_TRUE(graph.set("BToA", T));  // now T_a_b = T, so T_b_a = T^-1
  EXPECT_EQ(graph.link_count(), 1u);
  const auto r = graph.get("AToB");
  ASSERT_TRUE(r);
  EXPECT_LT((r->T_to_from.translation() - Eigen::Vector3d(-1, -2, -3)).norm(), 1e-12);
  EXPECT_TRUE(graph.remove(FrameId{"B"}, FrameId{"A"}));
  EXPECT_FALSE(graph.get("AToB"));
}

TEST(FrameGraph, MissingLinkNamesTheFrames) {
  FrameGraph graph;
  ASSERT_TRUE(graph.set("StylusToTracker", Rigid3::Identity()));
  ASSERT_TRUE(graph.set("ImageToCT", Rigid3::Identity()));
  const auto r = graph.get(FrameId{"CT"}, FrameId{"Stylus"});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::not_found);
  EXPECT_NE(r.error().message.find("'Stylus' is connected to Stylus, Tracker"), std::string::npos)
      << r.error().message;
  EXPECT_NE(r.error().message.find("'CT' is connected to CT, Image"), std::string::npos) << r.error().message;
  const auto unknown = graph.get(FrameId{"Nowhere"}, FrameId{"Stylus"});
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("'Nowhere' is unknown"), std::string::npos);
}

TEST(FrameGraph, BadInput) {
  FrameGraph graph;
  EXPECT_EQ(graph.set("Stylus", Rigid3::Identity()).error().code, Errc::invalid_argument);
  EXPECT_EQ(graph.get("nonsense").error().code, Errc::invalid_argument);
  EXPECT_THROW(graph.set(FrameTransform{FrameId{"A"}, FrameId{"A"}, Rigid3::Identity()}), ContractViolation);
  const auto same = graph.get(FrameId{"A"}, FrameId{"A"});
  ASSERT_TRUE(same);
  EXPECT_TRUE(same->T_to_from.isApprox(Rigid3::Identity()));
}

}  // namespace
}  // namespace ignav
