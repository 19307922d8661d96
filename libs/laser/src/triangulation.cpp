// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/laser/triangulation.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>

namespace ignav::laser {

namespace {

Result<void> check_camera(const CameraModel& c) {
  if (!c.K.allFinite() || !(c.K(0, 0) > 0) || !(c.K(1, 1) > 0) || c.K(2, 2) != 1 || c.K(1, 0) != 0 || c.K(2, 0) != 0 || c.K(2, 1) != 0)
    return fail(Errc::invalid_argument, "the camera matrix must be [fx s cx; 0 fy cy; 0 0 1] with positive focal lengths");
  const std::size_t n = c.distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8)
    return fail(Errc::invalid_argument, fmt::format("the distortion holds {} coefficients; expected 0, 4, 5 or 8 (OpenCV's order)", n));
  for (const double d : c.distortion)
    if (!std::isfinite(d)) return fail(Errc::invalid_argument, "the distortion holds a non-finite coefficient");
  return {};
}

/// The normalised, distorted image point of a normalised undistorted one (OpenCV's model).
Eigen::Vector2d distort(const std::vector<double>& d, const Eigen::Vector2d& x) {
  const double k1 = d.size() > 0 ? d[0] : 0, k2 = d.size() > 1 ? d[1] : 0, p1 = d.size() > 2 ? d[2] : 0, p2 = d.size() > 3 ? d[3] : 0;
  const double k3 = d.size() > 4 ? d[4] : 0, k4 = d.size() > 5 ? d[5] : 0, k5 = d.size() > 6 ? d[6] : 0, k6 = d.size() > 7 ? d[7] : 0;
  const double r2 = x.squaredNorm(), r4 = r2 * r2, r6 = r4 * r2;
  const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
  return {x.x() * radial + 2 * p1 * x.x() * x.y() + p2 * (r2 + 2 * x.x() * x.x()),
          x.y() * radial + p1 * (r2 + 2 * x.y() * x.y()) + 2 * p2 * x.x() * x.y()};
}

Eigen::Vector2d to_pixel(const Eigen::Matrix3d& K, const Eigen::Vector2d& x) {
  return {K(0, 0) * x.x() + K(0, 1) * x.y() + K(0, 2), K(1, 1) * x.y() + K(1, 2)};
}

}  // namespace

Eigen::Vector2d project(const CameraModel& camera, const Eigen::Vector3d& p) {
  return to_pixel(camera.K, distort(camera.distortion, p.head<2>() / p.z()));
}

Result<std::vector<Eigen::Vector3d>> pixel_rays(const CameraModel& camera, std::span<const Eigen::Vector2d> pixels) {
  if (auto ok = check_camera(camera); !ok) return std::unexpected(ok.error());
  const Eigen::Matrix3d Kinv = camera.K.inverse();
  std::vector<Eigen::Vector3d> out;
  out.reserve(pixels.size());
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector2d& px = pixels[i];
    if (!px.allFinite()) return fail(Errc::invalid_argument, fmt::format("pixel {} is not finite", i));
    const Eigen::Vector2d distorted = (Kinv * px.homogeneous()).head<2>();
    // Newton's method on distort(x) = distorted, from x = distorted, with a numerical Jacobian;
    // the answer is accepted when it reprojects within 1e-6 px.
    Eigen::Vector2d x = distorted;
    for (int it = 0; it < 30; ++it) {
      const Eigen::Vector2d r = distort(camera.distortion, x) - distorted;
      if ((to_pixel(camera.K, distort(camera.distortion, x)) - px).norm() < 1e-7) break;
      Eigen::Matrix2d J;
      const double h = 1e-7;
      for (int a = 0; a < 2; ++a) {
        Eigen::Vector2d e = x;
        e[a] += h;
        J.col(a) = (distort(camera.distortion, e) - distort(camera.distortion, x)) / h;
      }
      x -= J.partialPivLu().solve(r);
      if (!x.allFinite()) break;
    }
    if (!x.allFinite() || (to_pixel(camera.K, distort(camera.distortion, x)) - px).norm() > 1e-6)
      return fail(Errc::ill_conditioned, fmt::format("pixel ({:.2f}, {:.2f}) cannot be undistorted: the distortion does not invert there "
                                                     "(beyond the calibrated field of view?)",
                                                     px.x(), px.y()));
    out.emplace_back(x.x(), x.y(), 1.0);
  }
  return out;
}

Result<Triangulated> triangulate(const CameraModel& camera, const Plane& plane, std::span<const Eigen::Vector2d> pixels) {
  if (!plane.normal.allFinite() || std::abs(plane.normal.norm() - 1) > 1e-6 || !std::isfinite(plane.d_mm))
    return fail(Errc::invalid_argument, "the light plane needs a unit normal and a finite offset");
  auto rays = pixel_rays(camera, pixels);
  if (!rays) return std::unexpected(rays.error());
  Triangulated out;
  const double grazing = std::sin(1.0 * std::numbers::pi / 180);
  for (std::size_t i = 0; i < rays->size(); ++i) {
    const Eigen::Vector3d& r = (*rays)[i];
    const double along = plane.normal.dot(r);
    const double t = std::abs(along) < grazing * r.norm() ? -1 : plane.d_mm / along;
    if (!(t > 0)) {
      ++out.missed;
      continue;
    }
    out.points.push_back(t * r);
    out.source.push_back(i);
  }
  return out;
}

}  // namespace ignav::laser
