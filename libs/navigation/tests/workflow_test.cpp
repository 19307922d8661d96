// SPDX-License-Identifier: BSD-3-Clause
// The guided workflows, fed the poses a user would make: pivoting, touching the fiducials, tracing
// the kidney's surface, touching a known point. Each step's result against the scene's truth, and
// its refusals.
#include "ignav/navigation/workflow.hpp"

#include <atomic>
#include <filesystem>
#include <numbers>
#include <random>
#include <thread>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/io/mesh_io.hpp"

namespace ignav::navigation {
namespace {

using namespace std::chrono_literals;

const Eigen::Vector3d kTip(2.0, -1.0, 150.0);

/// A pointer pose whose tip lies at p (in the reference frame), the shaft turned by `axis_angle`.
Rigid3 pose_with_tip_at(const Eigen::Vector3d& p, const Eigen::Vector3d& axis_angle = Eigen::Vector3d::Zero()) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(axis_angle);
  T.translation() = p - T.linear() * kTip;
  return T;
}

/// The kidney (SciKit-Surgery's model) and its surface for the workflow, built once for these tests.
struct Kidney {
  Mesh mesh;
  SurfaceTarget surface;
};
const Kidney& kidney() {
  static const Kidney k = [] {
    auto mesh = io::read_mesh(std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "organ_meshes" / "Kidney_kidney.vtk");
    EXPECT_TRUE(mesh) << mesh.error().message;
    if (!mesh) return Kidney{};
    auto model = registration::SurfaceModel::from_mesh(*mesh, 1.0);
    auto field = model ? registration::DistanceField::build(*model) : Result<registration::DistanceField>(std::unexpected(model.error()));
    EXPECT_TRUE(model && field);
    if (!model || !field) return Kidney{};
    return Kidney{*mesh, {std::make_shared<registration::SurfaceModel>(std::move(*model)), std::make_shared<registration::DistanceField>(std::move(*field))}};
  }();
  return k;
}

/// Waits (up to 60 s) until the workflow's Go-ICP thread has ended; false if it has not.
bool wait_for_search(const Workflow& w) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (w.status().surface.search_running && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return !w.status().surface.search_running;
}

struct Feeder {
  Workflow& w;
  Clock::time_point t = Clock::time_point{} + 1000s;
  std::mt19937 rng{7};
  std::normal_distribution<double> tremor{0.0, 0.1};
  /// The tip held at p for `seconds` at 100 Hz, with 0.1 mm tremor.
  void hold(const Eigen::Vector3d& p, double seconds) {
    for (int i = 0; i < static_cast<int>(seconds * 100); ++i) {
      w.observe(pose_with_tip_at(p + Eigen::Vector3d(tremor(rng), tremor(rng), tremor(rng))), t);
      t += 10ms;
    }
  }
  /// The tip moved from a to b in `seconds`.
  void move(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double seconds) {
    const int n = static_cast<int>(seconds * 100);
    for (int i = 0; i < n; ++i) {
      w.observe(pose_with_tip_at(a + (b - a) * (i + 1.0) / n), t);
      t += 10ms;
    }
  }
};

TEST(Workflow, PivotCalibrationFindsTheTipAndRefusesTooLittleRotation) {
  std::optional<Eigen::Vector3d> learned;
  Workflow w({}, {}, std::nullopt, std::nullopt, {}, {.on_tip = [&](const Eigen::Vector3d& p) { learned = p; }, .on_registration = {}});
  EXPECT_FALSE(w.finish_pivot()) << "nothing was collected";
  const Eigen::Vector3d pivot(10, -20, 300);
  ASSERT_TRUE(w.start_pivot());
  Feeder f{w};
  // Pivoting 5 degrees only: refused, and the message says what it saw and what it needs.
  for (int i = 0; i < 300; ++i, f.t += 10ms) w.observe(pose_with_tip_at(pivot, Eigen::Vector3d(0.09 * std::sin(i * 0.05), 0.09 * std::cos(i * 0.05), 0)), f.t);
  EXPECT_EQ(w.status().pivot.poses, 300u);
  EXPECT_LT(w.status().pivot.rotation_span_deg, 11.0);
  ASSERT_TRUE(w.finish_pivot());
  auto s = w.status();
  EXPECT_EQ(s.pivot.state, StepState::refused);
  EXPECT_NE(s.pivot.message.find("degrees"), std::string::npos) << s.pivot.message;
  EXPECT_FALSE(learned);
  EXPECT_FALSE(s.tip_known);
  // Pivoting 30 degrees each way, with tracker noise on the poses.
  ASSERT_TRUE(w.start_pivot());
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 0.15);
  for (int i = 0; i < 800; ++i, f.t += 10ms)
    w.observe(pose_with_tip_at(pivot + Eigen::Vector3d(g(rng), g(rng), g(rng)), Eigen::Vector3d(0.5 * std::sin(i * 0.02), 0.5 * std::cos(i * 0.031), 0.2)), f.t);
  EXPECT_GT(w.status().pivot.rotation_span_deg, 40.0);
  EXPECT_NEAR(w.status().pivot.seconds, 7.99, 0.01);
  ASSERT_TRUE(w.finish_pivot());
  s = w.status();
  ASSERT_EQ(s.pivot.state, StepState::done) << s.pivot.message;
  ASSERT_TRUE(learned);
  EXPECT_LT((*learned - kTip).norm(), 0.3);
  EXPECT_TRUE(s.tip_known);
  EXPECT_LT(s.pivot.result->rms_mm, 0.4);
  EXPECT_EQ(s.active, Step::none);
}

