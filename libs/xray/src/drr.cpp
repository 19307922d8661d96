// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/xray/drr.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <tbb/parallel_for.h>

namespace ignav::xray {

namespace {

/// The part [t0, t1] of a + t (b - a), t in [0, 1], inside the box [-0.5, dim - 0.5]^3; empty when t0 >= t1.
std::pair<double, double> clip(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const std::array<int, 3>& dim) {
  double t0 = 0, t1 = 1;
  for (int ax = 0; ax < 3; ++ax) {
    const double lo = -0.5, hi = dim[static_cast<std::size_t>(ax)] - 0.5;
    const double d = b[ax] - a[ax];
    if (std::abs(d) < 1e-12) {
      if (a[ax] < lo || a[ax] > hi) return {1, 0};
      continue;
    }
    double ta = (lo - a[ax]) / d, tb = (hi - a[ax]) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 >= t1) return {1, 0};
  }
  return {t0, t1};
}

/// Trilinear at (x, y, z) in voxel indices, the border voxels extended to the box's faces.
inline float sample(const AttenuationVolume& v, double x, double y, double z) {
  const int nx = v.dimensions[0], ny = v.dimensions[1], nz = v.dimensions[2];
  const double fx0 = std::floor(x), fy0 = std::floor(y), fz0 = std::floor(z);
  const float fx = static_cast<float>(x - fx0), fy = static_cast<float>(y - fy0), fz = static_cast<float>(z - fz0);
  const int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0), z0 = static_cast<int>(fz0);
  const int xa = std::clamp(x0, 0, nx - 1), xb = std::clamp(x0 + 1, 0, nx - 1);
  const int ya = std::clamp(y0, 0, ny - 1), yb = std::clamp(y0 + 1, 0, ny - 1);
  const int za = std::clamp(z0, 0, nz - 1), zb = std::clamp(z0 + 1, 0, nz - 1);
  const std::size_t sy = static_cast<std::size_t>(nx), sz = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  const float* m = v.mu.data();
  const auto at = [&](int i, int j, int k) { return m[static_cast<std::size_t>(k) * sz + static_cast<std::size_t>(j) * sy + static_cast<std::size_t>(i)]; };
  const float c00 = at(xa, ya, za) + fx * (at(xb, ya, za) - at(xa, ya, za));
  const float c10 = at(xa, yb, za) + fx * (at(xb, yb, za) - at(xa, yb, za));
  const float c01 = at(xa, ya, zb) + fx * (at(xb, ya, zb) - at(xa, ya, zb));
  const float c11 = at(xa, yb, zb) + fx * (at(xb, yb, zb) - at(xa, yb, zb));
  const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
  return c0 + fz * (c1 - c0);
}

Affine3 ijk_from_carm(const AttenuationVolume& mu, const Rigid3& T_carm_ct) { return mu.T_ijk_lps * Affine3(T_carm_ct.inverse().matrix()); }

}  // namespace

Result<AttenuationVolume> attenuation(const Volume& ct, double mu_water) {
  if (ct.voxel_count() == 0 || ct.voxels.size() != ct.voxel_count()) return fail(Errc::invalid_argument, "the CT holds no voxels");
  if (!(mu_water > 0) || !std::isfinite(mu_water)) return fail(Errc::invalid_argument, fmt::format("mu_water must be positive, not {} /mm", mu_water));
  AttenuationVolume out;
  for (int a = 0; a < 3; ++a) out.dimensions[static_cast<std::size_t>(a)] = static_cast<int>(ct.dimensions[static_cast<std::size_t>(a)]);
  out.T_ijk_lps = ct.T_lps_ijk().inverse();
  out.spacing_mm = ct.spacing_mm;
  out.mu.resize(ct.voxels.size());
  const float w = static_cast<float>(mu_water);
  std::transform(ct.voxels.begin(), ct.voxels.end(), out.mu.begin(), [w](float hu) { return w * std::max(0.0f, 1.0f + hu / 1000.0f); });
  return out;
}

