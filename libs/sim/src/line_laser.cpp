// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/line_laser.hpp"

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/laser/triangulation.hpp"

namespace ignav::sim {

namespace {

/// The nearest sheet's hit along a ray (camera frame): the sheet's whiteness there (0..1) and the
/// point, or none.
struct Hit {
  double white = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  bool any = false;
};

Hit cast(const std::vector<PrintedSheet>& sheets, const Eigen::Vector3d& ray) {
  Hit best;
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& s : sheets) {
    const Eigen::Vector3d n = s.T_world_sheet.linear().col(2), o = s.T_world_sheet.translation();
    const double along = n.dot(ray);
    if (std::abs(along) < 1e-9) continue;
    const double t = n.dot(o) / along;
    if (!(t > 0) || t >= nearest) continue;
    const Eigen::Vector3d q = s.T_world_sheet.linear().transpose() * (t * ray - o);  // in the sheet's frame
    if (std::abs(q.x()) > s.width_mm / 2 || std::abs(q.y()) > s.height_mm / 2) continue;
    const int u = std::clamp(static_cast<int>((q.x() / s.width_mm + 0.5) * s.texture.cols), 0, s.texture.cols - 1);
    const int v = std::clamp(static_cast<int>((0.5 - q.y() / s.height_mm) * s.texture.rows), 0, s.texture.rows - 1);
    nearest = t;
    best = Hit{s.texture.at<unsigned char>(v, u) / 255.0, t * ray, true};
  }
  return best;
}

}  // namespace

laser::Plane light_plane(const Eigen::Vector3d& source, const Eigen::Vector3d& towards, const Eigen::Vector3d& spread) {
  const Eigen::Vector3d n = towards.cross(spread).normalized();
  laser::Plane p{n, n.dot(source)};
  if (p.d_mm < 0) p = laser::Plane{-n, -p.d_mm};
  return p;
}

Result<LineLaserRenderer> LineLaserRenderer::create(const PinholeCamera& camera) {
  LineLaserRenderer out;
  out.camera_ = camera;
  out.model_.K << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1;
  out.model_.distortion.assign(camera.distortion.begin(), camera.distortion.end());
  std::vector<Eigen::Vector2d> centres;
  centres.reserve(static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height));
  for (int r = 0; r < camera.height; ++r)
    for (int c = 0; c < camera.width; ++c) centres.emplace_back(c, r);
  auto rays = laser::pixel_rays(out.model_, centres);
  if (!rays) return std::unexpected(rays.error());
  out.rays_ = std::move(*rays);
  return out;
}

Result<cv::Mat> LineLaserRenderer::render(const cv::Mat& laser_off, const std::vector<PrintedSheet>& sheets, const LineLaserOptions& o) const {
  const PinholeCamera& camera = camera_;
  if (laser_off.type() != CV_8UC1 || laser_off.cols != camera.width || laser_off.rows != camera.height)
    return fail(Errc::invalid_argument, fmt::format("the laser-off image must be 8-bit grey of the camera's {}x{} pixels", camera.width, camera.height));
  if (!o.plane_camera.normal.allFinite() || std::abs(o.plane_camera.normal.norm() - 1) > 1e-6 || !std::isfinite(o.plane_camera.d_mm))
    return fail(Errc::invalid_argument, "the light plane needs a unit normal and a finite offset");
  if (!(o.sheet_sd_mm > 0) || !(o.peak >= 0) || !(o.speckle >= 0) || !(o.noise_sigma >= 0))
    return fail(Errc::invalid_argument, "the laser's sheet thickness must be positive, its peak, speckle and noise not negative");
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> n01(0, 1);
  cv::Mat out = laser_off.clone();
  const double reach = 6 * o.sheet_sd_mm;
  const auto light = [&](const Hit& h) {
    const double s = o.plane_camera.distance(h.p);
    return h.white * std::exp(-s * s / (2 * o.sheet_sd_mm * o.sheet_sd_mm));
  };
  for (int r = 0; r < camera.height; ++r)
    for (int c = 0; c < camera.width; ++c) {
      const Hit centre = cast(sheets, rays_[static_cast<std::size_t>(r) * static_cast<std::size_t>(camera.width) + static_cast<std::size_t>(c)]);
      // Far from the sheet by more than a pixel's footprint and six sd: no light.
      if (!centre.any) continue;
      const double footprint = centre.p.z() / camera.fx * 1.5;
      if (std::abs(o.plane_camera.distance(centre.p)) > reach + 4 * footprint) continue;
      std::vector<Eigen::Vector2d> sub;
      for (const double dy : {-0.25, 0.25})
        for (const double dx : {-0.25, 0.25}) sub.emplace_back(c + dx, r + dy);
      auto sub_rays = laser::pixel_rays(model_, sub);
      if (!sub_rays) return std::unexpected(sub_rays.error());
      double sum = 0;
      for (const auto& ray : *sub_rays)
        if (const Hit h = cast(sheets, ray); h.any) sum += light(h) / 4;
      if (sum <= 0) continue;
      const double value = out.at<unsigned char>(r, c) + o.peak * sum * std::max(0.0, 1 + o.speckle * n01(rng)) + o.noise_sigma * n01(rng);
      out.at<unsigned char>(r, c) = cv::saturate_cast<unsigned char>(value);
    }
  return out;
}

}  // namespace ignav::sim
