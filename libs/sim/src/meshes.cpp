// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/meshes.hpp"

#include <cmath>
#include <numbers>

namespace ignav::sim {

namespace {
using Tri = std::array<std::uint32_t, 3>;
void quad(Mesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {  // a b c d counter-clockwise seen from outside
  m.triangles.push_back(Tri{a, b, c});
  m.triangles.push_back(Tri{a, c, d});
}
}  // namespace

Mesh box_mesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Mesh m;
  for (int k = 0; k < 8; ++k) m.points.emplace_back((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
  quad(m, 0, 2, 3, 1);  // z = lo
  quad(m, 4, 5, 7, 6);  // z = hi
  quad(m, 0, 1, 5, 4);  // y = lo
  quad(m, 2, 6, 7, 3);  // y = hi
  quad(m, 0, 4, 6, 2);  // x = lo
  quad(m, 1, 3, 7, 5);  // x = hi
  return m;
}

Mesh sphere_mesh(const Eigen::Vector3d& centre, double r, int rings, int segments) {
  rings = std::max(rings, 2);
  segments = std::max(segments, 3);
  Mesh m;
  m.points.push_back(centre + Eigen::Vector3d(0, 0, r));
  for (int i = 1; i < rings; ++i) {
    const double theta = std::numbers::pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * std::numbers::pi * j / segments;
      m.points.push_back(centre + r * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)));
    }
  }
  m.points.push_back(centre - Eigen::Vector3d(0, 0, r));
  const auto at = [&](int ring, int j) { return static_cast<std::uint32_t>(1 + (ring - 1) * segments + (j % segments)); };
  const auto south = static_cast<std::uint32_t>(m.points.size() - 1);
  for (int j = 0; j < segments; ++j) {
    m.triangles.push_back(Tri{0, at(1, j), at(1, j + 1)});
    for (int i = 1; i + 1 < rings; ++i) quad(m, at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
    m.triangles.push_back(Tri{south, at(rings - 1, j + 1), at(rings - 1, j)});
  }
  return m;
}

Mesh tube_mesh(const TubeShape& s) {
  const int n = std::max(s.segments, 3);
  const bool hollow = s.inner_radius_mm > 0;
  Mesh m;
  // Per segment: outer tip, outer top, then (hollow) inner tip, inner top; else the axis' two ends.
  const auto tip_z = [&](int j) {
    if (s.teeth <= 0) return 0.0;
    const double phase = std::fmod(static_cast<double>(j) * s.teeth / n, 1.0);  // 0 at a tooth's point
    return s.tooth_mm * (1 - std::abs(2 * phase - 1));
  };
  for (int j = 0; j < n; ++j) {
    const double phi = 2 * std::numbers::pi * j / n;
    const Eigen::Vector2d dir(std::cos(phi), std::sin(phi));
    m.points.emplace_back(s.outer_radius_mm * dir.x(), s.outer_radius_mm * dir.y(), tip_z(j));
    m.points.emplace_back(s.outer_radius_mm * dir.x(), s.outer_radius_mm * dir.y(), s.length_mm);
    if (hollow) {
      m.points.emplace_back(s.inner_radius_mm * dir.x(), s.inner_radius_mm * dir.y(), tip_z(j));
      m.points.emplace_back(s.inner_radius_mm * dir.x(), s.inner_radius_mm * dir.y(), s.length_mm);
    }
  }
  const std::uint32_t per = hollow ? 4 : 2;
  const auto v = [&](int j, std::uint32_t k) { return static_cast<std::uint32_t>((j % n) * static_cast<int>(per)) + k; };
  std::uint32_t bottom = 0, top = 0;
  if (!hollow) {
    bottom = static_cast<std::uint32_t>(m.points.size());
    m.points.emplace_back(0, 0, 0);
    top = bottom + 1;
    m.points.emplace_back(0, 0, s.length_mm);
  }
  for (int j = 0; j < n; ++j) {
    quad(m, v(j, 0), v(j + 1, 0), v(j + 1, 1), v(j, 1));  // the outer wall
    if (hollow) {
      quad(m, v(j, 2), v(j, 3), v(j + 1, 3), v(j + 1, 2));  // the inner wall, facing the axis
      quad(m, v(j, 0), v(j, 2), v(j + 1, 2), v(j + 1, 0));  // the tip's rim, facing -z
      quad(m, v(j, 1), v(j + 1, 1), v(j + 1, 3), v(j, 3));  // the top's rim, facing +z
    } else {
      m.triangles.push_back(Tri{bottom, v(j + 1, 0), v(j, 0)});
      m.triangles.push_back(Tri{top, v(j, 1), v(j + 1, 1)});
    }
  }
  return m;
}

Mesh prism_mesh(std::span<const Eigen::Vector2d> outline, std::span<const std::array<std::uint32_t, 3>> cap, double z0, double z1) {
  Mesh m;
  const auto n = static_cast<std::uint32_t>(outline.size());
  for (const auto& p : outline) m.points.emplace_back(p.x(), p.y(), z0);
  for (const auto& p : outline) m.points.emplace_back(p.x(), p.y(), z1);
  for (const auto& t : cap) {
    m.triangles.push_back(Tri{t[0], t[2], t[1]});             // the bottom faces -z
    m.triangles.push_back(Tri{t[0] + n, t[1] + n, t[2] + n});  // the top faces +z
  }
  for (std::uint32_t i = 0; i < n; ++i) quad(m, i, (i + 1) % n, (i + 1) % n + n, i + n);
  return m;
}

Mesh merged(std::span<const Mesh> parts) {
  Mesh out;
  for (const Mesh& part : parts) {
    const auto base = static_cast<std::uint32_t>(out.points.size());
    out.points.insert(out.points.end(), part.points.begin(), part.points.end());
    for (const auto& t : part.triangles) out.triangles.push_back(Tri{t[0] + base, t[1] + base, t[2] + base});
  }
  return out;
}


}  // namespace ignav::sim
