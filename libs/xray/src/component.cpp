// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/xray/component.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "internal.hpp"

namespace ignav::xray {

Result<Component> make_component(Mesh mesh, double mu) {
  if (!(mu > 0) || !std::isfinite(mu)) return fail(Errc::invalid_argument, fmt::format("the component's mu must be positive, not {} /mm", mu));
  if (mesh.triangles.empty()) return fail(Errc::invalid_argument, "the component's mesh has no triangles (a point cloud has no inside)");
  for (std::size_t i = 0; i < mesh.points.size(); ++i)
    if (!mesh.points[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("the component's point {} is not finite", i));
  std::unordered_map<std::uint64_t, int> directed;
  const auto key = [](std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = tri[static_cast<std::size_t>(e)], b = tri[static_cast<std::size_t>((e + 1) % 3)];
      if (a >= mesh.points.size() || b >= mesh.points.size())
        return fail(Errc::invalid_argument, fmt::format("the component's triangle {} names vertex {}, but the mesh has {} points", t, std::max(a, b),
                                                        mesh.points.size()));
      if (a == b) return fail(Errc::invalid_argument, fmt::format("the component's triangle {} repeats vertex {}", t, a));
      ++directed[key(a, b)];
    }
  }
  for (const auto& [k, n] : directed) {
    const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
    const auto back = directed.find(key(b, a));
    const int m = back == directed.end() ? 0 : back->second;
    if (n + m == 1)
      return fail(Errc::invalid_argument, fmt::format("the component's mesh is not closed: the edge between vertices {} and {} belongs to one triangle "
                                                      "only (a ray through a hole has no length inside)", a, b));
    if (n + m > 2)
      return fail(Errc::invalid_argument, fmt::format("the component's mesh is not a closed surface: the edge between vertices {} and {} is shared by {} "
                                                      "triangles, not 2", a, b, n + m));
    if (n != 1 || m != 1)
      return fail(Errc::invalid_argument, fmt::format("the component's triangles disagree in orientation across the edge between vertices {} and {}", a, b));
  }
  double volume = signed_volume_mm3(mesh);
  if (!(std::abs(volume) > 1e-9)) return fail(Errc::invalid_argument, "the component's mesh encloses no volume");
  if (volume < 0) {
    for (auto& tri : mesh.triangles) std::swap(tri[1], tri[2]);
    volume = -volume;
  }
  return Component{std::move(mesh), mu, volume};
}

Result<Radiograph> render_component(const Component& c, const CarmView& view, const Rigid3& T, const ComponentRenderOptions& o) {
  if (auto ok = check_view(view); !ok) return std::unexpected(ok.error());
  if (!T.matrix().allFinite()) return fail(Errc::invalid_argument, "T_carm_component holds NaN or Inf");
  const auto region = detail::region_of(view, o.roi);
  if (!region) return std::unexpected(region.error());
  const std::array<int, 4> roi = *region;
  const Eigen::Matrix<double, 3, 4> P = projection_matrix(view);
  std::vector<Eigen::Vector3d> p(c.mesh.points.size());
  std::vector<Eigen::Vector2d> q(c.mesh.points.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = T * c.mesh.points[i];
    const Eigen::Vector3d h = P * p[i].homogeneous();
    if (!(h.z() > 1e-9))
      return fail(Errc::invalid_argument, fmt::format("view '{}': the component reaches the source's plane or behind it (its point {})", view.name, i));
    q[i] = h.head<2>() / h.z();
  }
  const std::size_t columns = static_cast<std::size_t>(view.size_px[0]);
  std::vector<double> length(columns * static_cast<std::size_t>(view.size_px[1]), 0.0);
  const Eigen::Vector3d du = view.detector_u * view.pixel_mm.x(), dv = view.detector_v * view.pixel_mm.y();
  const Eigen::Vector3d to_origin = view.detector_origin_mm - view.source_mm;
  for (const auto& tri : c.mesh.triangles) {
    const std::array<std::uint32_t, 3> v{tri[0], tri[1], tri[2]};
    const Eigen::Vector2d& a = q[v[0]];
    const double area = (q[v[1]] - a).x() * (q[v[2]] - a).y() - (q[v[1]] - a).y() * (q[v[2]] - a).x();
    if (!(std::abs(area) > 1e-14)) continue;  // seen edge on: it covers no pixel's centre
    const double orientation = area > 0 ? 1.0 : -1.0;
    // Each edge's function is computed from its lower-numbered vertex, so the two triangles that
    // share an edge get exactly opposite values; a centre exactly on it goes to the one whose
    // sign s is positive.
    struct Edge {
      Eigen::Vector2d from, along;
      double s;
    };
    std::array<Edge, 3> edges;
    for (std::size_t e = 0; e < 3; ++e) {
      const std::uint32_t u = v[e], w = v[(e + 1) % 3];
      const std::uint32_t lo = std::min(u, w), hi = std::max(u, w);
      edges[e] = {q[lo], q[hi] - q[lo], orientation * (u < w ? 1.0 : -1.0)};
    }
    const Eigen::Vector3d n = (p[v[1]] - p[v[0]]).cross(p[v[2]] - p[v[0]]);
    const double n_p0 = n.dot(p[v[0]] - view.source_mm);
    const Eigen::Vector2d lo = a.cwiseMin(q[v[1]]).cwiseMin(q[v[2]]), hi = a.cwiseMax(q[v[1]]).cwiseMax(q[v[2]]);
    const int c0 = std::max(roi[0], static_cast<int>(std::ceil(lo.x()))), c1 = std::min(roi[0] + roi[2] - 1, static_cast<int>(std::floor(hi.x())));
    const int r0 = std::max(roi[1], static_cast<int>(std::ceil(lo.y()))), r1 = std::min(roi[1] + roi[3] - 1, static_cast<int>(std::floor(hi.y())));
    for (int row = r0; row <= r1; ++row)
      for (int col = c0; col <= c1; ++col) {
        const Eigen::Vector2d x(col, row);
        bool inside = true;
        for (const Edge& e : edges) {
          const Eigen::Vector2d r = x - e.from;
          const double f = e.s * (e.along.x() * r.y() - e.along.y() * r.x());
          if (f < 0 || (f == 0 && e.s < 0)) {
            inside = false;
            break;
          }
        }
        if (!inside) continue;
        // The crossing's distance from the source, added where the ray leaves, subtracted where
        // it enters: |d| n.(p0 - S) / |n.d| in both cases.
        const Eigen::Vector3d d = to_origin + col * du + row * dv;
        const double nd = std::abs(n.dot(d));
        if (!(nd > 0)) continue;
        length[static_cast<std::size_t>(row) * columns + static_cast<std::size_t>(col)] += d.norm() * n_p0 / nd;
      }
  }
  Radiograph out;
  out.columns = view.size_px[0];
  out.rows = view.size_px[1];
  out.values.resize(length.size());
  for (std::size_t i = 0; i < length.size(); ++i) out.values[i] = static_cast<float>(c.mu_per_mm * std::max(0.0, length[i]));
  return out;
}

}  // namespace ignav::xray
