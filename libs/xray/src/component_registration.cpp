// SPDX-License-Identifier: BSD-3-Clause
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "ignav/xray/component.hpp"
#include "ignav/xray/metrics.hpp"
#include "internal.hpp"

namespace ignav::xray {

namespace {

/// The component's projection at T, in pixels of `view`: the box of its points' projections, or
/// nullopt when none lands on the image.
std::optional<std::array<double, 4>> footprint(const Component& c, const CarmView& view, const Rigid3& T) {
  double c0 = 1e300, r0 = 1e300, c1 = -1e300, r1 = -1e300;
  for (const auto& p : c.mesh.points) {
    const auto q = project(view, T * p);
    if (!q) continue;
    c0 = std::min(c0, q->x());
    r0 = std::min(r0, q->y());
    c1 = std::max(c1, q->x());
    r1 = std::max(r1, q->y());
  }
  if (c1 < -0.5 || r1 < -0.5 || c0 > view.size_px[0] - 0.5 || r0 > view.size_px[1] - 0.5 || c0 > c1) return std::nullopt;
  return std::array<double, 4>{c0, r0, c1, r1};
}

/// The pixels within `margin_mm` (at the detector) of the footprint.
Mask neighbourhood(const CarmView& view, const std::array<double, 4>& box, double margin_mm) {
  Mask m(static_cast<std::size_t>(view.size_px[0]) * static_cast<std::size_t>(view.size_px[1]), 0);
  const double mc = margin_mm / view.pixel_mm.x(), mr = margin_mm / view.pixel_mm.y();
  const int c0 = std::max(0, static_cast<int>(std::floor(box[0] - mc))), c1 = std::min(view.size_px[0] - 1, static_cast<int>(std::ceil(box[2] + mc)));
  const int r0 = std::max(0, static_cast<int>(std::floor(box[1] - mr))), r1 = std::min(view.size_px[1] - 1, static_cast<int>(std::ceil(box[3] + mr)));
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) m[static_cast<std::size_t>(r) * static_cast<std::size_t>(view.size_px[0]) + static_cast<std::size_t>(c)] = 1;
  return m;
}

struct LevelViews {
  std::vector<XrayView> views;
  std::vector<Radiograph> backgrounds;
  std::vector<Mask> masks;
};

}  // namespace

