// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/spine_phantom.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "ignav/sim/meshes.hpp"

namespace ignav::sim {

std::string vertebra_name(int index) { return index < 12 ? fmt::format("T{}", index + 1) : fmt::format("L{}", index - 11); }

namespace {

constexpr double none = -std::numeric_limits<double>::infinity();
constexpr double cortical_hu = 800, cancellous_hu = 220, pedicle_hu = 250, posterior_hu = 700, disc_hu = 90, tissue_hu = 40;

double lerp(double a, double b, double u) { return a + (b - a) * u; }

/// The shape of vertebra k (0: T1) in its own frame, and its placement.
struct Shape {
  double a, b, h, disc, alpha;         // body half width, half depth, height; the disc below; medial angle
  double rw, rh, lp;                   // pedicle radii (across, along z) and length
  double lamina, spinous, slope;       // lamina half thickness; spinous process length and its caudal slope
  double transverse, rt;               // transverse process length and radius
  Eigen::Vector3d junction[2], entry_end[2], inward[2];  // per side (0 left, 1 right): pedicle meets body, its posterior end, axis into the body
  Rigid3 T_lps;
  Eigen::Vector3d lo, hi;              // the bounding box in LPS
};

Shape shape_of(int k) {
  const double u = k / 16.0;
  Shape s{};
  s.a = 13 + 12 * u;
  s.b = 8 + 9 * u;
  s.h = 14 + 13 * u;
  s.disc = 4 + 6 * u;
  // The medial angle: 20 degrees at T1, 8 at T6, 12 at T12, 28 at L5.
  const double deg = k <= 5 ? lerp(20, 8, k / 5.0) : k <= 11 ? lerp(8, 12, (k - 5) / 6.0) : lerp(12, 28, (k - 11) / 5.0);
  s.alpha = deg * std::numbers::pi / 180;
  s.rw = 2.5 + 2.5 * u;
  s.rh = 4.5 + 3 * u;
  s.lp = 10 + 6 * u;
  s.lamina = 2.5 + u;
  s.spinous = 25 + 10 * u;
  s.slope = k < 12 ? 0.8 : 0.15;
  s.transverse = 18 + 6 * u;
  s.rt = 3 + u;
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;  // left is +x in LPS
    s.junction[side] = {sx * 0.55 * s.a, 0.835 * s.b, 0};
    s.inward[side] = {-sx * std::sin(s.alpha), -std::cos(s.alpha), 0};
    s.entry_end[side] = s.junction[side] - s.lp * s.inward[side];
  }
  return s;
}

/// The spine's centreline: vertebra k's body centre (continuous k).
double centre_z(int k) {
  double z = 0;
  for (int i = 0; i < k; ++i) z -= 0.5 * shape_of(i).h + shape_of(i).disc + 0.5 * shape_of(i + 1).h;
  return z;
}
double centre_y(double k) { return k <= 11.5 ? 15 * std::sin(std::numbers::pi * k / 11.5) : -12 * std::sin(std::numbers::pi * (k - 11.5) / 5.5); }

Rigid3 placement(int k) {
  const double z = centre_z(k);
  const double dz = k < 16 ? centre_z(k + 1) - z : z - centre_z(k - 1);
  const Eigen::Vector3d tangent = -Eigen::Vector3d(0, centre_y(k + 0.5) - centre_y(k - 0.5), dz).normalized();  // superior
  Rigid3 T = Rigid3::Identity();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = tangent.cross(x);
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = tangent;
  T.translation() = Eigen::Vector3d(0, centre_y(k), z);
  return T;
}

/// HU of vertebra s's bone at p (its frame), or none.
double bone_hu(const Shape& s, const Eigen::Vector3d& p) {
  double hu = none;
  // The body: an elliptic cylinder with a cortical shell on every face.
  const double e = std::hypot(p.x() / s.a, p.y() / s.b);
  if (e <= 1 && std::abs(p.z()) <= 0.5 * s.h) {
    const double depth = std::min((1 - e) * std::min(s.a, s.b), 0.5 * s.h - std::abs(p.z()));
    hu = depth < 1.5 ? cortical_hu : cancellous_hu;
  }
  for (int side = 0; side < 2; ++side) {
    const Eigen::Vector3d w = p - s.entry_end[side];
    const Eigen::Vector3d d = s.inward[side];
    const double along = w.dot(d);
    if (along >= -s.lamina && along <= s.lp + 3) {
      const Eigen::Vector3d across(-d.y(), d.x(), 0);
      const double q = std::hypot(w.dot(across) / s.rw, p.z() / s.rh);
      if (q <= 1) hu = std::max(hu, (1 - q) * std::min(s.rw, s.rh) < 1.2 ? cortical_hu - 50 : pedicle_hu);
    }
    // The transverse process: a rod from the pedicle's posterior end, out to the side and back.
    const Eigen::Vector3d tip = s.entry_end[side] + s.transverse * Eigen::Vector3d(side == 0 ? 0.95 : -0.95, 0.3, 0);
    const Eigen::Vector3d axis = tip - s.entry_end[side];
    const double t = std::clamp(w.dot(axis) / axis.squaredNorm(), 0.0, 1.0);
    if ((w - t * axis).norm() <= s.rt) hu = std::max(hu, posterior_hu);
  }
  // The lamina joins the pedicles' posterior ends; the spinous process leaves it backwards and down.
  const Eigen::Vector3d& end = s.entry_end[0];
  if (std::abs(p.x()) <= end.x() && std::abs(p.y() - end.y()) <= s.lamina && std::abs(p.z()) <= 0.45 * s.h) hu = std::max(hu, posterior_hu);
  const double back = p.y() - end.y();
  if (back >= 0 && back <= s.spinous + s.lamina && std::abs(p.x()) <= 2.5 + 1.5 * (1 - back / (s.spinous + s.lamina)) &&
      std::abs(p.z() + s.slope * back) <= 0.28 * s.h)
    hu = std::max(hu, posterior_hu - 50);
  return hu;
}

/// The disc between vertebra k and k + 1: in the mean of their frames, between their end plates.
struct Disc {
  Rigid3 T_lps;
  double a, b, half_height;
};

}  // namespace

