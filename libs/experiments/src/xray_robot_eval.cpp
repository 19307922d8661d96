// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/experiments/xray_robot_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include <fmt/format.h>

#include "ignav/calibration/hand_eye.hpp"
#include "ignav/calibration/pivot.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/core/statistics.hpp"
#include "ignav/registration/paired_point.hpp"
#include "ignav/robot/serial_arm.hpp"
#include "ignav/sim/spine_phantom.hpp"
#include "ignav/xray/component.hpp"
#include "ignav/xray/registration.hpp"
#include "plot.hpp"
#include "report.hpp"

namespace ignav::experiments {

using nlohmann::json;

namespace {

constexpr double deg = std::numbers::pi / 180;

Rigid3 pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

double axis_angle_deg(const Rigid3& a, const Rigid3& b) {
  return std::acos(std::clamp(a.linear().col(2).dot(b.linear().col(2)), -1.0, 1.0)) / deg;
}

/// An optical tracker's measurement of a marker body at T_true: each marker off by the FLE, the
/// body's pose fitted to them.
Rigid3 tracked(std::span<const Eigen::Vector3d> markers, const Rigid3& T_true, double fle_mm, std::mt19937& rng) {
  std::normal_distribution<double> n(0, fle_mm);
  std::vector<Eigen::Vector3d> seen;
  for (const auto& m : markers) seen.push_back(T_true * m + Eigen::Vector3d(n(rng), n(rng), n(rng)));
  return registration::fit_rigid(seen, markers);
}


/// The world (the CT's patient frame) and what stands in it.
struct Room {
  robot::SerialArm nominal, built;
  Rigid3 T_world_base, T_world_base_design;  // the true base, and where the robot's set-up drawing puts it
  Rigid3 X_true, X_design;                   // T_flange_guide
  std::vector<double> q_home{0, -std::numbers::pi / 2, std::numbers::pi / 2, -std::numbers::pi / 2, -std::numbers::pi / 2, 0};
};

/// The joints that put the guide at T_world_guide, as the robot's controller computes them from
/// what it believes (the nominal arm, the design's base and mounting).
Result<std::vector<double>> command(const Room& room, const Rigid3& T_world_guide, std::span<const double> seed) {
  auto s = robot::inverse_kinematics(room.nominal, room.T_world_base_design.inverse() * T_world_guide * room.X_design.inverse(), seed);
  if (!s) return std::unexpected(s.error());
  return s->q_rad;
}

/// Where the guide really is at joints q (the built arm, its true base and mounting).
Rigid3 guide_at(const Room& room, std::span<const double> q) { return room.T_world_base * *robot::forward_kinematics(room.built, q) * room.X_true; }

std::vector<CarmView> radial_views(const std::vector<double>& angles, const StandardViewGeometry& g) {
  std::vector<CarmView> views;
  for (const double a : angles) views.push_back(standard_view(fmt::format("{:g}", a), a, g));
  return views;
}

}  // namespace

Result<json> run_xray_robot_eval(const XrayRobotOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.calibration_poses < 4) return fail(Errc::invalid_argument, fmt::format("the hand-eye calibration needs 4 poses or more, not {}", o.calibration_poses));
  if (o.calibration_views < 2 || o.guidance_angles_deg.size() < 2) return fail(Errc::invalid_argument, "calibration and guidance need 2 views or more");
  sim::SpinePhantomOptions po;
  po.spacing_mm = Eigen::Vector3d::Constant(o.ct_spacing_mm);
  po.supersampling = 1;
  po.seed = o.seed;
  const auto progress = [&](double f, const std::string& what) {
    if (o.progress) o.progress(f, what);
  };
  progress(0, "the spine phantom");
  auto phantom = sim::spine_phantom(po);
  if (!phantom) return std::unexpected(phantom.error());
  std::vector<std::size_t> chosen;
  for (const auto& label : o.trajectories) {
    const auto& all = phantom->plan.trajectories;
    const auto it = std::find_if(all.begin(), all.end(), [&](const Trajectory& t) { return t.label == label; });
    if (it == all.end()) {
      std::string names;
      for (const auto& t : all) names += (names.empty() ? "" : ", ") + t.label;
      return fail(Errc::invalid_argument, fmt::format("no trajectory '{}'; there are: {}", label, names));
    }
    chosen.push_back(static_cast<std::size_t>(it - all.begin()));
  }
  if (chosen.empty())
    for (std::size_t i = 0; i < phantom->plan.trajectories.size(); ++i) chosen.push_back(i);
  auto mu = xray::attenuation(phantom->ct);
  if (!mu) return std::unexpected(mu.error());
  auto guide = xray::make_component(sim::drill_guide_mesh());
  if (!guide) return std::unexpected(guide.error());
  std::mt19937 rng(o.seed);