Result<Radiograph> render_drr(const AttenuationVolume& mu, const CarmView& view, const Rigid3& T_carm_ct, const DrrOptions& o) {
  if (auto ok = check_view(view); !ok) return std::unexpected(ok.error());
  if (mu.mu.empty() || mu.mu.size() != static_cast<std::size_t>(mu.dimensions[0]) * static_cast<std::size_t>(mu.dimensions[1]) * static_cast<std::size_t>(mu.dimensions[2]))
    return fail(Errc::invalid_argument, "the attenuation volume holds no voxels");
  if (!T_carm_ct.matrix().allFinite()) return fail(Errc::invalid_argument, "T_carm_ct holds NaN or Inf");
  const double step = o.step_mm > 0 ? o.step_mm : mu.spacing_mm.minCoeff();
  if (!std::isfinite(step) || step <= 0) return fail(Errc::invalid_argument, fmt::format("the step must be positive, not {} mm", o.step_mm));
  std::array<int, 4> roi{0, 0, view.size_px[0], view.size_px[1]};
  if (o.roi) {
    roi = *o.roi;
    if (roi[0] < 0 || roi[1] < 0 || roi[2] <= 0 || roi[3] <= 0 || roi[0] + roi[2] > view.size_px[0] || roi[1] + roi[3] > view.size_px[1])
      return fail(Errc::invalid_argument, fmt::format("view '{}': the region ({}, {}) {}x{} is not inside its {}x{} image", view.name, roi[0], roi[1],
                                                      roi[2], roi[3], view.size_px[0], view.size_px[1]));
  }
  Radiograph out;
  out.columns = view.size_px[0];
  out.rows = view.size_px[1];
  out.values.assign(static_cast<std::size_t>(out.columns) * static_cast<std::size_t>(out.rows), 0.0f);
  const Affine3 T = ijk_from_carm(mu, T_carm_ct);
  const Eigen::Vector3d a = T * view.source_mm;
  tbb::parallel_for(roi[1], roi[1] + roi[3], [&](int row) {
    for (int col = roi[0]; col < roi[0] + roi[2]; ++col) {
      const Eigen::Vector3d p = pixel_centre(view, col, row);
      const double length = (p - view.source_mm).norm();
      const Eigen::Vector3d b = T * p;
      const auto [t0, t1] = clip(a, b, mu.dimensions);
      if (t0 >= t1) continue;
      const double inside_mm = (t1 - t0) * length;
      const int n = std::max(1, static_cast<int>(std::ceil(inside_mm / step)));
      const double dt = (t1 - t0) / n;
      const Eigen::Vector3d d = (b - a) * dt;
      Eigen::Vector3d x = a + (t0 + 0.5 * dt) * (b - a);
      float sum = 0.0f;
      for (int k = 0; k < n; ++k, x += d) sum += sample(mu, x.x(), x.y(), x.z());
      out.values[static_cast<std::size_t>(row) * static_cast<std::size_t>(out.columns) + static_cast<std::size_t>(col)] =
          static_cast<float>(sum * (inside_mm / n));
    }
  });
  return out;
}

CarmView downsampled(const CarmView& v, int factor) {
  if (factor <= 1) return v;
  CarmView out = v;
  out.size_px = {std::max(1, v.size_px[0] / factor), std::max(1, v.size_px[1] / factor)};
  out.pixel_mm = v.pixel_mm * factor;
  out.detector_origin_mm = pixel_centre(v, 0.5 * (factor - 1), 0.5 * (factor - 1));
  return out;
}

bool view_sees_volume(const AttenuationVolume& mu, const CarmView& view, const Rigid3& T_carm_ct) {
  const Affine3 T = ijk_from_carm(mu, T_carm_ct);
  const Eigen::Vector3d a = T * view.source_mm;
  const int c = view.size_px[0] - 1, r = view.size_px[1] - 1;
  for (const auto& [col, row] : std::array<std::pair<double, double>, 5>{{{0, 0}, {c, 0}, {0, r}, {c, r}, {0.5 * c, 0.5 * r}}}) {
    const auto [t0, t1] = clip(a, T * pixel_centre(view, col, row), mu.dimensions);
    if (t0 < t1) return true;
  }
  const Affine3 carm_from_ijk = T.inverse();
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d ijk((corner & 1) ? mu.dimensions[0] - 0.5 : -0.5, (corner & 2) ? mu.dimensions[1] - 0.5 : -0.5,
                              (corner & 4) ? mu.dimensions[2] - 0.5 : -0.5);
    if (const auto px = project(view, carm_from_ijk * ijk); px && px->x() >= -0.5 && px->y() >= -0.5 && px->x() <= c + 0.5 && px->y() <= r + 0.5) return true;
  }
  return false;
}

}  // namespace ignav::xray