TEST(Workflow, APivotWhoseTipSlipsIsRefusedOnItsRms) {
  std::optional<Eigen::Vector3d> learned;
  Workflow w({}, {}, std::nullopt, std::nullopt, {}, {.on_tip = [&](const Eigen::Vector3d& p) { learned = p; }, .on_registration = {}});
  ASSERT_TRUE(w.start_pivot());
  Feeder f{w};
  // Enough rotation, but the tip wanders 3 mm in the divot: the fit's RMS is over the 2 mm allowed.
  const Eigen::Vector3d pivot(10, -20, 300);
  std::mt19937 rng(5);
  std::normal_distribution<double> slip(0.0, 3.0);
  for (int i = 0; i < 800; ++i, f.t += 10ms)
    w.observe(pose_with_tip_at(pivot + Eigen::Vector3d(slip(rng), slip(rng), slip(rng)), Eigen::Vector3d(0.5 * std::sin(i * 0.02), 0.5 * std::cos(i * 0.031), 0.2)), f.t);
  ASSERT_TRUE(w.finish_pivot());
  const auto s = w.status();
  EXPECT_EQ(s.pivot.state, StepState::refused);
  ASSERT_TRUE(s.pivot.result);
  EXPECT_GT(s.pivot.result->rms_mm, 2.0);
  EXPECT_NE(s.pivot.message.find("the RMS is"), std::string::npos) << s.pivot.message;
  EXPECT_NE(s.pivot.message.find("more than 2.00 mm"), std::string::npos) << s.pivot.message;
  EXPECT_FALSE(learned);
  EXPECT_FALSE(s.tip_known);
  EXPECT_EQ(s.active, Step::none);
}

struct Phantom {
  std::vector<PlanPoint> fiducials{{"F-1", {0, 0, 0}}, {"F-2", {60, 0, 0}}, {"F-3", {0, 50, 0}}, {"F-4", {10, 20, 40}}, {"F-5", {50, 40, 30}}};
  std::vector<PlanPoint> targets{{"T-1", {30, 25, 15}}, {"far", {200, 200, 200}}};
  Rigid3 T_image_reference = [] {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(0.3, -0.2, 1.1));
    T.translation() = Eigen::Vector3d(-40, 25, 80);
    return T;
  }();
  [[nodiscard]] Eigen::Vector3d in_reference(const Eigen::Vector3d& p_image) const { return T_image_reference.inverse() * p_image; }
};

