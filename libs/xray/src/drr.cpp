// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/xray/drr.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "internal.hpp"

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

/// Trilinear at (x, y, z), indices of the padded grid, each within [0.5, n + 0.5].
inline float sample(const float* m, std::size_t sy, std::size_t sz, float x, float y, float z) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y), z0 = static_cast<int>(z);  // positive: truncation is floor
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0), fz = z - static_cast<float>(z0);
  const float* p = m + static_cast<std::size_t>(z0) * sz + static_cast<std::size_t>(y0) * sy + static_cast<std::size_t>(x0);
  const float c00 = p[0] + fx * (p[1] - p[0]);
  const float c10 = p[sy] + fx * (p[sy + 1] - p[sy]);
  const float c01 = p[sz] + fx * (p[sz + 1] - p[sz]);
  const float c11 = p[sz + sy] + fx * (p[sz + sy + 1] - p[sz + sy]);
  const float c0 = c00 + fy * (c10 - c00), c1 = c01 + fy * (c11 - c01);
  return c0 + fz * (c1 - c0);
}

/// out.mu filled for out.dimensions from value(index of voxel (i, j, k) unpadded, i fastest), with
/// the border of one voxel on every side copying its neighbour.
template <class Value>
void pad_into(AttenuationVolume& out, const Value& value) {
  const int nx = out.dimensions[0], ny = out.dimensions[1], nz = out.dimensions[2];
  const std::size_t px = static_cast<std::size_t>(nx) + 2, py = static_cast<std::size_t>(ny) + 2, pz = static_cast<std::size_t>(nz) + 2;
  out.mu.assign(px * py * pz, 0.0f);
  for (std::size_t k = 0; k < pz; ++k)
    for (std::size_t j = 0; j < py; ++j)
      for (std::size_t i = 0; i < px; ++i) {
        const auto ci = static_cast<std::size_t>(std::clamp(static_cast<int>(i) - 1, 0, nx - 1));
        const auto cj = static_cast<std::size_t>(std::clamp(static_cast<int>(j) - 1, 0, ny - 1));
        const auto ck = static_cast<std::size_t>(std::clamp(static_cast<int>(k) - 1, 0, nz - 1));
        out.mu[(k * py + j) * px + i] = value((ck * static_cast<std::size_t>(ny) + cj) * static_cast<std::size_t>(nx) + ci);
      }
}

/// One plane's bilinear value at the crossing (u, v): `at` its first voxel in the padded grid.
inline float bilinear(const float* at, std::size_t su, std::size_t sv, float u, float v) {
  const int iu = static_cast<int>(u), iv = static_cast<int>(v);
  const float fu = u - static_cast<float>(iu), fv = v - static_cast<float>(iv);
  const float* q = at + static_cast<std::size_t>(iu) * su + static_cast<std::size_t>(iv) * sv;
  const float c0 = q[0] + fu * (q[su] - q[0]);
  const float c1 = q[sv] + fu * (q[sv + su] - q[sv]);
  return c0 + fv * (c1 - c0);
}

/// The sum of `count` planes' bilinear values along a ray: from the plane at `plane` (its first
/// voxel in the padded grid) at the crossing (u, v), each next plane sd further with the crossing
/// (du, dv) further (float steps: over a few hundred planes they drift by thousandths of a voxel,
/// far within the border voxel that keeps every read inside the grid). Plain data only, so that it
/// is built twice, for any x86-64 and for one with AVX2 and FMA, chosen when the library loads
/// (gathering 8 planes at a time with AVX2 was slower: 176 ms against 149 on one core).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("default", "arch=x86-64-v3")))
#endif
float march_planes(const float* plane, std::size_t sd, std::size_t su, std::size_t sv, float u, float v, float du, float dv, int count) {
  float even = 0.0f, odd = 0.0f;  // two sums, so that the additions need not wait on each other
  int k = 0;
  for (; k + 1 < count; k += 2) {
    even += bilinear(plane, su, sv, u, v);
    odd += bilinear(plane + sd, su, sv, u + du, v + dv);
    u += 2 * du;
    v += 2 * dv;
    plane += 2 * sd;
  }
  if (k < count) even += bilinear(plane, su, sv, u, v);
  return even + odd;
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
  const float w = static_cast<float>(mu_water);
  pad_into(out, [&](std::size_t index) { return w * std::max(0.0f, 1.0f + ct.voxels[index] / 1000.0f); });
  return out;
}