Result<SpinePhantom> spine_phantom(const SpinePhantomOptions& o) {
  if (o.first < 0 || o.last >= vertebra_count || o.first > o.last)
    return fail(Errc::invalid_argument, fmt::format("the vertebrae {}..{} are not a range within 0 (T1) .. 16 (L5)", o.first, o.last));
  if (!(o.spacing_mm.minCoeff() > 0) || !o.spacing_mm.allFinite())
    return fail(Errc::invalid_argument, fmt::format("the spacing must be positive, not [{}, {}, {}] mm", o.spacing_mm.x(), o.spacing_mm.y(), o.spacing_mm.z()));
  if (o.supersampling < 1 || o.supersampling > 4) return fail(Errc::invalid_argument, fmt::format("supersampling must be 1 to 4, not {}", o.supersampling));
  if (!(o.noise_hu >= 0)) return fail(Errc::invalid_argument, fmt::format("the noise must be 0 or more, not {} HU", o.noise_hu));

  SpinePhantom out;
  std::vector<Shape> shapes;
  for (int k = o.first; k <= o.last; ++k) {
    Shape s = shape_of(k);
    s.T_lps = placement(k);
    const double reach_y = s.entry_end[0].y() + s.lamina + s.spinous;
    const double reach_x = std::abs(s.entry_end[0].x()) + s.transverse + s.rt;
    const double reach_z = 0.5 * s.h + s.slope * (s.spinous + s.lamina);
    s.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    s.hi = -s.lo;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1) ? reach_x : -reach_x, (c & 2) ? reach_y : -s.b, (c & 4) ? reach_z : -reach_z);
      s.lo = s.lo.cwiseMin(s.T_lps * corner);
      s.hi = s.hi.cwiseMax(s.T_lps * corner);
    }
    shapes.push_back(s);
    Vertebra v;
    v.name = vertebra_name(k);
    v.T_lps_vertebra = s.T_lps;
    v.half_width_mm = s.a;
    v.half_depth_mm = s.b;
    v.height_mm = s.h;
    v.medial_angle_rad = s.alpha;
    const double back = s.lamina + s.spinous;
    v.spinous_tip_lps_mm = s.T_lps * Eigen::Vector3d(0, s.entry_end[0].y() + back, -s.slope * back);
    for (int side = 0; side < 2; ++side)
      v.transverse_tips_lps_mm[static_cast<std::size_t>(side)] = s.T_lps * (s.entry_end[side] + s.transverse * Eigen::Vector3d(side == 0 ? 0.95 : -0.95, 0.3, 0));
    out.vertebrae.push_back(v);
    // The trajectory: in where the pedicle's axis leaves the lamina at the back, to 1.5 half depths
    // into the body from the pedicle's junction.
    const int side = (k % 2 == 0) ? 0 : 1;
    const Eigen::Vector3d entry = s.entry_end[side] - s.lamina * s.inward[side];
    const Eigen::Vector3d target = s.junction[side] + 1.5 * s.b * s.inward[side];
    out.plan.trajectories.push_back({fmt::format("{} {}", v.name, side == 0 ? "left" : "right"), s.T_lps * entry, s.T_lps * target});
  }
  std::vector<Disc> discs;
  for (std::size_t i = 0; i + 1 < shapes.size(); ++i) {
    const Shape &up = shapes[i], &down = shapes[i + 1];
    const Eigen::Vector3d top = up.T_lps * Eigen::Vector3d(0, 0, -0.5 * up.h), bottom = down.T_lps * Eigen::Vector3d(0, 0, 0.5 * down.h);
    Disc d;
    d.T_lps = Rigid3::Identity();
    const Eigen::Quaterniond q = Eigen::Quaterniond(up.T_lps.linear()).slerp(0.5, Eigen::Quaterniond(down.T_lps.linear()));
    d.T_lps.linear() = q.toRotationMatrix();
    d.T_lps.translation() = 0.5 * (top + bottom);
    d.a = 0.5 * (up.a + down.a) - 0.5;
    d.b = 0.5 * (up.b + down.b) - 0.5;
    d.half_height = 0.5 * (top - bottom).norm() + 0.3;
    discs.push_back(d);
  }

  // The grid: the soft tissue's width, the rendered vertebrae's length and 10 mm more each end.
  const Eigen::Vector3d tissue_centre(0, -15, 0), tissue_radius(120, 100, 0);
  double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
  for (const auto& s : shapes) {
    z_lo = std::min(z_lo, s.lo.z());
    z_hi = std::max(z_hi, s.hi.z());
  }
  const Eigen::Vector3d lo(-125, -120, z_lo - 10), hi(125, 90, z_hi + 10);
  Volume& ct = out.ct;
  for (int a = 0; a < 3; ++a) ct.dimensions[static_cast<std::size_t>(a)] = static_cast<std::size_t>(std::ceil((hi[a] - lo[a]) / o.spacing_mm[a])) + 1;
  ct.spacing_mm = o.spacing_mm;
  ct.origin_lps_mm = lo;
  ct.voxels.assign(ct.voxel_count(), 0.0f);
  const std::size_t nx = ct.dimensions[0], ny = ct.dimensions[1], nz = ct.dimensions[2];
  const int n = o.supersampling;
  const auto value_at = [&](const Eigen::Vector3d& p, const std::vector<const Shape*>& near, const std::vector<const Disc*>& near_discs) {
    double hu = none;
    for (const Shape* s : near) hu = std::max(hu, bone_hu(*s, s->T_lps.inverse() * p));
    for (const Disc* d : near_discs) {
      const Eigen::Vector3d q = d->T_lps.inverse() * p;
      if (std::abs(q.z()) <= d->half_height && std::hypot(q.x() / d->a, q.y() / d->b) <= 1) hu = std::max(hu, disc_hu);
    }
    if (hu > none) return hu;
    return std::hypot((p.x() - tissue_centre.x()) / tissue_radius.x(), (p.y() - tissue_centre.y()) / tissue_radius.y()) <= 1 ? tissue_hu : -1000.0;
  };
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nz), [&](const tbb::blocked_range<std::size_t>& slices) {
    for (std::size_t k = slices.begin(); k < slices.end(); ++k) {
      const double z = lo.z() + static_cast<double>(k) * o.spacing_mm.z();
      std::vector<const Shape*> near;
      std::vector<const Disc*> near_discs;
      for (const auto& s : shapes)
        if (z >= s.lo.z() - o.spacing_mm.z() && z <= s.hi.z() + o.spacing_mm.z()) near.push_back(&s);
      for (const auto& d : discs)
        if (std::abs(z - d.T_lps.translation().z()) <= d.half_height + 10) near_discs.push_back(&d);
      for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = 0; i < nx; ++i) {
          const Eigen::Vector3d p = lo + Eigen::Vector3d(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)).cwiseProduct(o.spacing_mm);
          bool in_box = false;
          for (const Shape* s : near)
            in_box = in_box || ((p.array() >= s->lo.array() - o.spacing_mm.array()).all() && (p.array() <= s->hi.array() + o.spacing_mm.array()).all());
          double hu = 0;
          if (!in_box || n == 1) {
            hu = in_box ? value_at(p, near, near_discs) : value_at(p, {}, {});
          } else {
            for (int c = 0; c < n * n * n; ++c) {
              const Eigen::Vector3d sub((c % n + 0.5) / n - 0.5, ((c / n) % n + 0.5) / n - 0.5, (c / (n * n) + 0.5) / n - 0.5);
              hu += value_at(p + sub.cwiseProduct(o.spacing_mm), near, near_discs);
            }
            hu /= n * n * n;
          }
          ct.voxels[(k * ny + j) * nx + i] = static_cast<float>(hu);
        }
    }
  });
  if (o.noise_hu > 0) {
    std::mt19937 rng(o.seed);
    std::normal_distribution<float> noise(0.0f, static_cast<float>(o.noise_hu));
    for (float& v : ct.voxels) v += noise(rng);
  }
  return out;
}

