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

Result<json> detect_fiducials(const DetectFiducialsOptions& c) {
  const auto start = std::chrono::steady_clock::now();
  auto model = io::read_points(c.model);
  if (!model) return std::unexpected(model.error());
  if (model->size() < 3) return fail(Errc::ill_conditioned, fmt::format("{}: the model has {} points; at least 3 are needed", c.model.string(), model->size()));
  auto ct = io::read_volume(c.ct);
  if (!ct) return std::unexpected(ct.error());
  const auto read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  imaging::BeadDetectionOptions detection = c.detection;
  if (!(detection.roi_margin_mm > 0)) {
    double extent = 0;
    for (const auto& a : *model)
      for (const auto& b : *model) extent = std::max(extent, (a - b).norm());
    detection.roi_margin_mm = extent;
  }
  const auto found = imaging::detect_beads(*ct, detection);
  if (!found) return fail(found.error(), fmt::format("{}: ", c.ct.string()));
  std::vector<Eigen::Vector3d> beads;
  for (const auto& b : found->beads) beads.push_back(b.p_lps_mm);
  const auto match = registration::match_model(beads, *model, {.tolerance_mm = c.tolerance_mm, .min_matched = c.min_matched});
  if (!match)
    return fail(match.error(), fmt::format("{} bead candidates in {} ({} certain; {} components refused as too large, {} as too long, {} as too "
                                           "small): ",
                                           beads.size(), c.ct.string(), found->certain, found->too_large, found->too_long, found->too_small));
  json beads_json = json::array(), expected = json::array();
  for (const auto& b : found->beads) {
    beads_json.push_back(io::json_xyz(b.p_lps_mm));
    expected.push_back(b.expected_error_mm);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return json{{"beads_lps_mm", beads_json},
              {"expected_error_mm", expected},
              {"matched", match->matched},
              {"model_points", model->size()},
              {"correspondence", match->correspondence},
              {"unmatched_candidates", match->unmatched_candidates},
              {"unmatched_model", match->unmatched_model},
              {"T_image_model", io::to_json_row_major(match->T_candidates_model.matrix())},
              {"rms_mm", match->rms_mm},
              {"second_best", {{"rms_mm", match->second_best.rms_mm}, {"matched", match->second_best.matched}}},
              {"ambiguous", match->ambiguous},
              {"warnings", match->warnings},
              {"detection",
               {{"high_threshold_hu", detection.high_threshold_hu},
                {"low_threshold_hu", detection.low_threshold_hu},
                {"two_stage", detection.two_stage},
                {"roi_margin_mm", detection.roi_margin_mm},
                {"certain", found->certain},
                {"components", found->components},
                {"too_small", found->too_small},
                {"too_large", found->too_large},
                {"too_long", found->too_long},
                {"min_voxels", found->min_voxels},
                {"max_voxels", found->max_voxels},
                {"noise_hu", found->noise_hu}}},
              {"read_seconds", read_s},
              {"seconds", seconds}};
}

}  // namespace ignav::tasks