AttenuationVolume coarser(const AttenuationVolume& mu, int f) {
  if (f <= 1 || mu.mu.empty()) return mu;
  AttenuationVolume out;
  for (std::size_t a = 0; a < 3; ++a) out.dimensions[a] = (mu.dimensions[a] + f - 1) / f;
  out.spacing_mm = mu.spacing_mm * f;
  // New index = (old index - (f - 1) / 2) / f.
  Affine3 A = Affine3::Identity();
  A.linear() = Eigen::Matrix3d::Identity() / f;
  A.translation() = Eigen::Vector3d::Constant(-0.5 * (f - 1) / f);
  out.T_ijk_lps = A * mu.T_ijk_lps;
  const std::size_t sy = static_cast<std::size_t>(mu.dimensions[0]) + 2, sz = sy * (static_cast<std::size_t>(mu.dimensions[1]) + 2);
  const int nx = out.dimensions[0], ny = out.dimensions[1], nz = out.dimensions[2];
  std::vector<float> inner(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz));
  tbb::parallel_for(0, nz, [&](int k) {
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        double sum = 0;
        int n = 0;
        for (int dk = 0; dk < f && k * f + dk < mu.dimensions[2]; ++dk)
          for (int dj = 0; dj < f && j * f + dj < mu.dimensions[1]; ++dj)
            for (int di = 0; di < f && i * f + di < mu.dimensions[0]; ++di) {
              sum += mu.mu[static_cast<std::size_t>(k * f + dk + 1) * sz + static_cast<std::size_t>(j * f + dj + 1) * sy + static_cast<std::size_t>(i * f + di + 1)];
              ++n;
            }
        inner[(static_cast<std::size_t>(k) * static_cast<std::size_t>(ny) + static_cast<std::size_t>(j)) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i)] =
            static_cast<float>(sum / n);
      }
  });
  pad_into(out, [&](std::size_t index) { return inner[index]; });
  return out;
}