  // The room: the UR5 on the table at the patient's left, its base's z up (posterior, the patient
  // prone), the guide 120 mm out along the flange's z with its tip first.
  Room room;
  room.nominal = robot::ur5();
  room.built = robot::perturbed(room.nominal, o.arm_length_sd_mm, o.arm_angle_sd_rad, o.seed + 17);
  double zc = 0;
  for (const auto& v : phantom->vertebrae) zc += v.T_lps_vertebra.translation().z() / static_cast<double>(phantom->vertebrae.size());
  Eigen::Matrix3d Rb;
  Rb.col(0) = -Eigen::Vector3d::UnitX();
  Rb.col(1) = Eigen::Vector3d::UnitZ();
  Rb.col(2) = Eigen::Vector3d::UnitY();
  room.T_world_base_design = pose(Rb, Eigen::Vector3d(380, 0, zc));
  room.T_world_base = detail::perturbed(room.T_world_base_design, Eigen::Vector3d::Zero(), 3.0, 1.0, rng);
  room.X_design = pose(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), Eigen::Vector3d(0, 0, 120));
  room.X_true = detail::perturbed(room.X_design, Eigen::Vector3d::Zero(), 1.0, 1.0, rng);

  // ---- Hand-eye calibration: random poses about a point above L3, the guide in 8 radial views.
  const auto& l3 = phantom->vertebrae[std::min<std::size_t>(14, phantom->vertebrae.size() - 1)];
  Eigen::Matrix3d R_down;  // the guide's z up (posterior), its handle towards the head
  R_down.col(0) = Eigen::Vector3d::UnitZ();
  R_down.col(1) = Eigen::Vector3d::UnitX();
  R_down.col(2) = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d p0 = l3.T_lps_vertebra.translation() + Eigen::Vector3d(0, 70, 0);
  const Rigid3 T_carm_world_cal = pose(Eigen::Matrix3d::Identity(), -(p0 + Eigen::Vector3d(0, 45, 0)));  // the guide's middle at the isocentre
  std::vector<double> cal_angles;
  for (int k = 0; k < o.calibration_views; ++k) cal_angles.push_back(180.0 * k / o.calibration_views);
  const auto cal_views = radial_views(cal_angles, o.calibration_geometry);
  std::vector<Rigid3> G, C_inverse;
  std::uniform_real_distribution<double> cube(-0.5 * o.calibration_cube_mm, 0.5 * o.calibration_cube_mm), tilt(0, o.calibration_tilt_deg);
  for (int i = 0; i < o.calibration_poses; ++i) {
    progress(0.3 * i / o.calibration_poses, "hand-eye calibration");
    const Rigid3 wanted = pose(so3_exp(detail::random_direction(rng) * tilt(rng) * deg) * R_down, p0 + Eigen::Vector3d(cube(rng), cube(rng), cube(rng)));
    auto q = command(room, wanted, room.q_home);
    if (!q) return fail(q.error(), fmt::format("calibration pose {}: ", i + 1));
    const Rigid3 T_carm_guide = T_carm_world_cal * guide_at(room, *q);
    const sim::PlacedComponent placed{&*guide, T_carm_guide};
    sim::CarmExposure e = o.exposure;
    e.seed = o.exposure.seed + static_cast<std::uint32_t>(i);
    auto shots = sim::simulate_radiographs(nullptr, Rigid3::Identity(), std::span(&placed, 1), cal_views, e);
    if (!shots) return std::unexpected(shots.error());
    std::vector<xray::XrayView> xv;
    for (std::size_t k = 0; k < cal_views.size(); ++k) xv.push_back({cal_views[k], (*shots)[k].radiograph});
    xray::ComponentRegistrationOptions co;
    co.seed = o.seed + static_cast<std::uint32_t>(i);
    auto found = xray::register_component(*guide, xv, {}, detail::perturbed(T_carm_guide, Eigen::Vector3d::Zero(), o.guide_start_mm, o.guide_start_deg, rng), co);
    if (!found) return fail(found.error(), fmt::format("calibration pose {}: ", i + 1));
    G.push_back(*robot::forward_kinematics(room.nominal, *q));  // what the robot reports
    C_inverse.push_back(found->T_carm_component.inverse());     // T_guide_carm
  }
  json methods = json::array();
  std::optional<calibration::HandEyeMethod> best_method;
  double best_loo = std::numeric_limits<double>::infinity();
  Rigid3 X = room.X_design;
  for (const auto m : calibration::all_hand_eye_methods()) {
    auto r = calibration::calibrate_hand_eye(G, C_inverse, m);
    auto loo = calibration::hand_eye_leave_one_out_mm(G, C_inverse, m);
    if (!r || !loo) {
      methods.push_back({{"method", std::string(calibration::to_string(m))}, {"error", !r ? r.error().message : loo.error().message}});
      continue;
    }
    const json l = detail::summary_of(*loo);
    methods.push_back({{"method", std::string(calibration::to_string(m))},
                       {"X_tip_error_mm", (r->T_gripper_camera.translation() - room.X_true.translation()).norm()},
                       {"X_axis_error_deg", axis_angle_deg(r->T_gripper_camera, room.X_true)},
                       {"leave_one_out_mm", {{"mean", l["mean"]}, {"max", l["max"]}}}});
    if (l["mean"].get<double>() < best_loo) {
      best_loo = l["mean"].get<double>();
      best_method = m;
      X = r->T_gripper_camera;
    }
  }
  if (!best_method) return fail(Errc::ill_conditioned, "no hand-eye solver succeeded on the calibration poses");

  // ---- The tracker baseline's set-up: the tracker 1.4 m from the spine, looking at it; fiducials
  // around the lumbar spine only; the guide's marker calibrated by pivoting and spinning.
  const Eigen::Vector3d tracker_at(0, 1000, zc + 1000);
  Eigen::Matrix3d Rt;
  Rt.col(2) = (Eigen::Vector3d(0, 0, zc) - tracker_at).normalized();
  Rt.col(0) = Eigen::Vector3d::UnitX();
  Rt.col(1) = Rt.col(2).cross(Rt.col(0));
  const Rigid3 T_tracker_world = pose(Rt, tracker_at).inverse();
  std::vector<Eigen::Vector3d> fid_ct, fid_tracker;
  std::normal_distribution<double> ct_noise(0, o.ct_fle_mm), pointer_noise(0, o.tracker_fle_mm);
  for (std::size_t k = 12; k < phantom->vertebrae.size(); ++k) {  // L1 to L5
    const auto& v = phantom->vertebrae[k];
    std::vector<Eigen::Vector3d> points{v.spinous_tip_lps_mm};
    if (k % 2 == 1) points.insert(points.end(), v.transverse_tips_lps_mm.begin(), v.transverse_tips_lps_mm.end());
    for (const auto& p : points) {
      fid_ct.push_back(p + Eigen::Vector3d(ct_noise(rng), ct_noise(rng), ct_noise(rng)));
      fid_tracker.push_back(T_tracker_world * p + Eigen::Vector3d(pointer_noise(rng), pointer_noise(rng), pointer_noise(rng)));
    }
  }
  auto fiducial_registration = registration::register_paired_points(fid_tracker, fid_ct);
  if (!fiducial_registration) return fail(fiducial_registration.error(), "the tracker baseline's fiducials: ");
  const Rigid3 T_tracker_ct = fiducial_registration->T_fixed_moving;
  // The marker body on the guide's handle (its frame the guide's); pivot about the tip, spin about the cannula.
  const std::vector<Eigen::Vector3d> markers{{40, -20, 95}, {40, 30, 105}, {85, 10, 100}, {70, -35, 120}};
  const Rigid3 pivot_place = T_tracker_world * pose(R_down, p0);
  std::vector<Rigid3> pivoting, spinning;
  for (int k = 0; k < 80; ++k) {
    const Rigid3 about_tip = pivot_place * pose(so3_exp(detail::random_direction(rng) * 25 * deg * std::uniform_real_distribution<double>(0.2, 1)(rng)), Eigen::Vector3d::Zero());
    pivoting.push_back(tracked(markers, about_tip, o.tracker_fle_mm, rng));
    const Rigid3 spun = pivot_place * pose(Eigen::AngleAxisd(std::numbers::pi * k / 80, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d::Zero());
    spinning.push_back(tracked(markers, spun, o.tracker_fle_mm, rng));
  }
  auto pivot = calibration::calibrate_pivot(pivoting);
  if (!pivot) return fail(pivot.error(), "the tracker baseline's pivot calibration: ");
  auto axis = calibration::calibrate_axis(spinning);
  if (!axis) return fail(axis.error(), "the tracker baseline's axis calibration: ");
  Eigen::Vector3d z = axis->direction_tool.dot(Eigen::Vector3d::UnitZ()) < 0 ? Eigen::Vector3d(-axis->direction_tool) : axis->direction_tool;
  const Eigen::Vector3d x_axis = (Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z).normalized();
  Eigen::Matrix3d Rm;
  Rm << x_axis, z.cross(x_axis), z;
  const Rigid3 T_marker_guide = pose(Rm, pivot->p_tool_tip);

  // ---- Guidance, trajectory by trajectory.
  const auto guidance_views = radial_views(o.guidance_angles_deg, o.guidance_geometry);
  json rows = json::array();
  std::vector<double> kc_tip, kc_axis, tr_tip, tr_axis, xs;
  std::vector<std::string> names;
  for (std::size_t n = 0; n < chosen.size(); ++n) {
    const Trajectory& t = phantom->plan.trajectories[chosen[n]];
    progress(0.3 + 0.7 * static_cast<double>(n) / static_cast<double>(chosen.size()), t.label);
    const auto& v = phantom->vertebrae[chosen[n]];
    const Rigid3 planned = sim::drill_guide_on(t, o.stand_off_mm, 0.0);
    // The C-arm at the vertebra (30 mm posterior of its body, so the guide is in view too), placed as it was.
    const Rigid3 T_carm_ct = detail::perturbed(pose(Eigen::Matrix3d::Identity(), -(v.T_lps_vertebra.translation() + Eigen::Vector3d(0, 30, 0))),
                                       v.T_lps_vertebra.translation(), 5.0, 2.0, rng);
    auto q_approach = command(room, sim::drill_guide_on(t, o.stand_off_mm + 20, 0.0), room.q_home);
    if (!q_approach) return fail(q_approach.error(), fmt::format("{}: the approach: ", t.label));
    const Rigid3 T_carm_guide = T_carm_ct * guide_at(room, *q_approach);
    const sim::PlacedComponent placed{&*guide, T_carm_guide};
    sim::CarmExposure e = o.exposure;
    e.seed = o.exposure.seed + 1000 + static_cast<std::uint32_t>(n);
    auto shots = sim::simulate_radiographs(&*mu, T_carm_ct, std::span(&placed, 1), guidance_views, e);
    if (!shots) return std::unexpected(shots.error());
    std::vector<xray::XrayView> xv;
    for (std::size_t k = 0; k < guidance_views.size(); ++k) xv.push_back({guidance_views[k], (*shots)[k].radiograph});
    // The patient, about the isocentre, from where the C-arm's set-up puts it.
    const Rigid3 patient_start = detail::perturbed(T_carm_ct, v.T_lps_vertebra.translation(), o.patient_start_mm, o.patient_start_deg, rng);
    xray::Registration3d2dOptions ro;
    ro.rotation_centre_lps_mm = patient_start.inverse() * Eigen::Vector3d::Zero();
    ro.seed = o.seed + static_cast<std::uint32_t>(n);
    ro.levels = {4, 2};  // the pyramid these numbers were measured with (at 256^2 also the views' default)
    ro.search_mm = o.patient_search_mm;
    ro.search_deg = o.patient_search_deg;
    auto patient = xray::register_3d2d(*mu, xv, patient_start, ro);
    if (!patient) return fail(patient.error(), fmt::format("{}: the patient: ", t.label));
    std::vector<Radiograph> backgrounds;
    for (const auto& view : guidance_views) backgrounds.push_back(*xray::render_drr(*mu, view, patient->T_carm_ct));
    xray::ComponentRegistrationOptions co;
    co.seed = o.seed + static_cast<std::uint32_t>(n);
    auto found = xray::register_component(*guide, xv, backgrounds, detail::perturbed(T_carm_guide, Eigen::Vector3d::Zero(), o.guide_start_mm, o.guide_start_deg, rng), co);
    if (!found) return fail(found.error(), fmt::format("{}: the guide: ", t.label));
    // The robot in the C-arm's frame, then the study's eq. 3: the flange that puts the guide on the plan.
    const Rigid3 G_approach = *robot::forward_kinematics(room.nominal, *q_approach);
    const Rigid3 T_carm_base = found->T_carm_component * X.inverse() * G_approach.inverse();
    const Rigid3 T_base_flange = T_carm_base.inverse() * patient->T_carm_ct * planned * X.inverse();
    auto q = robot::inverse_kinematics(room.nominal, T_base_flange, *q_approach);
    if (!q) return fail(q.error(), fmt::format("{}: the planned pose: ", t.label));
    const Rigid3 reached = guide_at(room, q->q_rad);
    // The tracker baseline: servoed until the tracked guide matches the plan.
    const Rigid3 M_wanted = T_tracker_ct * planned * T_marker_guide.inverse();
    const Rigid3 error = tracked(markers, M_wanted, o.tracker_fle_mm, rng) * M_wanted.inverse();
    const Rigid3 tracker_reached = T_tracker_world.inverse() * error.inverse() * M_wanted;  // the marker frame is the guide's
    const double kt = (reached.translation() - planned.translation()).norm(), ka = axis_angle_deg(reached, planned);
    const double tt = (tracker_reached.translation() - planned.translation()).norm(), ta = axis_angle_deg(tracker_reached, planned);
    kc_tip.push_back(kt);
    kc_axis.push_back(ka);
    tr_tip.push_back(tt);
    tr_axis.push_back(ta);
    xs.push_back(static_cast<double>(chosen[n]));
    names.push_back(v.name);
    rows.push_back({{"label", t.label},
                    {"kc",
                     {{"tip_mm", kt},
                      {"axis_deg", ka},
                      {"patient_target_mm", (patient->T_carm_ct * t.target_lps_mm - T_carm_ct * t.target_lps_mm).norm()},
                      {"guide_tip_mm", (found->T_carm_component.translation() - T_carm_guide.translation()).norm()},
                      {"patient_seconds", patient->seconds},
                      {"guide_seconds", found->seconds}}},
                    {"tracker", {{"tip_mm", tt}, {"axis_deg", ta}}}});
  }
  const json kc{{"tip_mm", detail::summary_of(kc_tip)}, {"axis_deg", detail::summary_of(kc_axis)}}, tracker{{"tip_mm", detail::summary_of(tr_tip)}, {"axis_deg", detail::summary_of(tr_axis)}};
  const bool met = kc["tip_mm"]["mean"].get<double>() <= 1.5 && kc["axis_deg"]["mean"].get<double>() <= 1.0 &&
                   kc["tip_mm"]["mean"].get<double>() < tracker["tip_mm"]["mean"].get<double>();
  const auto plot = [&](const std::filesystem::path& file, const std::string& what, const std::vector<double>& a, const std::vector<double>& b) -> Result<void> {
    if (file.empty()) return {};
    detail::LinePlot p;
    p.title = fmt::format("{} per vertebra: known-component X-ray guidance vs optical tracker", what);
    p.x_label = "vertebra";
    p.y_label = what;
    p.x_ticks = xs;
    p.x_tick_labels = names;
    return detail::write_line_plot(file, p, {{"KC-Reg", {200, 60, 30}, xs, a, true}, {"tracker", {40, 120, 230}, xs, b, true}});
  };
  if (auto ok = plot(o.tip_plot, "TRE_x (mm)", kc_tip, tr_tip); !ok) return std::unexpected(ok.error());
  if (auto ok = plot(o.axis_plot, "TRE_phi (deg)", kc_axis, tr_axis); !ok) return std::unexpected(ok.error());
  progress(1, "done");
  return json{{"calibration", {{"poses", o.calibration_poses}, {"views", o.calibration_views}, {"methods", methods},
                               {"used", std::string(calibration::to_string(*best_method))}}},
              {"tracker_setup", {{"fiducials", fid_ct.size()}, {"fre_mm", fiducial_registration->fre_mm}, {"pivot_rms_mm", pivot->rms_mm}}},
              {"trajectories", rows},
              {"summary", {{"kc", kc}, {"tracker", tracker}}},
              {"targets", {{"tip_mm", 1.5}, {"axis_deg", 1.0}, {"met", met}}},
              {"study", {{"kc", "tip 1.51 +- 0.51 mm, axis 1.01 +- 0.92 deg"}, {"tracker", "tip 2.17 +- 0.89 mm, axis 0.94 +- 0.48 deg"}}},
              {"plots", {o.tip_plot.string(), o.axis_plot.string()}},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
}

}  // namespace ignav::experiments
