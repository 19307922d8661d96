// SPDX-License-Identifier: BSD-3-Clause
// The X-ray registration followed as it runs (what `register xray --view` serves): on a small
// simulated spine dataset, every run of the patient's search and then the component's reports,
// the best poses end at the result, the overlays are PNGs of the views' sizes, the component's
// mesh lands where the truth puts it in the CT; a stop before the end fails as cancelled, and bad
// requests are named.
#include "ignav/tasks/xray_workflow.hpp"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "../../io/tests/temp_dir.hpp"
#include "ignav/io/transform_io.hpp"

namespace ignav::tasks {
namespace {

using io::testing::TempDir;

struct Dataset {
  TempDir dir;
  XrayRegistrationTaskOptions options;
  Rigid3 T_ct_component_true;
  Dataset() {
    SpineXrayTaskOptions s;
    s.out = dir.path() / "sx";
    s.phantom.first = 13;  // L2
    s.phantom.last = 14;   // L3
    s.phantom.spacing_mm = Eigen::Vector3d::Constant(2.0);
    s.geometry.size_px = {128, 128};
    s.geometry.pixel_mm = {2.4, 2.4};
    auto r = simulate_spine_xray(s);
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    options.ct = s.out / "ct.nrrd";
    options.geometry = s.out / "geometry.json";
    options.component = s.out / "drill_guide.stl";
    options.component_init = s.out / "T_carm_component_start.txt";
    options.out = dir.path() / "out";
    options.registration.search_mm = 10;
    options.registration.search_deg = 5;
    options.registration.global_restarts = 2;
    const auto truth = (*r)["T_carm_component"];
    Eigen::Matrix4d T_carm_ct, T_carm_component;
    for (int i = 0; i < 16; ++i) {
      T_carm_ct(i / 4, i % 4) = (*r)["T_carm_ct"][static_cast<std::size_t>(i)].get<double>();
      T_carm_component(i / 4, i % 4) = truth[static_cast<std::size_t>(i)].get<double>();
    }
    T_ct_component_true = Rigid3(T_carm_ct.inverse() * T_carm_component);
  }
};

TEST(XrayWorkflow, ReportsEachRunAndEndsAtTheResult) {
  Dataset d;
  int reports = 0;
  d.options.registration.progress = [&](const xray::SearchProgress&) { ++reports; };  // the caller's own callback still runs
  auto flow = XrayWorkflow::create(d.options);
  ASSERT_TRUE(flow) << flow.error().message;
  EXPECT_EQ((*flow)->state().phase, XrayPhase::loaded);
  EXPECT_EQ((*flow)->inputs().views.size(), 3u);
  // Before it runs, the best is the start, and the given start of the component.
  const auto early = (*flow)->component_in_ct();
  ASSERT_TRUE(early) << early.error().message;
  auto before = (*flow)->overlay(0, true);
  ASSERT_TRUE(before) << before.error().message;
  const auto done = (*flow)->wait();
  ASSERT_TRUE(done) << done.error().message;
  const auto s = (*flow)->state();
  EXPECT_EQ(s.phase, XrayPhase::done);
  EXPECT_GT(reports, 2);
  EXPECT_GE(s.revision, reports + 2) << "each run of both searches moves the revision";
  ASSERT_TRUE(s.search);
  EXPECT_EQ(s.search->level + 1, s.search->levels);
  EXPECT_FALSE(s.result.is_null());
  // The state's poses are the result's (what the files say).
  auto written = io::read_matrices(d.options.out / "T_carm_ct.txt");
  ASSERT_TRUE(written);
  EXPECT_TRUE(s.T_carm_ct.matrix().isApprox(written->front(), 1e-6));
  // The component's mesh in the CT where the truth puts it (its centre; 2 mm voxels, 2.4 mm pixels).
  auto mesh = (*flow)->component_in_ct();
  ASSERT_TRUE(mesh) << mesh.error().message;
  const auto& model = (*flow)->inputs().component->mesh;
  ASSERT_EQ(mesh->points.size(), model.points.size());
  Eigen::Vector3d found = Eigen::Vector3d::Zero(), truth = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < model.points.size(); ++i) {
    found += mesh->points[i] / static_cast<double>(model.points.size());
    truth += d.T_ct_component_true * model.points[i] / static_cast<double>(model.points.size());
  }
  EXPECT_LT((found - truth).norm(), 1.5) << found.transpose() << " vs " << truth.transpose();
  // The overlays: PNGs of the views' size, the best one different from the start's.
  for (const bool at_start : {true, false}) {
    auto png = (*flow)->overlay(1, at_start);
    ASSERT_TRUE(png) << png.error().message;
    const cv::Mat image = cv::imdecode(cv::Mat(1, static_cast<int>(png->size()), CV_8U, png->data()), cv::IMREAD_COLOR);
    EXPECT_EQ(image.cols, (*flow)->inputs().views[1].image.columns);
    EXPECT_EQ(image.rows, (*flow)->inputs().views[1].image.rows);
  }
  EXPECT_NE(*(*flow)->overlay(0, false), *before);
  EXPECT_EQ(*(*flow)->overlay(0, true), *before) << "the start's overlay does not move";
  const auto missing = (*flow)->overlay(3, false);
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("there is no view 3"), std::string::npos) << missing.error().message;
}

TEST(XrayWorkflow, AStopFailsAsCancelledAndBadInputIsRefusedFirst) {
  Dataset d;
  auto flow = XrayWorkflow::create(d.options);
  ASSERT_TRUE(flow) << flow.error().message;
  (*flow)->stop();
  const auto r = (*flow)->wait();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, Errc::cancelled);
  EXPECT_EQ((*flow)->state().phase, XrayPhase::failed);
  EXPECT_FALSE(std::filesystem::exists(d.options.out / "T_carm_ct.txt")) << "nothing is written for a registration that did not finish";

  XrayRegistrationTaskOptions bad = d.options;
  bad.component.clear();
  const auto no_component = XrayWorkflow::create(bad);
  ASSERT_FALSE(no_component);
  EXPECT_NE(no_component.error().message.find("--component"), std::string::npos) << no_component.error().message;
  bad = d.options;
  bad.geometry = d.dir.path() / "none.json";
  EXPECT_FALSE(XrayWorkflow::create(bad));
}

}  // namespace
}  // namespace ignav::tasks