TEST(Workflow, TouchingEachFiducialRegistersWithLiveFreAndPredictedTre) {
  const Phantom ph;
  std::optional<Rigid3> learned;
  Workflow w(ph.fiducials, ph.targets, std::nullopt, std::nullopt, {},
             {.on_tip = {}, .on_registration = [&](const std::optional<Rigid3>& T) { learned = T; }});
  EXPECT_FALSE(w.start_registration()) << "no tip yet";
  Workflow v(ph.fiducials, ph.targets, kTip, std::nullopt, {}, {.on_tip = {}, .on_registration = [&](const std::optional<Rigid3>& T) { learned = T; }});
  EXPECT_FALSE(v.start_registration("F-9"));
  ASSERT_TRUE(v.start_registration());
  Feeder f{v};
  Eigen::Vector3d at = ph.in_reference(ph.fiducials[0].p_lps_mm) + Eigen::Vector3d(0, 0, 30);
  for (std::size_t i = 0; i < ph.fiducials.size(); ++i) {
    EXPECT_EQ(v.status().registration.current, i);
    const Eigen::Vector3d p = ph.in_reference(ph.fiducials[i].p_lps_mm);
    f.move(at, p, 0.8);
    f.hold(p, 1.3);
    at = p;
    if (i == 2) {
      const auto s = v.status().registration;
      ASSERT_TRUE(s.fre_mm) << "3 touches give a live FRE";
      EXPECT_EQ(s.state, StepState::running);
    }
  }
  const auto s = v.status();
  ASSERT_EQ(s.registration.state, StepState::done) << s.registration.message;
  EXPECT_TRUE(s.registered);
  EXPECT_EQ(s.registered_by, "paired points");
  ASSERT_TRUE(learned);
  EXPECT_LT((learned->translation() - ph.T_image_reference.translation()).norm(), 0.2);
  EXPECT_LT(*s.registration.fre_mm, 0.2);
  EXPECT_NE(s.registration.message.find("does not mean"), std::string::npos);
  ASSERT_EQ(s.registration.targets.size(), 2u);
  EXPECT_GT(s.registration.targets[1].predicted_tre_mm, s.registration.targets[0].predicted_tre_mm) << "far from the fiducials, a larger TRE";
  for (const auto& fid : s.registration.fiducials) EXPECT_LT(fid.residual_mm, 0.3) << fid.label;

  // Redo one fiducial: the others keep their touches, and the registration is made again.
  ASSERT_TRUE(v.start_registration("F-3"));
  EXPECT_EQ(v.status().registration.current, 2u);
  EXPECT_FALSE(v.status().registration.fiducials[2].p_reference);
  EXPECT_TRUE(v.status().registration.fiducials[3].p_reference);
  const Eigen::Vector3d p3 = ph.in_reference(ph.fiducials[2].p_lps_mm);
  f.move(at, p3, 0.5);
  f.hold(p3, 1.3);
  EXPECT_EQ(v.status().registration.state, StepState::done);
}

// With 3 touches the FRE says nothing of the FLE: the predicted TRE uses the tracker's floor, and
// scales with it (TRE is linear in FLE).
TEST(Workflow, ThreeTouchesPredictTreFromTheTrackersFle) {
  const Phantom ph;
  std::vector<double> tre;
  for (const double floor : {0.1, 0.5}) {
    WorkflowOptions o;
    o.min_fle_mm = floor;
    Workflow w(ph.fiducials, ph.targets, kTip, std::nullopt, o);
    ASSERT_TRUE(w.start_registration());
    Feeder f{w};
    Eigen::Vector3d at = ph.in_reference(ph.fiducials[0].p_lps_mm) + Eigen::Vector3d(0, 0, 30);
    for (std::size_t i = 0; i < 3; ++i) {
      const Eigen::Vector3d p = ph.in_reference(ph.fiducials[i].p_lps_mm);
      f.move(at, p, 0.5);
      f.hold(p, 1.3);
      at = p;
    }
    const auto r = w.status().registration;
    ASSERT_EQ(r.targets.size(), 2u);
    EXPECT_EQ(r.fle_estimate_mm, 0.0);
    tre.push_back(r.targets[0].predicted_tre_mm);
  }
  EXPECT_NEAR(tre[1] / tre[0], 5.0, 1e-6);
}

