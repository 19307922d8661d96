// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/carm.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>
#include <fmt/format.h>

namespace ignav {

Result<void> check_view(const CarmView& v) {
  const auto bad = [&](std::string what) { return fail(Errc::invalid_argument, fmt::format("view '{}': {}", v.name, what)); };
  if (!v.source_mm.allFinite() || !v.detector_origin_mm.allFinite() || !v.detector_u.allFinite() || !v.detector_v.allFinite() ||
      !v.pixel_mm.allFinite())
    return bad("every coordinate must be a finite number");
  if (std::abs(v.detector_u.norm() - 1) > 1e-6 || std::abs(v.detector_v.norm() - 1) > 1e-6)
    return bad(fmt::format("detector_u and detector_v must be unit vectors (lengths {:.6f} and {:.6f})", v.detector_u.norm(), v.detector_v.norm()));
  if (std::abs(v.detector_u.dot(v.detector_v)) > 1e-6)
    return bad(fmt::format("detector_u and detector_v must be perpendicular (their dot product is {:.2e})", v.detector_u.dot(v.detector_v)));
  if (!(v.pixel_mm.minCoeff() > 0)) return bad(fmt::format("pixel_mm must be positive, not [{}, {}]", v.pixel_mm.x(), v.pixel_mm.y()));
  if (v.size_px[0] <= 0 || v.size_px[1] <= 0) return bad(fmt::format("size_px must be positive, not [{}, {}]", v.size_px[0], v.size_px[1]));
  const double distance = (v.source_mm - v.detector_origin_mm).dot(detector_normal(v));
  if (std::abs(distance) < 1.0) return bad(fmt::format("the source lies on the detector's plane ({:.3f} mm from it)", std::abs(distance)));
  return {};
}

Eigen::Vector3d pixel_centre(const CarmView& v, double column, double row) {
  return v.detector_origin_mm + column * v.pixel_mm.x() * v.detector_u + row * v.pixel_mm.y() * v.detector_v;
}

Eigen::Vector3d detector_normal(const CarmView& v) {
  Eigen::Vector3d n = v.detector_u.cross(v.detector_v).normalized();
  if (n.dot(v.detector_origin_mm - v.source_mm) < 0) n = -n;
  return n;
}

Eigen::Matrix<double, 3, 4> projection_matrix(const CarmView& v) {
  // A point p meets the detector at s + t (p - s), t = ((o - s).n) / ((p - s).n); its pixel is
  // ((x - o).u / su, (x - o).v / sv). Written homogeneously with w = (p - s).n / ((o - s).n).
  const Eigen::Vector3d n = detector_normal(v);
  const Eigen::Vector3d s = v.source_mm, o = v.detector_origin_mm;
  const double f = (o - s).dot(n);  // the source's distance from the detector plane
  Eigen::Matrix<double, 3, 4> P;
  // column * w = ((s - o).u * w + (p - s).u ) / su with w = (p - s).n / f  ->  rows linear in p.
  const auto row_for = [&](const Eigen::Vector3d& axis, double size) {
    Eigen::Matrix<double, 1, 4> r;
    const Eigen::Vector3d a = ((s - o).dot(axis) / f) * n + axis;  // coefficient of p
    r.head<3>() = a.transpose() / size;
    r(3) = (-(s - o).dot(axis) / f * n.dot(s) - axis.dot(s)) / size;
    return r;
  };
  P.row(0) = row_for(v.detector_u, v.pixel_mm.x());
  P.row(1) = row_for(v.detector_v, v.pixel_mm.y());
  P.row(2).head<3>() = n.transpose() / f;
  P(2, 3) = -n.dot(s) / f;
  return P;
}

std::optional<Eigen::Vector2d> project(const CarmView& v, const Eigen::Vector3d& p) {
  const Eigen::Vector3d h = projection_matrix(v) * p.homogeneous();
  if (!(h.z() > 1e-12)) return std::nullopt;
  return Eigen::Vector2d(h.x() / h.z(), h.y() / h.z());
}

CarmView standard_view(std::string name, double angle_deg, const StandardViewGeometry& g) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-angle_deg * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  CarmView v;
  v.name = std::move(name);
  v.source_mm = R * Eigen::Vector3d(0, g.source_to_isocentre_mm, 0);
  const Eigen::Vector3d centre = R * Eigen::Vector3d(0, g.source_to_isocentre_mm - g.source_to_detector_mm, 0);
  v.detector_u = R * Eigen::Vector3d::UnitX();
  v.detector_v = -Eigen::Vector3d::UnitZ();
  v.pixel_mm = g.pixel_mm;
  v.size_px = g.size_px;
  v.detector_origin_mm = centre - 0.5 * (g.size_px[0] - 1) * g.pixel_mm.x() * v.detector_u - 0.5 * (g.size_px[1] - 1) * g.pixel_mm.y() * v.detector_v;
  return v;
}

}  // namespace ignav