Result<ComponentRegistrationResult> register_component(const Component& component, std::span<const XrayView> views, std::span<const Radiograph> backgrounds,
                                                       const Rigid3& T_start, const ComponentRegistrationOptions& o) {
  const auto start_time = std::chrono::steady_clock::now();
  if (views.empty()) return fail(Errc::invalid_argument, "no views to register the component to");
  if (!backgrounds.empty() && backgrounds.size() != views.size())
    return fail(Errc::invalid_argument, fmt::format("{} backgrounds for {} views", backgrounds.size(), views.size()));
  if (!T_start.matrix().allFinite()) return fail(Errc::invalid_argument, "the component's starting pose holds NaN or Inf");
  bool seen = false;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const auto& v = views[i];
    if (auto ok = check_view(v.view); !ok) return std::unexpected(ok.error());
    const auto n = static_cast<std::size_t>(v.view.size_px[0]) * static_cast<std::size_t>(v.view.size_px[1]);
    if (v.image.columns != v.view.size_px[0] || v.image.rows != v.view.size_px[1] || v.image.values.size() != n)
      return fail(Errc::invalid_argument, fmt::format("view '{}': its geometry says {}x{} pixels, its image is {}x{}", v.view.name, v.view.size_px[0],
                                                      v.view.size_px[1], v.image.columns, v.image.rows));
    if (!backgrounds.empty() && (backgrounds[i].columns != v.image.columns || backgrounds[i].rows != v.image.rows || backgrounds[i].values.size() != n))
      return fail(Errc::invalid_argument, fmt::format("view '{}': its background is {}x{}, not its image's size", v.view.name, backgrounds[i].columns,
                                                      backgrounds[i].rows));
    seen = seen || footprint(component, v.view, T_start).has_value();
  }
  if (!seen) return fail(Errc::ill_conditioned, "the component projects onto no view at its starting pose: give a start that puts it in view");
  if (o.levels.empty() || std::any_of(o.levels.begin(), o.levels.end(), [](int f) { return f < 1; }))
    return fail(Errc::invalid_argument, "the pyramid's levels must be factors of 1 or more");
  if (!(o.search_mm > 0) || !(o.search_deg > 0) || !(o.narrowing >= 1) || o.evaluations_per_level < 10)
    return fail(Errc::invalid_argument, "the search ranges must be positive, the narrowing at least 1, and each level at least 10 evaluations");

  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : component.mesh.points) centre += p;
  centre /= static_cast<double>(component.mesh.points.size());
  double radius = 0;
  for (const auto& p : component.mesh.points) radius = std::max(radius, (p - centre).norm());

  LevelViews level_views;
  // Each level's images, and its neighbourhoods: the projection at the level's start, widened by
  // what its search may move a point (translation plus the rotation's sweep at the component's
  // radius, twice the spread), magnified onto the detector.
  const auto before = [&](std::size_t level, const Eigen::VectorXd& best, const Eigen::VectorXd& scale) {
    const int f = o.levels[level];
    level_views = {};
    const Rigid3 T = detail::pose_about(T_start, centre, best);
    const double reach_mm = 2 * (scale[3] * std::sqrt(3.0) + radius * scale[0] * std::numbers::pi / 180);
    for (std::size_t i = 0; i < views.size(); ++i) {
      const CarmView cv = downsampled(views[i].view, f);
      level_views.views.push_back({cv, downsample_image(views[i].image, f)});
      level_views.backgrounds.push_back(backgrounds.empty() ? Radiograph{cv.size_px[0], cv.size_px[1], std::vector<float>(level_views.views.back().image.values.size(), 0.0f)}
                                                            : downsample_image(backgrounds[i], f));
      const double magnification = (pixel_centre(cv, 0.5 * (cv.size_px[0] - 1), 0.5 * (cv.size_px[1] - 1)) - cv.source_mm).norm() /
                                   std::max(1.0, (T * centre - cv.source_mm).norm());
      const auto box = footprint(component, cv, T);
      level_views.masks.push_back(box ? neighbourhood(cv, *box, reach_mm * magnification) : Mask(level_views.views.back().image.values.size(), 0));
    }
  };
  const auto score_at = [&](const Rigid3& T, std::vector<double>* per_view) -> double {
    double sum = 0;
    int counted = 0;
    for (std::size_t i = 0; i < level_views.views.size(); ++i) {
      if (std::none_of(level_views.masks[i].begin(), level_views.masks[i].end(), [](unsigned char m) { return m != 0; })) continue;
      auto r = render_component(component, level_views.views[i].view, T);
      if (!r) return std::numeric_limits<double>::infinity();
      const auto& bg = level_views.backgrounds[i].values;
      for (std::size_t k = 0; k < r->values.size(); ++k) r->values[k] += bg[k];
      Result<double> s = fail(Errc::invalid_argument, "metric");
      switch (o.metric) {
        case Metric::gradient_correlation: s = gradient_correlation(*r, level_views.views[i].image, level_views.masks[i]); break;
        case Metric::gradient_orientation: s = gradient_orientation(*r, level_views.views[i].image, level_views.masks[i]); break;
        case Metric::ncc: s = ncc(*r, level_views.views[i].image, level_views.masks[i]); break;
      }
      if (!s) return std::numeric_limits<double>::infinity();
      if (per_view) per_view->push_back(*s);
      sum += *s;
      ++counted;
    }
    return counted == 0 ? std::numeric_limits<double>::infinity() : -sum / counted;
  };
  const detail::LevelSearch search = detail::level_search(o);
  auto found = detail::coarse_to_fine([&](std::size_t, const Eigen::VectorXd& p) { return score_at(detail::pose_about(T_start, centre, p), nullptr); }, search,
                                      [&](std::size_t level, int evaluations, double f) {
                                        if (o.progress) o.progress(o.levels[level], evaluations, -f);
                                      },
                                      before);
  if (!found) return std::unexpected(found.error());
  ComponentRegistrationResult out;
  out.T_carm_component = detail::pose_about(T_start, centre, found->best);
  out.evaluations = found->evaluations;
  const double f = score_at(out.T_carm_component, &out.similarity_per_view);
  out.similarity = std::isfinite(f) ? -f : 0.0;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return out;
}

}  // namespace ignav::xray