TEST(Workflow, ATouchOnTheWrongPointIsRefused) {
  const Phantom ph;
  Workflow w(ph.fiducials, ph.targets, kTip, std::nullopt);
  ASSERT_TRUE(w.start_registration());
  Feeder f{w};
  Eigen::Vector3d at = ph.in_reference(ph.fiducials[0].p_lps_mm) + Eigen::Vector3d(0, 0, 30);
  for (std::size_t i = 0; i < 2; ++i) {
    const Eigen::Vector3d p = ph.in_reference(ph.fiducials[i].p_lps_mm);
    f.move(at, p, 0.5);
    f.hold(p, 1.3);
    at = p;
  }
  // F-3 is asked for; the user touches F-4 instead.
  const Eigen::Vector3d wrong = ph.in_reference(ph.fiducials[3].p_lps_mm);
  f.move(at, wrong, 0.5);
  f.hold(wrong, 1.3);
  auto s = w.status().registration;
  EXPECT_EQ(s.current, 2u);
  EXPECT_EQ(s.rejected_touches, 1u);
  EXPECT_FALSE(s.fiducials[2].p_reference);
  EXPECT_NE(s.message.find("not on F-3"), std::string::npos) << s.message;
  const Eigen::Vector3d right = ph.in_reference(ph.fiducials[2].p_lps_mm);
  f.move(wrong, right, 0.5);
  f.hold(right, 1.3);
  s = w.status().registration;
  EXPECT_EQ(s.current, 3u);
  EXPECT_TRUE(s.fiducials[2].p_reference);
  ASSERT_TRUE(s.fre_mm);
  EXPECT_LT(*s.fre_mm, 0.2);
}

TEST(Workflow, AFitThatFailsOnCollinearFiducialsIsRefusedAndLearnsNothing) {
  // Three fiducials on one line: the rotation about it is not determined.
  const std::vector<PlanPoint> line{{"F-1", {0, 0, 0}}, {"F-2", {50, 0, 0}}, {"F-3", {100, 0, 0}}};
  bool called = false;
  Workflow w(line, {}, kTip, std::nullopt, {}, {.on_tip = {}, .on_registration = [&](const std::optional<Rigid3>&) { called = true; }});
  ASSERT_TRUE(w.start_registration());
  Feeder f{w};
  Eigen::Vector3d at(0, 0, 30);
  for (const auto& fiducial : line) {
    f.move(at, fiducial.p_lps_mm, 0.5);
    f.hold(fiducial.p_lps_mm, 1.3);
    at = fiducial.p_lps_mm;
  }
  const auto s = w.status();
  EXPECT_EQ(s.registration.state, StepState::refused);
  EXPECT_NE(s.registration.message.find("registration on 3 touches failed"), std::string::npos) << s.registration.message;
  EXPECT_FALSE(s.registered);
  EXPECT_FALSE(called);
}

TEST(Workflow, SkippingAndAcceptingEarly) {
  const Phantom ph;
  Workflow w(ph.fiducials, ph.targets, kTip, std::nullopt);
  EXPECT_FALSE(w.accept_registration()) << "no registration running";
  ASSERT_TRUE(w.start_registration());
  ASSERT_TRUE(w.skip_fiducial());  // F-1 cannot be reached
  Feeder f{w};
  Eigen::Vector3d at = ph.in_reference(ph.fiducials[1].p_lps_mm) + Eigen::Vector3d(0, 0, 30);
  for (std::size_t i = 1; i < 3; ++i) {
    const Eigen::Vector3d p = ph.in_reference(ph.fiducials[i].p_lps_mm);
    f.move(at, p, 0.5);
    f.hold(p, 1.3);
    at = p;
  }
  EXPECT_FALSE(w.accept_registration()) << "2 touches cannot register";
  const Eigen::Vector3d p = ph.in_reference(ph.fiducials[3].p_lps_mm);
  f.move(at, p, 0.5);
  f.hold(p, 1.3);
  ASSERT_TRUE(w.accept_registration());
  const auto s = w.status();
  EXPECT_EQ(s.registration.state, StepState::done);
  EXPECT_FALSE(s.registration.fiducials[0].p_reference);
  EXPECT_TRUE(s.registered);
}

