// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/summaries.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <vector>

namespace ignav::tasks {

using nlohmann::json;

std::string calibrate_camera_summary(const json& r, const std::filesystem::path& out_path) {
  std::string out;
  out += fmt::format("fx {:.3f}  fy {:.3f}  cx {:.3f}  cy {:.3f} px\n", r["fx"].get<double>(), r["fy"].get<double>(),
                     r["cx"].get<double>(), r["cy"].get<double>());
  out += fmt::format("distortion {}\n", fmt::join(r["distortion"].get<std::vector<double>>(), " "));
  out += fmt::format("RMS reprojection error {:.3f} px over {} views\n", r["rms_px"].get<double>(),
                     r["views_used"].size());
  for (const auto& v : r["views_used"]) {
    out += fmt::format("  {:<40} {:.3f} px\n", v["image"].get<std::string>(), v["rms_px"].get<double>());
  }
  for (const auto& v : r["views_rejected"]) {
    out += fmt::format("  {:<40} not used: {}\n", v["image"].get<std::string>(), v["reason"].get<std::string>());
  }
  if (!out_path.empty()) out += fmt::format("wrote {}\n", out_path.string());
  return out;
}

std::string calibrate_pivot_summary(const json& r, const std::filesystem::path& out_path) {
  std::string out;
  const auto v = [](const json& a) {
    return fmt::format("({:.3f}, {:.3f}, {:.3f})", a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  };
  out += fmt::format("tip in the tool frame {} mm\npivot in the tracker frame {} mm\n", v(r["p_tool_tip_mm"]),
                     v(r["p_tracker_pivot_mm"]));
  out += fmt::format("RMS {:.3f} mm over {} of {} poses ({}), rotation span {:.1f} deg about the second axis{}\n",
                     r["rms_mm"].get<double>(), r["poses_used"].get<std::size_t>(), r["poses_read"].get<std::size_t>(),
                     r["method"].get<std::string>(), r["rotation_span_deg"].get<double>(),
                     r["frames_skipped"].get<std::size_t>()
                         ? fmt::format("; {} frames without the transform", r["frames_skipped"].get<std::size_t>())
                         : "");
  if (!out_path.empty()) out += fmt::format("wrote {}\n", out_path.string());
  return out;
}

std::string calibrate_axis_summary(const json& r) {
  std::string out;
  out += fmt::format(
      "axis direction (tool) ({:.4f}, {:.4f}, {:.4f}) through ({:.3f}, {:.3f}, {:.3f}) mm; RMS {:.3f} mm, {:.2f} deg; "
      "spin {:.0f} deg over {} poses\n",
      r["direction_tool"][0].get<double>(), r["direction_tool"][1].get<double>(), r["direction_tool"][2].get<double>(),
      r["point_tool_mm"][0].get<double>(), r["point_tool_mm"][1].get<double>(), r["point_tool_mm"][2].get<double>(),
      r["rms_mm"].get<double>(), r["rms_axis_deg"].get<double>(), r["rotation_span_deg"].get<double>(),
      r["poses_used"].get<std::size_t>());
  return out;
}

std::string calibrate_hand_eye_summary(const json& r, const std::filesystem::path& out_path) {
  std::string out;
  out += fmt::format("{} stations\n", r["stations"].get<std::size_t>());
  for (const auto& s : r["solvers"]) {
    const auto& T = s["T_gripper_camera"];
    out += fmt::format("  {:<16} t = ({:8.3f}, {:8.3f}, {:8.3f}) mm  residual {:.3f} deg, {:.3f} mm",
                       s["method"].get<std::string>(), T[3].get<double>(), T[7].get<double>(), T[11].get<double>(),
                       s["rotation_rms_deg"].get<double>(), s["translation_rms_mm"].get<double>());
    if (s.contains("leave_one_out_mm")) {
      out += fmt::format("  leave-one-out median {:.3f}, p95 {:.3f}, max {:.3f} mm",
                         s["leave_one_out_mm"]["median"].get<double>(), s["leave_one_out_mm"]["p95"].get<double>(),
                         s["leave_one_out_mm"]["max"].get<double>());
    }
    out += fmt::format("\n");
  }
  const auto& rw = r["robot_world"];
  out += fmt::format(
      "  AX = ZB: X t = ({:.3f}, {:.3f}, {:.3f}) mm, target in the base at ({:.3f}, {:.3f}, {:.3f}) mm; residual "
      "{:.3f} deg, {:.3f} mm\n",
      rw["T_gripper_camera"][3].get<double>(), rw["T_gripper_camera"][7].get<double>(),
      rw["T_gripper_camera"][11].get<double>(), rw["T_base_target"][3].get<double>(),
      rw["T_base_target"][7].get<double>(), rw["T_base_target"][11].get<double>(), rw["rotation_rms_deg"].get<double>(),
      rw["translation_rms_mm"].get<double>());
  if (!out_path.empty()) out += fmt::format("wrote {} ({})\n", out_path.string(), r["written"].get<std::string>());
  return out;
}

std::string camera_check_summary(const json& r) {
  std::string out;
  for (const auto& v : r["views_used"]) {
    out += fmt::format("  {:<40} distance {:8.2f} mm ({:+.2f}), angle error {:.2f} deg\n",
                       v["image"].get<std::string>(), v["distance_mm"].get<double>(),
                       v["distance_error_mm"].get<double>(), v["angle_error_deg"].get<double>());
  }
  for (const auto& v : r["views_rejected"]) {
    out += fmt::format("  {:<40} not used: {}\n", v["image"].get<std::string>(), v["reason"].get<std::string>());
  }
  out +=
      fmt::format("median distance error {:.2f} mm (limit {:.2f}), median angle error {:.2f} deg (limit {:.2f}): {}\n",
                  r["median_distance_error_mm"].get<double>(), r["max_distance_error_allowed_mm"].get<double>(),
                  r["median_angle_error_deg"].get<double>(), r["max_angle_error_allowed_deg"].get<double>(),
                  r["pass"].get<bool>() ? "PASS" : "FAIL");
  if (!r["pass"].get<bool>()) out += fmt::format("{}\n", r["advice"].get<std::string>());
  return out;
}

std::string laser_plane_summary(const json& r) {
  std::string out = fmt::format("camera ({}): fx {:.3f}  fy {:.3f}  cx {:.3f}  cy {:.3f} px\n", r["camera"].get<std::string>(), r["fx"].get<double>(),
                                r["fy"].get<double>(), r["cx"].get<double>(), r["cy"].get<double>());
  const auto& n = r["plane_camera"]["normal"];
  out += fmt::format("light plane (camera frame): normal ({:.5f}, {:.5f}, {:.5f}), d {:.3f} mm; RMS {:.3f} mm over {} points ({} outliers); "
                     "sigma {:.4f} deg, {:.3f} mm; boards tilted up to {:.1f} deg\n",
                     n[0].get<double>(), n[1].get<double>(), n[2].get<double>(), r["plane_camera"]["d_mm"].get<double>(), r["plane_rms_mm"].get<double>(),
                     r["stripe_points"].get<std::size_t>(), r["outliers"].get<std::size_t>(), r["sigma_normal_deg"].get<double>(),
                     r["sigma_d_mm"].get<double>(), r["board_tilt_deg"].get<double>());
  for (const auto& v : r["views"]) {
    if (!v["refused"].get<std::string>().empty())
      out += fmt::format("  {:<40} not used: {}\n", v["laser_image"].get<std::string>(), v["refused"].get<std::string>());
    else
      out += fmt::format("  {:<40} {} stripe points, {} on the board, RMS {:.3f} mm\n", v["laser_image"].get<std::string>(), v["stripe_points"].get<std::size_t>(),
                         v["on_board"].get<std::size_t>(), v["rms_mm"].get<double>());
  }
  if (!r["calibration"].get<std::string>().empty()) out += fmt::format("wrote {}\n", r["calibration"].get<std::string>());
  return out;
}

std::string register_xray_summary(const json& r) {
  std::string out = fmt::format("T_carm_ct found in {:.1f} s ({} DRR sets): mean {} {:.4f}; wrote {}\n",
                                r["seconds"].get<double>(), r["evaluations"].get<int>(), r["metric"].get<std::string>(),
                                r["similarity"]["mean"].get<double>(), r["transform"].get<std::string>());
  if (r.contains("component"))
    out += fmt::format("T_carm_component found in {:.1f} s from a {} start: mean GC {:.4f}\n",
                       r["component"]["seconds"].get<double>(), r["component"]["start"].get<std::string>(),
                       r["component"]["similarity"]["mean"].get<double>());
  for (const auto& o : r["overlays"]) out += fmt::format("overlay: {}\n", o.get<std::string>());
  return out;
}

std::string render_drrs_summary(const json& r) {
  std::string out;
  for (const auto& v : r["views"])
    out += fmt::format("{}: {}x{} in {:.3f} s, line integrals up to {:.2f} -> {}\n", v["name"].get<std::string>(),
                       v["columns"].get<int>(), v["rows"].get<int>(), v["seconds"].get<double>(),
                       v["max"].get<double>(), v["file"].get<std::string>());
  return out + fmt::format("geometry: {}\n", r["geometry"].get<std::string>());
}

std::string spine_xray_summary(const json& r) {
  return fmt::format("wrote {} views, the CT, the plan and the truth in {:.1f} s; the guide on {}\ngeometry: {}\n",
                     r["views"].size(), r["seconds"].get<double>(), r["guide_trajectory"].get<std::string>(),
                     r["geometry"].get<std::string>());
}

}  // namespace ignav::tasks
