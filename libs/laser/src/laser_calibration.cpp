// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/laser/laser_calibration.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace ignav::laser {

namespace {
constexpr double kDeg = 180 / std::numbers::pi;
double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * kDeg; }
}  // namespace

Result<LaserPlaneCalibration> calibrate_laser_plane(const CameraModel& camera, std::span<const LaserView> views, const LaserPlaneOptions& o) {
  if (o.min_views < 2 || o.min_points_per_view < 2 || !(o.margin_mm >= 0) || !(o.min_board_tilt_deg >= 0) || !(o.min_board_to_plane_deg >= 0))
    return fail(Errc::invalid_argument, "laser-plane calibration needs at least 2 views of at least 2 points, and non-negative margins and angles");
  LaserPlaneCalibration out;
  std::vector<Eigen::Vector3d> points;
  std::vector<std::size_t> view_of;  // per point
  std::vector<Eigen::Vector3d> normals;  // the used boards'
  for (std::size_t v = 0; v < views.size(); ++v) {
    const LaserView& view = views[v];
    LaserPlaneViewReport report;
    report.name = view.name;
    report.stripe_points = view.stripe_px.size();
    const Eigen::Vector3d n_board = view.T_camera_board.linear().col(2);
    const Plane board{n_board, n_board.dot(view.T_camera_board.translation())};
    auto met = triangulate(camera, board, view.stripe_px);
    if (!met) return std::unexpected(met.error());
    const Rigid3 T_board_camera = view.T_camera_board.inverse();
    std::vector<Eigen::Vector3d> mine;
    for (const auto& p : met->points) {
      const Eigen::Vector3d b = T_board_camera * p;
      if ((b.head<2>().array() >= view.board_min_mm.array() - o.margin_mm).all() && (b.head<2>().array() <= view.board_max_mm.array() + o.margin_mm).all())
        mine.push_back(p);
    }
    report.on_board = mine.size();
    if (mine.size() < o.min_points_per_view) {
      report.refused = fmt::format("{} of {} stripe points on the board; at least {} needed", mine.size(), view.stripe_px.size(), o.min_points_per_view);
    } else {
      for (const auto& p : mine) points.push_back(p), view_of.push_back(v);
      normals.push_back(n_board);
    }
    out.views.push_back(std::move(report));
  }
  const auto refused_list = [&] {
    std::string s;
    for (const auto& r : out.views)
      if (!r.refused.empty()) s += fmt::format("; {}: {}", r.name, r.refused);
    return s;
  };
  if (normals.size() < o.min_views)
    return fail(Errc::ill_conditioned, fmt::format("{} of {} views show the stripe on the board; at least {} are needed{}", normals.size(), views.size(),
                                                   o.min_views, refused_list()));
  for (std::size_t i = 0; i < normals.size(); ++i)
    for (std::size_t j = i + 1; j < normals.size(); ++j) out.board_tilt_deg = std::max(out.board_tilt_deg, angle_deg(normals[i], normals[j]));
  if (out.board_tilt_deg < o.min_board_tilt_deg)
    return fail(Errc::ill_conditioned, fmt::format("the boards of all {} views are within {:.2f} degrees of parallel: their stripes are parallel lines "
                                                   "and the light plane's tilt about them rests on the boards' depths alone; tilt the board "
                                                   "between views (at least {} degrees)",
                                                   normals.size(), out.board_tilt_deg, o.min_board_tilt_deg));
  auto fit = fit_plane(points, o.fit);
  if (!fit) return fail(fit.error(), "the light plane: ");
  // Boards nearly parallel to the light plane show a smear, not a line: left out, and fitted again.
  bool dropped = false;
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (!out.views[v].refused.empty()) continue;
    const double a = angle_deg(views[v].T_camera_board.linear().col(2), fit->plane.normal);
    if (a < o.min_board_to_plane_deg) {
      out.views[v].refused = fmt::format("the board is {:.1f} degrees from the light plane (at least {} needed): its stripe is no line", a, o.min_board_to_plane_deg);
      dropped = true;
    }
  }
  if (dropped) {
    std::vector<Eigen::Vector3d> kept;
    std::vector<std::size_t> kept_view;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (out.views[view_of[i]].refused.empty()) kept.push_back(points[i]), kept_view.push_back(view_of[i]);
    std::size_t used = 0;
    for (const auto& r : out.views) used += r.refused.empty() ? 1 : 0;
    if (used < o.min_views)
      return fail(Errc::ill_conditioned, fmt::format("{} of {} views left once boards near the light plane are left out; at least {} needed{}", used,
                                                     views.size(), o.min_views, refused_list()));
    points = std::move(kept);
    view_of = std::move(kept_view);
    fit = fit_plane(points, o.fit);
    if (!fit) return fail(fit.error(), "the light plane: ");
  }
  out.fit = std::move(*fit);
  std::vector<double> ss(views.size(), 0.0);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (out.fit.inlier[i]) {
      ++out.views[view_of[i]].inliers;
      ss[view_of[i]] += std::pow(out.fit.plane.distance(points[i]), 2);
    }
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (out.views[v].refused.empty()) ++out.views_used;
    if (out.views[v].inliers > 0) out.views[v].rms_mm = std::sqrt(ss[v] / static_cast<double>(out.views[v].inliers));
  }
  return out;
}

}  // namespace ignav::laser