TEST(Workflow, AccuracyCheckMeasuresTheErrorAtAKnownPoint) {
  const Phantom ph;
  // A registration 1.5 mm off along L: the check on a target must show it.
  Rigid3 off = ph.T_image_reference;
  off.translation() += Eigen::Vector3d(1.5, 0, 0);
  Workflow unregistered(ph.fiducials, ph.targets, kTip, std::nullopt);
  EXPECT_FALSE(unregistered.start_accuracy("T-1"));
  Workflow w(ph.fiducials, ph.targets, kTip, off);
  EXPECT_FALSE(w.start_accuracy("nowhere"));
  ASSERT_TRUE(w.start_accuracy("T-1"));
  Feeder f{w};
  const Eigen::Vector3d p = ph.in_reference(ph.targets[0].p_lps_mm);
  f.hold(p + Eigen::Vector3d(0, 40, 0), 2.0);  // resting elsewhere when the check starts: not a touch
  EXPECT_EQ(w.status().accuracy.state, StepState::running);
  f.move(p + Eigen::Vector3d(0, 40, 0), p, 0.5);
  f.hold(p, 1.3);
  const auto s = w.status();
  ASSERT_EQ(s.accuracy.state, StepState::done);
  ASSERT_EQ(s.accuracy.checks.size(), 1u);
  EXPECT_NEAR(s.accuracy.checks[0].error_mm, 1.5, 0.1);
  EXPECT_NEAR(s.accuracy.checks[0].error_lps.x(), 1.5, 0.1);
  EXPECT_EQ(s.active, Step::none);
}

TEST(Workflow, AnAccuracyTouchBeyondTheCaptureDistanceIsNotTaken) {
  const Phantom ph;
  Workflow w(ph.fiducials, ph.targets, kTip, ph.T_image_reference);
  ASSERT_TRUE(w.start_accuracy("T-1"));
  Feeder f{w};
  const Eigen::Vector3d p = ph.in_reference(ph.targets[0].p_lps_mm);
  // Held 16 mm from T-1 (the capture distance is 15 mm): not a touch of T-1, however long.
  const Eigen::Vector3d beyond = p + ph.T_image_reference.linear().transpose() * Eigen::Vector3d(16, 0, 0);
  f.hold(beyond, 3.0);
  EXPECT_EQ(w.status().accuracy.state, StepState::running);
  EXPECT_TRUE(w.status().accuracy.checks.empty());
  // 14 mm off counts, and says so: the check reports the error, it does not hide a large one.
  const Eigen::Vector3d within = p + ph.T_image_reference.linear().transpose() * Eigen::Vector3d(14, 0, 0);
  f.move(beyond, within, 0.3);
  f.hold(within, 1.3);
  const auto s = w.status();
  ASSERT_EQ(s.accuracy.state, StepState::done);
  ASSERT_EQ(s.accuracy.checks.size(), 1u);
  EXPECT_NEAR(s.accuracy.checks[0].error_mm, 14.0, 0.1);
  EXPECT_NEAR(s.accuracy.checks[0].error_lps.x(), 14.0, 0.1);
}