Mesh drill_guide_mesh() {
  TubeShape cannula;
  cannula.outer_radius_mm = 3.0;
  cannula.inner_radius_mm = 1.5;
  cannula.length_mm = 90.0;
  cannula.teeth = 4;
  cannula.tooth_mm = 2.0;
  cannula.segments = 32;
  // The handle's part, one solid: an arm out to +x from the cannula's side and a foot at its end
  // towards +y, an L-shaped prism (a single surface: two boxes sharing a face would share edges
  // among four triangles once a file's reader welds their corners).
  const std::array<Eigen::Vector2d, 7> outline{{{3.0, -7.5}, {45.0, -7.5}, {45.0, 7.5}, {45.0, 25.0}, {35.0, 25.0}, {35.0, 7.5}, {3.0, 7.5}}};
  const std::array<std::array<std::uint32_t, 3>, 5> cap{{{0, 1, 2}, {0, 2, 5}, {0, 5, 6}, {5, 2, 3}, {5, 3, 4}}};
  const std::array<Mesh, 2> parts{tube_mesh(cannula), prism_mesh(outline, cap, 60.0, 75.0)};
  return merged(parts);
}

Rigid3 drill_guide_on(const Trajectory& t, double stand_off_mm, double roll_rad) {
  const Eigen::Vector3d along = (t.target_lps_mm - t.entry_lps_mm).normalized();
  const Eigen::Vector3d z = -along;
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  x = x.norm() > 1e-6 ? x.normalized() : Eigen::Vector3d::UnitX();
  x = Eigen::AngleAxisd(roll_rad, z) * x;
  Rigid3 T = Rigid3::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = t.entry_lps_mm - stand_off_mm * along;
  return T;
}

}  // namespace ignav::sim
