// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/experiments/needle_robot_eval.hpp"

#include <chrono>
#include <cmath>
#include <mutex>
#include <numbers>
#include <random>
#include <string>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "ignav/core/rigid.hpp"
#include "ignav/registration/study_baseline.hpp"
#include "ignav/sim/needle_holder.hpp"
#include "ignav/tasks/detect.hpp"
#include "report.hpp"

namespace ignav::experiments {

using nlohmann::json;

namespace {

struct Scan {
  std::size_t group = 0, position = 0;  ///< position 0: home
  robot::Joints joints{};
  Rigid3 T_lps_holder_true = Rigid3::Identity();
  // What the detection gave.
  bool found = false;
  std::string error;
  Rigid3 T_lps_holder = Rigid3::Identity();
  std::size_t candidates = 0, matched = 0, correct = 0;
  std::size_t baseline_correct = 0;  ///< the study's own labelling (study_baseline.hpp) of the same candidates
  double baseline_tip_error_mm = 0;
  double rms_mm = 0, max_bead_error_mm = 0, tip_error_mm = 0, seconds = 0;
};

/// The robot as it stands in group g: a few degrees and millimetres from the nominal placement.
Rigid3 placement(const sim::NeedleHolderCtOptions& scene, std::size_t g, std::uint32_t seed) {
  if (g == 0) return sim::robot_on_table(scene);
  std::mt19937 rng(seed * 7919u + static_cast<std::uint32_t>(g));
  std::normal_distribution<double> deg(0.0, 3.0), mm(0.0, 4.0);
  Rigid3 shift = Rigid3::Identity();
  shift.linear() = so3_exp(Eigen::Vector3d(deg(rng), deg(rng), deg(rng)) * std::numbers::pi / 180);
  shift.translation() = Eigen::Vector3d(mm(rng), mm(rng), mm(rng));
  return shift * sim::robot_on_table(scene);
}

void detect(Scan& s, const sim::NeedleHolderCtOptions& scene, double tolerance_mm, double tip_mm) {
  auto ct = sim::needle_holder_ct(scene);
  if (!ct) {
    s.error = ct.error().message;
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  tasks::DetectFiducialsOptions find;
  find.tolerance_mm = tolerance_mm;
  auto h = tasks::find_holder(ct->ct, scene.beads_holder_mm, find);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!h) {
    s.error = h.error().message;
    return;
  }
  s.found = true;
  s.T_lps_holder = h->match.T_candidates_model;
  s.candidates = h->detection.beads.size();
  s.matched = h->match.matched;
  s.rms_mm = h->match.rms_mm;
  for (std::size_t j = 0; j < scene.beads_holder_mm.size(); ++j) {
    const int c = h->match.correspondence[j];
    if (c < 0) continue;
    const double e = (h->detection.beads[static_cast<std::size_t>(c)].p_lps_mm - ct->beads_lps_mm[j]).norm();
    s.max_bead_error_mm = std::max(s.max_bead_error_mm, e);
    if (e < 0.5 * scene.bead_diameter_mm) ++s.correct;  // the right bead: the next one is millimetres away
  }
  const Eigen::Vector3d tip(0, 0, -tip_mm);
  s.tip_error_mm = (s.T_lps_holder * tip - s.T_lps_holder_true * tip).norm();
  std::vector<Eigen::Vector3d> candidates;
  for (const auto& b : h->detection.beads) candidates.push_back(b.p_lps_mm);
  if (auto base = registration::principal_axis_match(candidates, scene.beads_holder_mm, tolerance_mm)) {
    for (std::size_t j = 0; j < scene.beads_holder_mm.size(); ++j) {
      const int c = base->correspondence[j];
      if (c >= 0 && (candidates[static_cast<std::size_t>(c)] - ct->beads_lps_mm[j]).norm() < 0.5 * scene.bead_diameter_mm) ++s.baseline_correct;
    }
    s.baseline_tip_error_mm = (base->T_candidates_model * tip - s.T_lps_holder_true * tip).norm();
  }
}


}  // namespace

Result<json> run_needle_robot_eval(const NeedleRobotEvalOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.groups == 0) return fail(Errc::invalid_argument, "--groups must be at least 1");
  if (o.dimensions[0] == 0 || o.dimensions[1] == 0 || o.dimensions[2] == 0 || !(o.spacing_mm.minCoeff() > 0))
    return fail(Errc::invalid_argument, "the scan needs voxels: dimensions and spacing must be positive");
  if (!(o.tolerance_mm >= 0) || !std::isfinite(o.tolerance_mm))
    return fail(Errc::invalid_argument, fmt::format("the tolerance {} mm must be finite, >= 0", o.tolerance_mm));
  if (!(o.tip_mm >= 0) || !std::isfinite(o.tip_mm)) return fail(Errc::invalid_argument, fmt::format("the tip distance {} mm must be finite, >= 0", o.tip_mm));
  const robot::NeedleRobotGeometry g;
  std::vector<robot::Joints> poses{{0, 0, 0, 0}};
  for (const auto& q : o.positions) {
    if (const auto limits = robot::check_limits(g, q); !limits.within)
      return fail(Errc::invalid_argument, fmt::format("a known position is outside the robot's limits: {}", limits.reason));
    poses.push_back(q);
  }
  sim::NeedleHolderCtOptions base;
  base.dimensions = o.dimensions;
  base.spacing_mm = o.spacing_mm;
  base.bead_build_error_mm = o.bead_build_error_mm;
  base.build_seed = o.seed;
  std::vector<Scan> scans;
  std::vector<Rigid3> robots;
  for (std::size_t grp = 0; grp < o.groups; ++grp) {
    robots.push_back(placement(base, grp, o.seed));
    for (std::size_t p = 0; p < poses.size(); ++p) {
      Scan s;
      s.group = grp;
      s.position = p;
      s.joints = poses[p];
      s.T_lps_holder_true = robots.back() * robot::holder_pose(g, poses[p]);
      scans.push_back(s);
    }
  }
  const double tolerance = o.tolerance_mm > 0 ? o.tolerance_mm : std::max(0.5, 4.0 * o.bead_build_error_mm);
  std::mutex progress_mutex;
  std::size_t done = 0;
  tbb::parallel_for(std::size_t{0}, scans.size(), [&](std::size_t i) {
    sim::NeedleHolderCtOptions scene = base;
    scene.T_lps_holder = scans[i].T_lps_holder_true;
    scene.seed = o.seed + static_cast<std::uint32_t>(i) * 101u;
    detect(scans[i], scene, tolerance, o.tip_mm);
    std::lock_guard lock(progress_mutex);
    ++done;
    if (o.progress) o.progress(static_cast<double>(done) / static_cast<double>(scans.size()));
  });