TEST(Workflow, AGoIcpThatFailsIsRefusedWithItsReason) {
  const Kidney& k = kidney();
  ASSERT_TRUE(k.surface.model && k.surface.field);
  WorkflowOptions options;
  options.go_icp.outlier_fraction = 0.9;  // Go-ICP takes 0 to 0.5: it refuses to run
  bool called = false;
  Workflow w({}, {}, kTip, std::nullopt, options, {.on_tip = {}, .on_registration = [&](const std::optional<Rigid3>&) { called = true; }});
  w.set_surface(k.surface);
  ASSERT_TRUE(w.start_trace());
  auto t = Clock::time_point{} + 100s;
  for (const auto& p : k.mesh.points) {
    w.observe(pose_with_tip_at(p), t);
    t += 10ms;
  }
  ASSERT_TRUE(w.finish_trace());
  ASSERT_TRUE(wait_for_search(w));
  const auto s = w.status();
  EXPECT_EQ(s.surface.state, StepState::refused);
  EXPECT_NE(s.surface.message.find("Go-ICP failed"), std::string::npos) << s.surface.message;
  EXPECT_NE(s.surface.message.find("0.9"), std::string::npos) << "the value refused is named: " << s.surface.message;
  EXPECT_FALSE(s.registered);
  EXPECT_FALSE(called);
  EXPECT_EQ(s.active, Step::none);
  EXPECT_TRUE(w.start_trace()) << "the session goes on";
}

TEST(Workflow, SurfaceTracingIsGatedOnCoverageThenRegisteredByGoIcp) {
  const Kidney& k = kidney();
  ASSERT_TRUE(k.surface.model && k.surface.field);
  Rigid3 T_image_reference = Rigid3::Identity();
  T_image_reference.linear() = so3_exp(Eigen::Vector3d(0.2, 0.9, -0.4));
  T_image_reference.translation() = Eigen::Vector3d(90, -30, 60);

  std::optional<Rigid3> learned;
  Workflow w({}, {}, kTip, std::nullopt, {}, {.on_tip = {}, .on_registration = [&](const std::optional<Rigid3>& T) { learned = T; }});
  EXPECT_FALSE(w.start_trace()) << "no surface yet";
  w.set_surface_error("nothing in the volume crosses 5000");
  const auto refused = w.start_trace();
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("crosses 5000"), std::string::npos) << refused.error().message;
  EXPECT_EQ(w.status().surface.message, "nothing in the volume crosses 5000");
  w.set_surface(k.surface);
  Eigen::Vector3d lo = k.mesh.points[0], hi = k.mesh.points[0];
  for (const auto& p : k.mesh.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  auto t = Clock::time_point{} + 100s;
  const auto trace = [&](double fraction_in_y) {
    for (const auto& p : k.mesh.points)
      if (p.y() < lo.y() + fraction_in_y * (hi.y() - lo.y())) {
        w.observe(pose_with_tip_at(T_image_reference.inverse() * p), t);
        t += 10ms;
      }
  };
  // A small patch: refused on coverage, with the number.
  ASSERT_TRUE(w.start_trace());
  trace(0.04);
  ASSERT_TRUE(w.finish_trace());
  auto s = w.status();
  EXPECT_EQ(s.surface.state, StepState::refused) << s.surface.message;
  EXPECT_NE(s.surface.message.find("%"), std::string::npos) << s.surface.message;
  std::printf("small patch: %s\n", s.surface.message.c_str());
  EXPECT_FALSE(learned);
  // Half the kidney: Go-ICP finds the pose without a starting guess.
  ASSERT_TRUE(w.start_trace());
  trace(0.55);
  ASSERT_TRUE(w.finish_trace());
  s = w.status();
  ASSERT_EQ(s.surface.state, StepState::computing) << s.surface.message;
  EXPECT_FALSE(w.start_pivot()) << "busy with the search";
  for (int i = 0; i < 1200 && w.status().surface.state == StepState::computing; ++i) std::this_thread::sleep_for(50ms);
  s = w.status();
  ASSERT_EQ(s.surface.state, StepState::done) << s.surface.message;
  ASSERT_TRUE(learned);
  EXPECT_TRUE(s.registered);
  EXPECT_EQ(s.registered_by, "surface");
  EXPECT_GT(*s.surface.coverage, 0.28);
  double worst = 0;
  for (const auto& p : k.mesh.points) worst = std::max(worst, (*learned * (T_image_reference.inverse() * p) - p).norm());
  EXPECT_LT(worst, 2.0) << "the largest error over the kidney";
}