Result<Radiograph> render_drr(const AttenuationVolume& mu, const CarmView& view, const Rigid3& T_carm_ct, const DrrOptions& o) {
  if (auto ok = check_view(view); !ok) return std::unexpected(ok.error());
  if (mu.mu.empty() || mu.mu.size() != static_cast<std::size_t>(mu.dimensions[0] + 2) * static_cast<std::size_t>(mu.dimensions[1] + 2) *
                                           static_cast<std::size_t>(mu.dimensions[2] + 2))
    return fail(Errc::invalid_argument, "the attenuation volume holds no voxels");
  if (!T_carm_ct.matrix().allFinite()) return fail(Errc::invalid_argument, "T_carm_ct holds NaN or Inf");
  const bool by_planes = !(o.step_mm > 0);
  const double step = by_planes ? mu.spacing_mm.minCoeff() : o.step_mm;
  if (!std::isfinite(step) || step <= 0) return fail(Errc::invalid_argument, fmt::format("the step must be positive, not {} mm", o.step_mm));
  const auto region = detail::region_of(view, o.roi);
  if (!region) return std::unexpected(region.error());
  const std::array<int, 4> roi = *region;
  Radiograph out;
  out.columns = view.size_px[0];
  out.rows = view.size_px[1];
  out.values.assign(static_cast<std::size_t>(out.columns) * static_cast<std::size_t>(out.rows), 0.0f);
  const Affine3 T = ijk_from_carm(mu, T_carm_ct);
  const Eigen::Vector3d a = T * view.source_mm;
  const std::size_t sy = static_cast<std::size_t>(mu.dimensions[0]) + 2, sz = sy * (static_cast<std::size_t>(mu.dimensions[1]) + 2);
  const float* m = mu.mu.data();
  const float hi_x = static_cast<float>(mu.dimensions[0]) + 0.5f, hi_y = static_cast<float>(mu.dimensions[1]) + 0.5f,
              hi_z = static_cast<float>(mu.dimensions[2]) + 0.5f;
  const std::array<std::size_t, 3> stride{1, sy, sz};
  tbb::parallel_for(tbb::blocked_range<int>(roi[1], roi[1] + roi[3], 2), [&](const tbb::blocked_range<int>& rows) {
    for (int row = rows.begin(); row < rows.end(); ++row)
      for (int col = roi[0]; col < roi[0] + roi[2]; ++col) {
        const Eigen::Vector3d p = pixel_centre(view, col, row);
        const double length = (p - view.source_mm).norm();
        const Eigen::Vector3d b = T * p;
        const auto [t0, t1] = clip(a, b, mu.dimensions);
        if (t0 >= t1) continue;
        float& value = out.values[static_cast<std::size_t>(row) * static_cast<std::size_t>(out.columns) + static_cast<std::size_t>(col)];
        if (!by_planes) {
          const double inside_mm = (t1 - t0) * length;
          const int n = std::max(1, static_cast<int>(std::ceil(inside_mm / step)));
          const double dt = (t1 - t0) / n;
          // In the padded grid (+1), from the first midpoint, in float: n steps of d.
          const Eigen::Vector3f d = ((b - a) * dt).cast<float>();
          const Eigen::Vector3f x0 = (a + (t0 + 0.5 * dt) * (b - a) + Eigen::Vector3d::Ones()).cast<float>();
          float sum = 0.0f;
          for (int k = 0; k < n; ++k) {
            const float fk = static_cast<float>(k);
            // Within the box by the clip; the clamp only guards float rounding at its faces.
            const float x = std::clamp(x0.x() + fk * d.x(), 0.5f, hi_x);
            const float y = std::clamp(x0.y() + fk * d.y(), 0.5f, hi_y);
            const float z = std::clamp(x0.z() + fk * d.z(), 0.5f, hi_z);
            sum += sample(m, sy, sz, x, y, z);
          }
          value = static_cast<float>(sum * (inside_mm / n));
          continue;
        }
        // Plane by plane along the ray's main axis D: each voxel plane s stands for D in
        // [s - 0.5, s + 0.5], weighted by the length of the ray within that slab (the two end slabs
        // cut by the clip), its value bilinear within the plane at the ray's crossing.
        const Eigen::Vector3d ray = b - a;
        int D = 0;
        ray.cwiseAbs().maxCoeff(&D);
        const int U = (D + 1) % 3, V = (D + 2) % 3;
        const double da = a[D], dd = ray[D];
        const double d_lo = std::min(da + t0 * dd, da + t1 * dd), d_hi = std::max(da + t0 * dd, da + t1 * dd);
        const double mm_per_plane = length / std::abs(dd);  // the ray's length per unit of D
        const double du = ray[U] / dd, dv = ray[V] / dd;
        const int s0 = std::clamp(static_cast<int>(std::floor(d_lo + 0.5)), 0, mu.dimensions[static_cast<std::size_t>(D)] - 1);
        const int s1 = std::clamp(static_cast<int>(std::floor(d_hi + 0.5)), 0, mu.dimensions[static_cast<std::size_t>(D)] - 1);
        const std::size_t sd = stride[static_cast<std::size_t>(D)], su = stride[static_cast<std::size_t>(U)], sv = stride[static_cast<std::size_t>(V)];
        // In the padded grid: u, v + 1 at plane s (D index s + 1).
        const float u_at0 = static_cast<float>(a[U] + (s0 - da) * du + 1.0), v_at0 = static_cast<float>(a[V] + (s0 - da) * dv + 1.0);
        const float fdu = static_cast<float>(du), fdv = static_cast<float>(dv);
        const float u_hi = static_cast<float>(mu.dimensions[static_cast<std::size_t>(U)]) + 0.5f;
        const float v_hi = static_cast<float>(mu.dimensions[static_cast<std::size_t>(V)]) + 0.5f;
        // Planes strictly between the end planes cross the ray inside the box (the clip), where
        // u, v lie in [0.5, n + 0.5] up to float rounding, far below the border voxel that keeps
        // every read inside the padded grid: no clamp there. The end planes may lie up to half a
        // plane outside the clipped segment, so their crossing is clamped to the box.
        const auto end = [&](int s) {
          const float fs = static_cast<float>(s - s0);
          return bilinear(m + static_cast<std::size_t>(s + 1) * sd, su, sv, std::clamp(u_at0 + fs * fdu, 0.5f, u_hi), std::clamp(v_at0 + fs * fdv, 0.5f, v_hi));
        };
        if (s0 == s1) {
          value = static_cast<float>(end(s0) * (d_hi - d_lo) * mm_per_plane);
          continue;
        }
        const double first = (s0 + 0.5 - d_lo), last = (d_hi - (s1 - 0.5));
        const float inner = march_planes(m + static_cast<std::size_t>(s0 + 2) * sd, sd, su, sv, u_at0 + fdu, v_at0 + fdv, fdu, fdv, s1 - s0 - 1);
        value = static_cast<float>((inner + first * end(s0) + last * end(s1)) * mm_per_plane);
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