  json rows = json::array();
  std::vector<double> rms, tip, motion_tip, motion_angle, seconds;
  std::size_t all_found = 0, all_correct = 0, baseline_all_correct = 0;
  const std::size_t n_beads = base.beads_holder_mm.size();
  const Eigen::Vector3d tip_point(0, 0, -o.tip_mm);
  for (const auto& s : scans) {
    json row{{"group", s.group + 1},
             {"position", s.position == 0 ? std::string("home") : fmt::format("P{}", s.position)},
             {"joints_mm", s.joints}};
    if (!s.found) {
      row["error"] = s.error;
      rows.push_back(row);
      continue;
    }
    row.update(json{{"candidates", s.candidates},
                    {"matched", s.matched},
                    {"correct", s.correct},
                    {"rms_mm", s.rms_mm},
                    {"max_bead_error_mm", s.max_bead_error_mm},
                    {"tip_error_mm", s.tip_error_mm},
                    {"detect_seconds", s.seconds},
                    {"baseline", {{"correct", s.baseline_correct}, {"tip_error_mm", s.baseline_tip_error_mm}}}});
    all_found += s.matched == n_beads ? 1 : 0;
    all_correct += s.correct == n_beads ? 1 : 0;
    baseline_all_correct += s.baseline_correct == n_beads ? 1 : 0;
    rms.push_back(s.rms_mm);
    tip.push_back(s.tip_error_mm);
    seconds.push_back(s.seconds);
    const Scan& home = scans[s.group * poses.size()];
    if (s.position > 0 && home.found) {
      // Both motions in the home holder's frame: what the two scans say, and what the joints say.
      const Rigid3 registered = home.T_lps_holder.inverse() * s.T_lps_holder;
      const Rigid3 commanded = robot::holder_pose(g, robot::Joints{0, 0, 0, 0}).inverse() * robot::holder_pose(g, s.joints);
      const double tip_err = (registered * tip_point - commanded * tip_point).norm();
      const double angle = rotation_angle_rad(registered, commanded) * 180 / std::numbers::pi;
      row["motion"] = {{"commanded_mm", commanded.translation().norm()},
                       {"commanded_deg", rotation_angle_rad(commanded.linear()) * 180 / std::numbers::pi},
                       {"translation_error_mm", (registered.translation() - commanded.translation()).norm()},
                       {"angle_error_deg", angle},
                       {"tip_error_mm", tip_err}};
      motion_tip.push_back(tip_err);
      motion_angle.push_back(angle);
    }
    rows.push_back(row);
  }
  return json{{"scans", rows},
              {"summary",
               {{"scans", scans.size()},
                {"detected", rms.size()},
                {"all_found", all_found},
                {"all_correct", all_correct},
                {"baseline_all_correct", baseline_all_correct},
                {"rms_mm", detail::summary_of(rms)},
                {"tip_error_mm", detail::summary_of(tip)},
                {"motion_tip_error_mm", detail::summary_of(motion_tip)},
                {"motion_angle_error_deg", detail::summary_of(motion_angle)},
                {"detect_seconds", detail::summary_of(seconds)}}},
              {"study", {{"scans", 12}, {"registered", 12}, {"rms_mm", "0.298 +- 0.018"}, {"seconds_per_scan", 30}}},
              {"bead_build_error_mm", o.bead_build_error_mm},
              {"tolerance_mm", tolerance},
              {"dimensions", o.dimensions},
              {"spacing_mm", {o.spacing_mm.x(), o.spacing_mm.y(), o.spacing_mm.z()}},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
}

}  // namespace ignav::experiments