// Left alone, the search registers (so the scene is one Go-ICP solves). Cancelled, its result is
// dropped and Go-ICP itself stops: the caller's progress callback (slowed by 1 ms a call; the search
// makes about a thousand) is called at most once after the cancel, where a cancel that does not
// reach the search would see it called until the search ends.
TEST(Workflow, CancellingASearchLeavesTheRegistrationAlone) {
  const Kidney& k = kidney();
  ASSERT_TRUE(k.surface.model && k.surface.field);
  Rigid3 T_reference_image = Rigid3::Identity();
  T_reference_image.linear() = so3_exp(Eigen::Vector3d(0.7, -0.9, 0.4).normalized() * 1.2);
  T_reference_image.translation() = Eigen::Vector3d(30, -10, 15);
  struct Outcome {
    int called = 0;
    int progress_calls = 0;
    int progress_calls_after_cancel = 0;
    WorkflowStatus status;
  };
  const auto search = [&](bool cancel) {
    std::atomic<int> called{0};
    std::atomic<int> progress_calls{0};
    WorkflowOptions options;
    options.go_icp.progress = [&](double) {
      ++progress_calls;
      std::this_thread::sleep_for(1ms);
      return true;
    };
    Workflow w({}, {}, kTip, std::nullopt, options, {.on_tip = {}, .on_registration = [&](const std::optional<Rigid3>&) { ++called; }});
    w.set_surface(k.surface);
    EXPECT_TRUE(w.start_trace());
    // The kidney traced with the reference turned 1.2 rad and moved 30 mm from the image, with
    // 0.4 mm of noise: the true pose fits with more error than the tolerance, so the search has
    // to prove it (with less, the first ICP already meets the tolerance and the search is over).
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.4);
    auto t = Clock::time_point{} + 100s;
    for (const auto& p : k.mesh.points) {
      const Eigen::Vector3d traced = T_reference_image * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      w.observe(pose_with_tip_at(traced), t);
      t += 10ms;
    }
    EXPECT_TRUE(w.finish_trace());
    EXPECT_TRUE(w.status().surface.search_running);
    Outcome out;
    if (cancel) {
      const auto started = std::chrono::steady_clock::now() + 60s;
      while (progress_calls == 0 && std::chrono::steady_clock::now() < started) std::this_thread::sleep_for(1ms);  // under way
      w.cancel();
      out.progress_calls_after_cancel = -progress_calls;
      EXPECT_EQ(w.status().surface.state, StepState::pending);
      EXPECT_TRUE(w.start_pivot()) << "a cancelled search does not hold the session: " << w.status().surface.message;
    }
    EXPECT_TRUE(wait_for_search(w)) << "the search thread did not end";
    out.called = called;
    out.progress_calls = progress_calls;
    out.progress_calls_after_cancel += progress_calls;
    out.status = w.status();
    return out;
  };
  const Outcome alone = search(false);
  EXPECT_EQ(alone.called, 1);
  EXPECT_EQ(alone.status.surface.state, StepState::done) << alone.status.surface.message;
  ASSERT_TRUE(alone.status.T_image_reference);
  double worst_mm = 0;  // over the kidney: each traced point mapped back next to where it was
  for (const auto& p : k.mesh.points) worst_mm = std::max(worst_mm, (*alone.status.T_image_reference * (T_reference_image * p) - p).norm());
  EXPECT_LT(worst_mm, 2.0);
  EXPECT_GT(alone.progress_calls, 10) << "the search reports its progress as it goes";
  const Outcome cancelled = search(true);
  EXPECT_EQ(cancelled.called, 0);
  EXPECT_GT(cancelled.progress_calls, 0);
  EXPECT_LE(cancelled.progress_calls_after_cancel, 1);
  EXPECT_FALSE(cancelled.status.registered);
  EXPECT_EQ(cancelled.status.active, Step::pivot);
  EXPECT_EQ(cancelled.status.surface.state, StepState::pending);
}

}  // namespace
}  // namespace ignav::navigation
