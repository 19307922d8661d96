// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/needle_holder.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

namespace ignav::sim {
namespace {

constexpr double kOutside = std::numeric_limits<double>::quiet_NaN();

/// A metal object: its HU at a point (NaN outside), and a box in patient space that holds it.
struct Object {
  std::function<double(const Eigen::Vector3d&)> hu;
  Eigen::Vector3d lo, hi;
};

Object sphere(const Eigen::Vector3d& c, double radius, double hu) {
  const Eigen::Vector3d r = Eigen::Vector3d::Constant(radius);
  return {[c, radius, hu](const Eigen::Vector3d& p) { return (p - c).squaredNorm() <= radius * radius ? hu : kOutside; }, c - r, c + r};
}

/// A segment from a to b, `radius` thick.
Object rod(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, double hu) {
  const Eigen::Vector3d r = Eigen::Vector3d::Constant(radius);
  return {[a, b, radius, hu](const Eigen::Vector3d& p) {
            const Eigen::Vector3d d = b - a;
            const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
            return (p - (a + t * d)).squaredNorm() <= radius * radius ? hu : kOutside;
          },
          a.cwiseMin(b) - r, a.cwiseMax(b) + r};
}

/// A box of half-sizes `half` at T (its frame), whose HU varies about `hu` by +-`swing` in a
/// pattern a few millimetres across: a threshold near `hu` breaks it into pieces.
Object textured_block(const Rigid3& T, const Eigen::Vector3d& half, double hu, double swing) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d q(corner & 1 ? half.x() : -half.x(), corner & 2 ? half.y() : -half.y(), corner & 4 ? half.z() : -half.z());
    lo = lo.cwiseMin(T * q);
    hi = hi.cwiseMax(T * q);
  }
  const Rigid3 inverse = T.inverse();
  return {[inverse, half, hu, swing](const Eigen::Vector3d& p) {
            const Eigen::Vector3d q = inverse * p;
            if ((q.cwiseAbs() - half).maxCoeff() > 0) return kOutside;
            return hu + swing * std::sin(1.7 * q.x()) * std::sin(1.3 * q.y() + 0.5) * std::sin(2.1 * q.z() + 1.0);
          },
          lo, hi};
}

/// Each voxel that the object (blurred) reaches becomes the mean of its sub-samples: the object's
/// HU where they fall inside it, the voxel's value elsewhere. Each sub-sample is moved by a fixed
/// Gaussian offset of sigma_mm (mm, per LPS axis): the mean is then the object seen through the
/// voxel's box and the scanner's point spread, even where that spread is finer than a voxel.
void paint(Volume& v, const Object& o, const std::array<int, 3>& n, const Eigen::Vector3d& sigma_mm) {
  const Affine3 T = v.T_lps_ijk();
  const Affine3 to_ijk = T.inverse();
  const std::size_t count = static_cast<std::size_t>(n[0] * n[1] * n[2]);
  std::vector<Eigen::Vector3d> offsets(count);
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (auto& d : offsets) d = Eigen::Vector3d(g(rng), g(rng), g(rng)).cwiseProduct(sigma_mm);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  const Eigen::Vector3d reach = 3.0 * sigma_mm;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p(corner & 1 ? o.hi.x() + reach.x() : o.lo.x() - reach.x(), corner & 2 ? o.hi.y() + reach.y() : o.lo.y() - reach.y(),
                            corner & 4 ? o.hi.z() + reach.z() : o.lo.z() - reach.z());
    lo = lo.cwiseMin(to_ijk * p);
    hi = hi.cwiseMax(to_ijk * p);
  }
  std::array<std::ptrdiff_t, 3> first{}, last{};
  for (int a = 0; a < 3; ++a) {
    first[static_cast<std::size_t>(a)] = std::max<std::ptrdiff_t>(0, static_cast<std::ptrdiff_t>(std::floor(lo[a] - 0.5)));
    last[static_cast<std::size_t>(a)] =
        std::min<std::ptrdiff_t>(static_cast<std::ptrdiff_t>(v.dimensions[static_cast<std::size_t>(a)]) - 1, static_cast<std::ptrdiff_t>(std::ceil(hi[a] + 0.5)));
  }
  for (std::ptrdiff_t k = first[2]; k <= last[2]; ++k)
    for (std::ptrdiff_t j = first[1]; j <= last[1]; ++j)
      for (std::ptrdiff_t i = first[0]; i <= last[0]; ++i) {
        double inside_sum = 0;
        int inside = 0;
        std::size_t sample = 0;
        for (int c = 0; c < n[2]; ++c)
          for (int b = 0; b < n[1]; ++b)
            for (int a = 0; a < n[0]; ++a) {
              const Eigen::Vector3d ijk(static_cast<double>(i) + (a + 0.5) / n[0] - 0.5, static_cast<double>(j) + (b + 0.5) / n[1] - 0.5,
                                        static_cast<double>(k) + (c + 0.5) / n[2] - 0.5);
              const double hu = o.hu(T * ijk + offsets[sample++]);
              if (!std::isnan(hu)) {
                inside_sum += hu;
                ++inside;
              }
            }
        if (inside == 0) continue;
        float& voxel = v.voxels[v.index(static_cast<std::size_t>(i), static_cast<std::size_t>(j), static_cast<std::size_t>(k))];
        const double total = n[0] * n[1] * n[2];
        voxel = static_cast<float>(voxel * (total - inside) / total + inside_sum / total);
      }
}

}  // namespace

