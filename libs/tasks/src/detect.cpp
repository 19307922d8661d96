// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/detect.hpp"

#include <chrono>

#include <fmt/format.h>

#include "ignav/io/json_values.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/registration/model_match.hpp"

namespace ignav::tasks {

using nlohmann::json;

namespace {

/// Whether p lies outside the grid's box (half a voxel beyond the outer voxel centres).
bool outside(const Volume& v, const Eigen::Vector3d& p_lps) {
  const Eigen::Vector3d ijk = v.T_lps_ijk().inverse() * p_lps;
  for (int a = 0; a < 3; ++a)
    if (ijk[a] < -0.5 || ijk[a] > static_cast<double>(v.dimensions[static_cast<std::size_t>(a)]) - 0.5) return true;
  return false;
}

}  // namespace

Result<HolderFound> find_holder(const Volume& ct, std::span<const Eigen::Vector3d> model, const DetectFiducialsOptions& c) {
  const auto start = std::chrono::steady_clock::now();
  if (model.size() < 3) return fail(Errc::ill_conditioned, fmt::format("the model has {} points; at least 3 are needed", model.size()));
  HolderFound out;
  out.used = c.detection;
  if (!(out.used.roi_margin_mm > 0)) {
    double extent = 0;
    for (const auto& a : model)
      for (const auto& b : model) extent = std::max(extent, (a - b).norm());
    out.used.roi_margin_mm = extent;
  }
  auto found = imaging::detect_beads(ct, out.used);
  if (!found) return std::unexpected(found.error());
  out.detection = std::move(*found);
  std::vector<Eigen::Vector3d> beads;
  for (const auto& b : out.detection.beads) beads.push_back(b.p_lps_mm);
  auto match = registration::match_model(beads, model, {.tolerance_mm = c.tolerance_mm, .min_matched = c.min_matched});
  if (!match)
    return fail(match.error(), fmt::format("{} bead candidates ({} certain; {} components refused as too large, {} as too long, {} as too small): ",
                                           beads.size(), out.detection.certain, out.detection.too_large, out.detection.too_long,
                                           out.detection.too_small));
  out.match = std::move(*match);
  out.warnings = out.match.warnings;
  for (const auto m : out.match.unmatched_model)
    if (outside(ct, out.match.T_candidates_model * model[m])) ++out.outside_volume;
  if (out.outside_volume > 0)
    out.warnings.push_back(fmt::format("{} of the model's {} points fall outside the scanned volume where the match puts them: the holder is "
                                       "partly outside the scan, and the pose rests on the {} beads inside it",
                                       out.outside_volume, model.size(), out.match.matched));
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

json holder_report(const HolderFound& h, std::size_t model_points) {
  json beads_json = json::array(), expected = json::array();
  for (const auto& b : h.detection.beads) {
    beads_json.push_back(io::json_xyz(b.p_lps_mm));
    expected.push_back(b.expected_error_mm);
  }
  const auto& match = h.match;
  const auto& found = h.detection;
  const auto& detection = h.used;
  return json{{"beads_lps_mm", beads_json},
              {"expected_error_mm", expected},
              {"matched", match.matched},
              {"model_points", model_points},
              {"correspondence", match.correspondence},
              {"unmatched_candidates", match.unmatched_candidates},
              {"unmatched_model", match.unmatched_model},
              {"outside_volume", h.outside_volume},
              {"T_image_model", io::to_json_row_major(match.T_candidates_model.matrix())},
              {"rms_mm", match.rms_mm},
              {"second_best", {{"rms_mm", match.second_best.rms_mm}, {"matched", match.second_best.matched}}},
              {"ambiguous", match.ambiguous},
              {"warnings", h.warnings},
              {"detection",
               {{"high_threshold_hu", detection.high_threshold_hu},
                {"low_threshold_hu", detection.low_threshold_hu},
                {"two_stage", detection.two_stage},
                {"roi_margin_mm", detection.roi_margin_mm},
                {"certain", found.certain},
                {"components", found.components},
                {"too_small", found.too_small},
                {"too_large", found.too_large},
                {"too_long", found.too_long},
                {"min_voxels", found.min_voxels},
                {"max_voxels", found.max_voxels},
                {"noise_hu", found.noise_hu}}}};
}

Result<json> detect_fiducials(const DetectFiducialsOptions& c) {
  const auto start = std::chrono::steady_clock::now();
  auto model = io::read_points(c.model);
  if (!model) return std::unexpected(model.error());
  if (model->size() < 3) return fail(Errc::ill_conditioned, fmt::format("{}: the model has {} points; at least 3 are needed", c.model.string(), model->size()));
  auto ct = io::read_volume(c.ct);
  if (!ct) return std::unexpected(ct.error());
  const auto read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  auto found = find_holder(*ct, *model, c);
  if (!found) return fail(found.error(), fmt::format("{}: ", c.ct.string()));
  json out = holder_report(*found, model->size());
  out["read_seconds"] = read_s;
  out["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace ignav::tasks
