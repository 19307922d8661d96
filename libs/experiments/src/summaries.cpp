// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/experiments/summaries.hpp"

#include <fmt/format.h>

namespace ignav::experiments {

using nlohmann::json;

std::string tracking_accuracy_summary(const json& r) {
  std::string out;
  const auto cell = [](const json& v) {
    return v.is_null() ? std::string("   --") : fmt::format("{:5.2f}", v.get<double>());
  };
  out += fmt::format(
      "TRE (mm) over {} points in [0,100]^3 mm: paper's method | ignav ({} frames per location, camera {})\n\n",
      r["targets"].get<int>(), r["frames_per_location"].get<int>(), r["camera"].get<std::string>());
  out += fmt::format("{:10}{:^18}{:^18}{:^18}\n", "", "a", "b", "c");
  const auto& rows = r["locations"];
  for (int row = 0; row < 3; ++row) {
    for (int h = 0; h < 3; ++h) {
      std::string line = h == 0 ? fmt::format("r{} ", row + 1) : "   ";
      line += fmt::format("{:>4g} mm ", rows[static_cast<std::size_t>(row * 9 + h)]["height_mm"].get<double>());
      for (int col = 0; col < 3; ++col) {
        const auto& x = rows[static_cast<std::size_t>(row * 9 + col * 3 + h)];
        line += fmt::format("  {} | {}    ", cell(x["tre_paper_mm"]), cell(x["tre_ignav_mm"]));
      }
      out += fmt::format("{}\n", line);
    }
  }
  const auto stats = [](const json& s) {
    return fmt::format("median {:.2f} mm, p95 {:.2f} mm, max {:.2f} mm ({} of 27 locations)",
                       s["median_mm"].get<double>(), s["p95_mm"].get<double>(), s["max_mm"].get<double>(),
                       s["locations_measured"].get<int>());
  };
  out += fmt::format("\npaper's method (one marker each, one frame, no refinement): {}\n", stats(r["paper"]));
  out += fmt::format("ignav (two-marker plates, edge-refined corners, {} frames averaged): {}\n",
                     r["frames_per_location"].get<int>(), stats(r["ignav"]));
  out += fmt::format("ignav's median is {:.1f}x lower; target (median < 2 mm, >= 5x lower): {}\n",
                     r["ratio_median"].get<double>(), r["target_met"].get<bool>() ? "met" : "NOT met");
  for (const auto& x : rows) {
    if (!x["note"].get<std::string>().empty())
      out += fmt::format("  {}: {}\n", x["location"].get<std::string>(), x["note"].get<std::string>());
  }
  return out;
}

std::string registration_mc_summary(const json& x) {
  std::string out;
  out +=
      fmt::format("{} candidates, {} repetitions per N, FLE {:.2f} mm ({:.1f} s)\n", x["candidates"].get<std::size_t>(),
                  x["repetitions"].get<std::size_t>(), x["fle_mm"].get<double>(), x["seconds"].get<double>());
  out += fmt::format("   N    FRE   FLE est   TRE rms   TRE p95   TRE pred   corr(FRE,TRE)\n");
  for (const auto& row : x["rows"]) {
    out += fmt::format("  {:2}  {:5.3f}    {:5.3f}     {:5.3f}     {:5.3f}      {:5.3f}        {:+.2f}\n",
                       row["points"].get<std::size_t>(), row["fre_rms_mm"].get<double>(),
                       row["fle_estimate_rms_mm"].get<double>(), row["tre_rms_mm"].get<double>(),
                       row["tre_p95_mm"].get<double>(), row["predicted_tre_rms_mm"].get<double>(),
                       row["fre_tre_correlation"].get<double>());
  }
  out += fmt::format("FRE and TRE are uncorrelated: a small FRE does not mean a small TRE.\n");
  if (!x["plot"].get<std::string>().empty()) out += fmt::format("wrote {}\n", x["plot"].get<std::string>());
  if (!x["csv"].get<std::string>().empty()) out += fmt::format("wrote {}\n", x["csv"].get<std::string>());
  return out;
}

std::string needle_robot_summary(const json& r) {
  std::string out;
  out += fmt::format(
      "group position  joints (mm)                   matched/candidates correct  RMS mm  tip mm | motion: commanded  "
      "tip err mm  angle err deg\n");
  for (const auto& s : r["scans"]) {
    const auto& q = s["joints_mm"];
    const std::string where = fmt::format("{:3}   {:5}   ({:6.2f} {:6.2f} {:6.2f} {:6.2f})", s["group"].get<int>(),
                                          s["position"].get<std::string>(), q[0].get<double>(), q[1].get<double>(),
                                          q[2].get<double>(), q[3].get<double>());
    if (s.contains("error")) {
      out += fmt::format("{}  not registered: {}\n", where, s["error"].get<std::string>());
      continue;
    }
    std::string motion;
    if (s.contains("motion"))
      motion = fmt::format("{:6.2f} mm {:4.1f} deg   {:7.3f}     {:7.3f}", s["motion"]["commanded_mm"].get<double>(),
                           s["motion"]["commanded_deg"].get<double>(), s["motion"]["tip_error_mm"].get<double>(),
                           s["motion"]["angle_error_deg"].get<double>());
    out += fmt::format("{}   {:2}/{:<2}      {:2}     {:6.3f}  {:6.3f} | {}\n", where, s["matched"].get<int>(),
                       s["candidates"].get<int>(), s["correct"].get<int>(), s["rms_mm"].get<double>(),
                       s["tip_error_mm"].get<double>(), motion);
  }
  const auto& m = r["summary"];
  out += fmt::format(
      "{} of {} scans registered, {} with every bead found, {} with every bead labelled right (the study's "
      "principal-axis sort: {}); RMS {:.3f} +- {:.3f} mm (max {:.3f}); tip "
      "error max {:.3f} mm; motion tip error max {:.3f} mm; detection {:.3f} s per scan (study: 12 of 12, {} mm, {} "
      "s)\n",
      m["detected"].get<int>(), m["scans"].get<int>(), m["all_found"].get<int>(), m["all_correct"].get<int>(),
      m["baseline_all_correct"].get<int>(), m["rms_mm"]["mean"].get<double>(), m["rms_mm"]["sd"].get<double>(),
      m["rms_mm"]["max"].get<double>(), m["tip_error_mm"]["max"].get<double>(),
      m["motion_tip_error_mm"]["max"].get<double>(), m["detect_seconds"]["mean"].get<double>(),
      r["study"]["rms_mm"].get<std::string>(), r["study"]["seconds_per_scan"].get<int>());
  return out;
}

std::string tre_map_summary(const json& r) {
  return fmt::format("TRE over {} vertices: RMS {:.3f} mm, max {:.3f} mm; wrote {} (scalar TRE_mm)\n", r["vertices"].get<std::size_t>(),
                     r["rms_mm"].get<double>(), r["max_mm"].get<double>(), r["output"].get<std::string>());
}

std::string tracking_rate_summary(const json& x) {
  std::string out = fmt::format("{} frames in {:.2f} s: {:.1f} Hz; latency median {:.2f} ms, p95 {:.2f} ms, max {:.2f} ms; tools ok in {:.1f} % of frames{}\n",
                                x["frames"].get<std::size_t>(), x["seconds"].get<double>(), x["rate_hz"].get<double>(), x["latency_ms"]["median"].get<double>(),
                                x["latency_ms"]["p95"].get<double>(), x["latency_ms"]["max"].get<double>(), 100 * x["ok_fraction"].get<double>(),
                                x["ended"].get<std::string>().empty() ? "" : "; " + x["ended"].get<std::string>());
  if (x["filter"] != "none") out += fmt::format("one-euro filter on: it adds {:.0f} ms of lag at 100 mm/s\n", x["filter_lag_ms_at_100_mm_s"].get<double>());
  if (!x["recording"].get<std::string>().empty()) out += fmt::format("wrote {}\n", x["recording"].get<std::string>());
  return out;
}

std::string xray_capture_summary(const json& r) {
  std::string out = fmt::format("3D-2D capture range: {} views, success = mTRE < {:g} mm\n offset mm  deg   success   mTRE median   max\n", r["views"].size(),
                                r["success_mm"].get<double>());
  for (const auto& row : r["rows"])
    out += fmt::format("  {:6.1f}  {:5.1f}   {:2}/{:<2}     {:8.3f}  {:8.3f}\n", row["offset_mm"].get<double>(), row["offset_deg"].get<double>(),
                       row["successes"].get<int>(), row["trials"].get<int>(), row["mtre_mm"]["median"].get<double>(), row["mtre_mm"]["max"].get<double>());
  const double capture = r["capture_mm"].get<double>();
  out += capture < 0 ? std::string("no offset had every trial succeed") : fmt::format("every trial succeeded up to {:g} mm", capture);
  out += fmt::format(" ({:.0f} s)\n", r["seconds"].get<double>());
  if (!r["plot"].get<std::string>().empty()) out += fmt::format("wrote {}\n", r["plot"].get<std::string>());
  return out;
}

std::string xray_robot_summary(const json& r) {
  std::string out = fmt::format("hand-eye from {} stations x {} views (used: {}):\n  method             X tip mm  X axis deg  leave-one-out mm mean  max\n",
                                r["calibration"]["poses"].get<int>(), r["calibration"]["views"].get<int>(), r["calibration"]["used"].get<std::string>());
  for (const auto& m : r["calibration"]["methods"]) {
    if (m.contains("error")) {
      out += fmt::format("  {:18} failed: {}\n", m["method"].get<std::string>(), m["error"].get<std::string>());
      continue;
    }
    out += fmt::format("  {:18} {:8.3f}  {:9.3f}  {:20.3f}  {:6.3f}\n", m["method"].get<std::string>(), m["X_tip_error_mm"].get<double>(),
                       m["X_axis_error_deg"].get<double>(), m["leave_one_out_mm"]["mean"].get<double>(), m["leave_one_out_mm"]["max"].get<double>());
  }
  out += "trajectory    KC-Reg: TRE_x mm  TRE_phi deg | tracker: TRE_x mm  TRE_phi deg\n";
  for (const auto& t : r["trajectories"])
    out += fmt::format("  {:10}  {:15.3f}  {:11.3f} | {:16.3f}  {:11.3f}\n", t["label"].get<std::string>(), t["kc"]["tip_mm"].get<double>(),
                       t["kc"]["axis_deg"].get<double>(), t["tracker"]["tip_mm"].get<double>(), t["tracker"]["axis_deg"].get<double>());
  const auto line = [](const json& s) {
    return fmt::format("tip {:.2f} +- {:.2f} mm (max {:.2f}), axis {:.2f} +- {:.2f} deg (max {:.2f})", s["tip_mm"]["mean"].get<double>(),
                       s["tip_mm"]["sd"].get<double>(), s["tip_mm"]["max"].get<double>(), s["axis_deg"]["mean"].get<double>(),
                       s["axis_deg"]["sd"].get<double>(), s["axis_deg"]["max"].get<double>());
  };
  out += fmt::format("KC-Reg:  {}   (study: {})\ntracker: {}   (study: {})\n", line(r["summary"]["kc"]), r["study"]["kc"].get<std::string>(),
                     line(r["summary"]["tracker"]), r["study"]["tracker"].get<std::string>());
  out += fmt::format("targets (tip <= 1.5 mm, axis <= 1 deg, better than the tracker): {} ({:.0f} s)\n", r["targets"]["met"].get<bool>() ? "met" : "NOT met",
                     r["seconds"].get<double>());
  return out;
}

}  // namespace ignav::experiments