std::vector<Eigen::Vector3d> spiral_bead_model(std::size_t count, double radius_mm, double length_mm, double turns, double irregularity) {
  // Positions along the helix from steps that grow from one end to the other: a helix evenly
  // beaded is the same turned half a turn about a line across its middle, so its labelling and the
  // reversed one fit alike; growing steps make the reversed one miss (an oscillating pattern of
  // steps does not: its sum stays near the even one, and the reversal fits 18 of 19 beads).
  std::vector<double> u(count, 0.5);
  for (std::size_t b = 1; b < count; ++b)
    u[b] = u[b - 1] + 1.0 + irregularity * (2.0 * static_cast<double>(b - 1) / static_cast<double>(std::max<std::size_t>(count - 2, 1)) - 1.0);
  if (count > 1)
    for (auto& x : u) x /= u.back();
  std::vector<Eigen::Vector3d> out;
  for (std::size_t b = 0; b < count; ++b) {
    const double a = 2 * std::numbers::pi * turns * u[b];
    out.emplace_back(radius_mm * std::cos(a), radius_mm * std::sin(a), length_mm * (u[b] - 0.5));
  }
  return out;
}

Rigid3 default_holder_pose(const NeedleHolderCtOptions& o) {
  const double t = o.tilt_deg * std::numbers::pi / 180;
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(t, 0, 0)) * so3_exp(Eigen::Vector3d(0, 0.7 * t, 0));
  T.translation() = Eigen::Vector3d::Zero();  // the grid is centred on the origin
  return T;
}

Rigid3 robot_on_table(const NeedleHolderCtOptions& o, const robot::NeedleRobotGeometry& g) {
  return default_holder_pose(o) * robot::holder_pose(g, robot::Joints{0, 0, 0, 0}).inverse();
}

