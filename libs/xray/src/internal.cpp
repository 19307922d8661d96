// SPDX-License-Identifier: BSD-3-Clause
#include "internal.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/xray/cmaes.hpp"

namespace ignav::xray::detail {

Rigid3 pose_about(const Rigid3& start, const Eigen::Vector3d& centre, const Eigen::VectorXd& p) {
  const Eigen::Vector3d w = p.head<3>() * std::numbers::pi / 180;
  Rigid3 d = Rigid3::Identity();
  if (w.norm() > 0) d.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  d.translation() = centre + p.tail<3>() - d.linear() * centre;
  return start * d;
}

Result<std::array<int, 4>> region_of(const CarmView& view, const std::optional<std::array<int, 4>>& roi) {
  if (!roi) return std::array<int, 4>{0, 0, view.size_px[0], view.size_px[1]};
  const auto& r = *roi;
  if (r[0] < 0 || r[1] < 0 || r[2] <= 0 || r[3] <= 0 || r[0] + r[2] > view.size_px[0] || r[1] + r[3] > view.size_px[1])
    return fail(Errc::invalid_argument, fmt::format("view '{}': the region ({}, {}) {}x{} is not inside its {}x{} image", view.name, r[0], r[1], r[2], r[3],
                                                    view.size_px[0], view.size_px[1]));
  return r;
}

Result<void> check_image(const CarmView& view, const Radiograph& image, std::string_view what) {
  if (auto ok = check_view(view); !ok) return std::unexpected(ok.error());
  if (image.columns != view.size_px[0] || image.rows != view.size_px[1] ||
      image.values.size() != static_cast<std::size_t>(image.columns) * static_cast<std::size_t>(image.rows))
    return fail(Errc::invalid_argument, fmt::format("view '{}': its geometry says {}x{} pixels, its {} is {}x{}", view.name, view.size_px[0],
                                                    view.size_px[1], what, image.columns, image.rows));
  for (std::size_t i = 0; i < image.values.size(); ++i)
    if (!std::isfinite(image.values[i]))
      return fail(Errc::invalid_argument, fmt::format("view '{}': its {} holds NaN or Inf (pixel {}, {} first)", view.name, what,
                                                      i % static_cast<std::size_t>(image.columns), i / static_cast<std::size_t>(image.columns)));
  return {};
}

Result<double> score(const Radiograph& model, const Radiograph& image, Metric metric, const Mask& mask) {
  switch (metric) {
    case Metric::gradient_orientation: return gradient_orientation(model, image, mask);
    case Metric::gradient_correlation: return gradient_correlation(model, image, mask);
    case Metric::ncc: return ncc(model, image, mask);
  }
  return fail(Errc::invalid_argument, "unknown metric");
}

SearchProgress progress_of(const RunDone& d, const std::vector<int>& levels, const Rigid3& start, const Eigen::Vector3d& centre) {
  SearchProgress p;
  p.level = static_cast<int>(d.level);
  p.levels = static_cast<int>(levels.size());
  p.factor = d.level < levels.size() ? levels[d.level] : 1;
  p.run = d.run;
  p.runs = d.runs;
  p.evaluations = d.evaluations;
  p.similarity = -d.f;
  p.pose = pose_about(start, centre, d.best);
  return p;
}

Result<SearchOutcome> coarse_to_fine(const std::function<double(std::size_t, const Eigen::VectorXd&)>& objective, const LevelSearch& s,
                                     const std::function<void(const RunDone&)>& after_run,
                                     const std::function<void(std::size_t, const Eigen::VectorXd&, const Eigen::VectorXd&)>& before_level) {
  SearchOutcome out;
  Eigen::VectorXd scale(6);
  scale << s.search_deg, s.search_deg, s.search_deg, s.search_mm, s.search_mm, s.search_mm;
  for (std::size_t level = 0; level < s.levels; ++level) {
    if (before_level) before_level(level, out.best, scale);
    CmaesOptions c;
    c.max_evaluations = s.evaluations_per_level;
    c.tolerance_x = 0.02;  // of the stage's spread
    c.tolerance_f = 1e-6;
    const int runs = level == 0 ? std::max(1, s.global_restarts) : 1;
    if (level == 0) c.population = s.global_population;
    Result<CmaesResult> found = fail(Errc::invalid_argument, "no run");
    for (int run = 0; run < runs; ++run) {
      if (s.stop && s.stop()) return fail(Errc::cancelled, "the registration was stopped before it finished");
      c.seed = s.seed + 1000u * static_cast<std::uint32_t>(run) + static_cast<std::uint32_t>(level);
      auto r = minimise_cmaes([&](const Eigen::VectorXd& p) { return objective(level, p); }, out.best, scale, c);
      if (!r) return std::unexpected(r.error());
      out.evaluations += r->evaluations;
      if (!found || r->f < found->f) found = std::move(r);
      if (after_run) after_run(RunDone{level, run, runs, out.evaluations, found->f, found->x});
    }
    out.best = found->x;
    out.f = found->f;
    scale /= s.narrowing;
  }
  return out;
}

}  // namespace ignav::xray::detail
