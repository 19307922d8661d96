// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/xray/registration.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/xray/metrics.hpp"
#include "internal.hpp"

namespace ignav::xray {

std::string_view to_string(Metric m) noexcept {
  switch (m) {
    case Metric::gradient_orientation: return "GO";
    case Metric::gradient_correlation: return "GC";
    case Metric::ncc: return "NCC";
  }
  return "?";
}

Radiograph downsample_image(const Radiograph& image, int factor) {
  if (factor <= 1) return image;
  Radiograph out;
  out.columns = std::max(1, image.columns / factor);
  out.rows = std::max(1, image.rows / factor);
  out.values.assign(static_cast<std::size_t>(out.columns) * static_cast<std::size_t>(out.rows), 0.0f);
  for (int r = 0; r < out.rows; ++r)
    for (int c = 0; c < out.columns; ++c) {
      double sum = 0;
      int n = 0;
      for (int dr = 0; dr < factor; ++dr)
        for (int dc = 0; dc < factor; ++dc) {
          const int rr = r * factor + dr, cc = c * factor + dc;
          if (rr >= image.rows || cc >= image.columns) continue;
          sum += image.at(cc, rr);
          ++n;
        }
      out.values[static_cast<std::size_t>(r) * static_cast<std::size_t>(out.columns) + static_cast<std::size_t>(c)] = static_cast<float>(sum / std::max(1, n));
    }
  return out;
}

std::vector<int> default_levels(std::span<const XrayView> views) {
  int side = std::numeric_limits<int>::max();
  for (const auto& v : views) side = std::min({side, v.view.size_px[0], v.view.size_px[1]});
  if (views.empty()) side = 1;
  int f = 1;
  while (side / (2 * f) >= 64) f *= 2;
  if (f == 1) return {1};
  return {f, f / 2};
}

Result<std::vector<double>> similarity(const AttenuationVolume& mu, std::span<const XrayView> views, const Rigid3& T, Metric metric) {
  std::vector<double> out;
  for (const auto& v : views) {
    auto drr = render_drr(mu, v.view, T);
    if (!drr) return std::unexpected(drr.error());
    auto s = detail::score(*drr, v.image, metric);
    if (!s) return fail(s.error(), fmt::format("view '{}': ", v.view.name));
    out.push_back(*s);
  }
  return out;
}

Result<Registration3d2dResult> register_3d2d(const AttenuationVolume& mu, std::span<const XrayView> views, const Rigid3& T_start,
                                             const Registration3d2dOptions& o) {
  const auto start_time = std::chrono::steady_clock::now();
  if (views.empty()) return fail(Errc::invalid_argument, "no views to register to");
  for (const auto& v : views) {
    if (auto ok = detail::check_image(v.view, v.image); !ok) return std::unexpected(ok.error());
    if (!view_sees_volume(mu, v.view, T_start))
      return fail(Errc::ill_conditioned, fmt::format("view '{}' misses the CT at the starting pose: give a start (--init) that puts the CT in view", v.view.name));
  }
  const std::vector<int> levels = o.levels.empty() ? default_levels(views) : o.levels;
  if (std::any_of(levels.begin(), levels.end(), [](int f) { return f < 1; }))
    return fail(Errc::invalid_argument, "the pyramid's levels must be factors of 1 or more");
  if (!(o.search_mm > 0) || !(o.search_deg > 0) || !(o.narrowing >= 1) || o.evaluations_per_level < 10)
    return fail(Errc::invalid_argument, "the search ranges must be positive, the narrowing at least 1, and each level at least 10 evaluations");
  // The CT's centre in its patient frame: the rotations turn about it.
  const Eigen::Vector3d centre_ijk(0.5 * (mu.dimensions[0] - 1), 0.5 * (mu.dimensions[1] - 1), 0.5 * (mu.dimensions[2] - 1));
  const Eigen::Vector3d centre = o.rotation_centre_lps_mm ? *o.rotation_centre_lps_mm : Eigen::Vector3d(mu.T_ijk_lps.inverse() * centre_ijk);
  if (!centre.allFinite()) return fail(Errc::invalid_argument, "the rotation centre holds NaN or Inf");

  Registration3d2dResult out;
  std::vector<XrayView> coarse;
  std::optional<std::size_t> coarse_level;  // the level `coarse` holds
  // Per level, the CT as coarse as the level's pixels at the CT allow (a voxel no larger than half
  // a pixel there; a whole pixel let a two-vertebra CT jump a level): the coarse stages then cross
  // a half or a quarter as many planes.
  const Eigen::Vector3d at = T_start * centre;
  double magnification = 0;
  for (const auto& v : views) {
    const Eigen::Vector3d nrm = detector_normal(v.view);
    magnification = std::max(magnification, nrm.dot(v.view.detector_origin_mm - v.view.source_mm) / std::max(1.0, nrm.dot(at - v.view.source_mm)));
  }
  double pixel = std::numeric_limits<double>::infinity();
  for (const auto& v : views) pixel = std::min(pixel, v.view.pixel_mm.minCoeff());
  std::map<int, AttenuationVolume> ct_levels;
  const AttenuationVolume* ct = &mu;
  const auto objective = [&](std::size_t level, const Eigen::VectorXd& p) {
    if (coarse_level != level) {
      coarse.clear();
      for (const auto& v : views) coarse.push_back({downsampled(v.view, levels[level]), downsample_image(v.image, levels[level])});
      coarse_level = level;
      int f = 1;
      const double at_ct = pixel * levels[level] / std::max(1e-9, magnification);
      while (o.ct_pyramid && 4 * f * mu.spacing_mm.maxCoeff() <= at_ct && *std::min_element(mu.dimensions.begin(), mu.dimensions.end()) / (2 * f) >= 16) f *= 2;
      if (f > 1 && !ct_levels.contains(f)) ct_levels.emplace(f, coarser(mu, f));
      ct = f > 1 ? &ct_levels.at(f) : &mu;
    }
    auto s = similarity(*ct, coarse, detail::pose_about(T_start, centre, p), level == 0 ? o.global_metric : o.metric);
    if (!s) return std::numeric_limits<double>::infinity();
    double mean = 0;
    for (const double x : *s) mean += x;
    return -mean / static_cast<double>(s->size());
  };
  detail::LevelSearch search = detail::level_search(o);
  search.levels = levels.size();
  auto found = detail::coarse_to_fine(objective, search, [&](const detail::RunDone& d) {
    if (o.progress) o.progress(detail::progress_of(d, levels, T_start, centre));
  });
  if (!found) return std::unexpected(found.error());
  out.evaluations = found->evaluations;
  out.T_carm_ct = detail::pose_about(T_start, centre, found->best);
  auto final_scores = similarity(mu, views, out.T_carm_ct, o.metric);
  if (!final_scores) return std::unexpected(final_scores.error());
  out.similarity_per_view = *final_scores;
  for (const double s : out.similarity_per_view) out.similarity += s / static_cast<double>(out.similarity_per_view.size());
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return out;
}

}  // namespace ignav::xray