Result<NeedleHolderCt> needle_holder_ct(const NeedleHolderCtOptions& o) {
  if (o.dimensions[0] == 0 || o.dimensions[1] == 0 || o.dimensions[2] == 0 || !(o.spacing_mm.minCoeff() > 0))
    return fail(Errc::invalid_argument, "the CT needs voxels: dimensions and spacing must be positive");
  if (o.beads_holder_mm.empty()) return fail(Errc::invalid_argument, "the holder needs at least one bead");
  if (!(o.bead_build_error_mm >= 0) || !std::isfinite(o.bead_build_error_mm))
    return fail(Errc::invalid_argument, fmt::format("the beads' build error must be finite and >= 0, not {} mm", o.bead_build_error_mm));
  if (!(o.bead_diameter_mm > 0) || !(o.holder_radius_mm > 0) || !(o.holder_length_mm > 0) || o.supersampling < 1)
    return fail(Errc::invalid_argument, "bead diameter, holder radius and length must be positive, supersampling at least 1");
  NeedleHolderCt out;
  Volume& v = out.ct;
  v.dimensions = o.dimensions;
  v.spacing_mm = o.spacing_mm;
  v.origin_lps_mm = -0.5 * Eigen::Vector3d(static_cast<double>(o.dimensions[0] - 1) * o.spacing_mm.x(),
                                           static_cast<double>(o.dimensions[1] - 1) * o.spacing_mm.y(),
                                           static_cast<double>(o.dimensions[2] - 1) * o.spacing_mm.z());
  v.voxels.assign(v.voxel_count(), -1000.0f);
  out.T_lps_holder = o.T_lps_holder ? *o.T_lps_holder : default_holder_pose(o);
  const Rigid3& H = out.T_lps_holder;
  const Rigid3 to_holder = H.inverse();
  // The body (soft tissue in an ellipse across the grid), a bone beside the holder, the holder.
  const Affine3 T = v.T_lps_ijk();
  const Eigen::Vector3d half_extent = 0.5 * (T.linear() * Eigen::Vector3d(static_cast<double>(v.dimensions[0]), static_cast<double>(v.dimensions[1]),
                                                                         static_cast<double>(v.dimensions[2]))).cwiseAbs();
  const Eigen::Vector3d bone_axis = H * Eigen::Vector3d(-22, 14, 0);
  for (std::size_t k = 0; k < v.dimensions[2]; ++k)
    for (std::size_t j = 0; j < v.dimensions[1]; ++j)
      for (std::size_t i = 0; i < v.dimensions[0]; ++i) {
        const Eigen::Vector3d p = T * Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const Eigen::Vector3d d = p - v.centre_lps_mm();
        float hu = -1000.0f;
        if (std::pow(d.x() / (0.95 * half_extent.x()), 2) + std::pow(d.y() / (0.9 * half_extent.y()), 2) <= 1) hu = 40.0f;
        if (Eigen::Vector2d(p.x() - bone_axis.x(), p.y() - bone_axis.y()).norm() <= 7.0) hu = 900.0f;
        const Eigen::Vector3d q = to_holder * p;
        if (std::hypot(q.x(), q.y()) <= o.holder_radius_mm && std::abs(q.z()) <= 0.5 * o.holder_length_mm) hu = static_cast<float>(o.holder_hu);
        v.voxels[v.index(i, j, k)] = hu;
      }
  // Sub-samples no further apart than a tenth of the bead along any axis (thick slices get more),
  // so that the coverage, and with it the bead's centroid, is not quantised by the rendering.
  std::array<int, 3> n{};
  for (int a = 0; a < 3; ++a)
    n[static_cast<std::size_t>(a)] = std::max(o.supersampling, static_cast<int>(std::ceil(o.spacing_mm[a] / (0.1 * o.bead_diameter_mm))));
  const double bead_r = 0.5 * o.bead_diameter_mm;
  if (o.robot_parts) {
    // The stages below the holder: steel, in a pattern from 2600 to 4000 HU.
    for (const double x : {-16.0, 16.0}) {
      Rigid3 B = H;
      B.translation() = H * Eigen::Vector3d(x, -21, -18);
      paint(v, textured_block(B, Eigen::Vector3d(5, 3, 12), 3300, 700), n, o.blur_sigma_mm);
    }
  }
  if (o.needle) paint(v, rod(H * Eigen::Vector3d(0, 0, 0.5 * o.holder_length_mm + 10), H * Eigen::Vector3d(0, 0, -150), 0.6, 7000), n, o.blur_sigma_mm);
  std::mt19937 build_rng(o.build_seed);
  std::normal_distribution<double> build(0.0, 1.0);
  for (const auto& b : o.beads_holder_mm) {
    const Eigen::Vector3d as_built = b + o.bead_build_error_mm * Eigen::Vector3d(build(build_rng), build(build_rng), build(build_rng));
    out.beads_lps_mm.push_back(H * as_built);
    paint(v, sphere(out.beads_lps_mm.back(), bead_r, o.bead_hu), n, o.blur_sigma_mm);
  }
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> u(-1, 1), speck_hu(1500, 2600);
  for (std::size_t s = 0; s < o.specks; ++s) {
    const Eigen::Vector3d p = H * Eigen::Vector3d(30 * u(rng), 30 * u(rng), 30 * u(rng));
    out.distractors_lps_mm.push_back(p);
    paint(v, sphere(p, 0.3, speck_hu(rng)), n, o.blur_sigma_mm);
  }
  if (o.stray_bead) {
    out.distractors_lps_mm.push_back(H * Eigen::Vector3d(35, 5, 4));
    paint(v, sphere(out.distractors_lps_mm.back(), bead_r, o.bead_hu), n, o.blur_sigma_mm);
  }
  std::normal_distribution<float> noise(0.0f, static_cast<float>(o.noise_hu));
  if (o.noise_hu > 0)
    for (auto& x : v.voxels) x += noise(rng);
  return out;
}

}  // namespace ignav::sim
