// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/lego_phantom.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>

#include <Eigen/Geometry>
#include <fmt/format.h>

namespace ignav::sim {
namespace {

// LEGO system dimensions (mm).
constexpr double kPitch = 8.0;
constexpr double kBrickHeight = 9.6;
constexpr double kPlateHeight = 3.2;
constexpr double kStudRadius = 2.4;
constexpr double kStudHeight = 1.7;
constexpr double kWall = 1.5;
constexpr double kTop = 1.0;
constexpr double kGap = 0.1;  // each part is 0.2 mm smaller than its pitch footprint
constexpr double kTubeOuterRadius = 6.51 / 2.0;
constexpr double kTubeInnerRadius = 4.8 / 2.0;
constexpr int kPlateStuds = 16;

// Rice scan: a polypropylene box around the baseplate, filled to bury the first layer of bricks.
constexpr double kContainerInset = -6.0;  // inner wall 6 mm outside the plate
constexpr double kContainerWall = 2.0;
constexpr double kRiceLevel = kPlateHeight + kBrickHeight + 3.0;
constexpr double kContainerTop = kRiceLevel + 6.0;

/// A brick covering stud cells [i, i + ni) x [j, j + nj), standing on level (0: on the baseplate).
struct Brick {
  int i, j, ni, nj, level;
  [[nodiscard]] double bottom() const { return kPlateHeight + level * kBrickHeight; }
  [[nodiscard]] double top() const { return bottom() + kBrickHeight; }
  [[nodiscard]] bool covers(int ci, int cj) const { return ci >= i && ci < i + ni && cj >= j && cj < j + nj; }
};

// A small staircase that is not symmetric, so that every registration has a unique answer.
constexpr std::array<Brick, 7> kBricks{{
    {2, 2, 4, 2, 0},   // A: 4x2 on the plate
    {11, 3, 2, 4, 0},  // B: 2x4 on the plate
    {4, 10, 2, 2, 0},  // C: 2x2 on the plate
    {9, 11, 4, 2, 0},  // D: 4x2 on the plate
    {3, 3, 4, 2, 1},   // E: 4x2 on A, overhanging it
    {11, 5, 2, 2, 1},  // F: 2x2 on B
    {4, 3, 2, 2, 2},   // G: 2x2 on E
}};
constexpr std::array<char, 7> kBrickNames{'A', 'B', 'C', 'D', 'E', 'F', 'G'};

double box_sdf(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d q = (lo - p).cwiseMax(p - hi);
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double cylinder_sdf(const Eigen::Vector3d& p, double cx, double cy, double r, double z0, double z1) {
  const double dr = std::hypot(p.x() - cx, p.y() - cy) - r;
  const double dz = std::max(z0 - p.z(), p.z() - z1);
  return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0)) + std::min(std::max(dr, dz), 0.0);
}

double stud_sdf(const Eigen::Vector3d& p, int ci, int cj, double base) {
  return cylinder_sdf(p, kPitch * (ci + 0.5), kPitch * (cj + 0.5), kStudRadius, base, base + kStudHeight);
}

Eigen::Vector3d brick_lo(const Brick& b) { return {kPitch * b.i + kGap, kPitch * b.j + kGap, b.bottom()}; }
Eigen::Vector3d brick_hi(const Brick& b) {
  return {kPitch * (b.i + b.ni) - kGap, kPitch * (b.j + b.nj) - kGap, b.top()};
}

/// Signed distance bounds (negative inside) of the solid ABS and of the hull (ABS plus the closed
/// cavities under bricks). Min/max CSG gives lower bounds of the true distance, which is all the
/// partial-volume test needs.
struct Distances {
  double solid;
  double hull;
};

double brick_solid_sdf(const Eigen::Vector3d& p, const Brick& b) {
  const Eigen::Vector3d lo = brick_lo(b);
  const Eigen::Vector3d hi = brick_hi(b);
  const Eigen::Vector3d cavity_lo(lo.x() + kWall, lo.y() + kWall, lo.z() - 1.0);
  const Eigen::Vector3d cavity_hi(hi.x() - kWall, hi.y() - kWall, hi.z() - kTop);
  double d = std::max(box_sdf(p, lo, hi), -box_sdf(p, cavity_lo, cavity_hi));
  // Tubes between the studs of bricks at least two wide, gripping the studs below.
  if (b.ni >= 2 && b.nj >= 2) {
    for (int a = 1; a < b.ni; ++a) {
      for (int c = 1; c < b.nj; ++c) {
        const double cx = kPitch * (b.i + a);
        const double cy = kPitch * (b.j + c);
        const double tube = std::max(cylinder_sdf(p, cx, cy, kTubeOuterRadius, b.bottom(), b.top() - kTop),
                                     -cylinder_sdf(p, cx, cy, kTubeInnerRadius, b.bottom() - 1.0, b.top()));
        d = std::min(d, tube);
      }
    }
  }
  for (int ci = b.i; ci < b.i + b.ni; ++ci) {
    for (int cj = b.j; cj < b.j + b.nj; ++cj) d = std::min(d, stud_sdf(p, ci, cj, b.top()));
  }
  return d;
}

Distances phantom_distances(const Eigen::Vector3d& p) {
  const Eigen::Vector3d plate_lo(kGap, kGap, 0.0);
  const Eigen::Vector3d plate_hi(kPitch * kPlateStuds - kGap, kPitch * kPlateStuds - kGap, kPlateHeight);
  double solid = box_sdf(p, plate_lo, plate_hi);
  double hull = solid;
  // Only parts in the 3x3 stud cells around p can be closer than 8 mm; the clamp keeps the bound valid.
  const int ci = static_cast<int>(std::floor(p.x() / kPitch));
  const int cj = static_cast<int>(std::floor(p.y() / kPitch));
  for (int a = std::max(ci - 1, 0); a <= std::min(ci + 1, kPlateStuds - 1); ++a) {
    for (int b = std::max(cj - 1, 0); b <= std::min(cj + 1, kPlateStuds - 1); ++b) {
      solid = std::min(solid, stud_sdf(p, a, b, kPlateHeight));
    }
  }
  for (const Brick& brick : kBricks) {
    if (ci < brick.i - 1 || ci > brick.i + brick.ni || cj < brick.j - 1 || cj > brick.j + brick.nj) continue;
    solid = std::min(solid, brick_solid_sdf(p, brick));
    hull = std::min(hull, box_sdf(p, brick_lo(brick), brick_hi(brick)));
  }
  hull = std::min(hull, solid);
  return {std::min(solid, kPitch), std::min(hull, kPitch)};
}

double container_wall_sdf(const Eigen::Vector3d& p) {
  const double lo = kContainerInset;
  const double hi = kPitch * kPlateStuds - kContainerInset;
  const Eigen::Vector3d outer_lo(lo - kContainerWall, lo - kContainerWall, -kContainerWall);
  const Eigen::Vector3d outer_hi(hi + kContainerWall, hi + kContainerWall, kContainerTop);
  const Eigen::Vector3d inner_lo(lo, lo, 0.0);
  const Eigen::Vector3d inner_hi(hi, hi, kContainerTop + 1.0);
  return std::max(box_sdf(p, outer_lo, outer_hi), -box_sdf(p, inner_lo, inner_hi));
}

double rice_region_sdf(const Eigen::Vector3d& p) {
  const double lo = kContainerInset;
  const double hi = kPitch * kPlateStuds - kContainerInset;
  return box_sdf(p, Eigen::Vector3d(lo, lo, 0.0), Eigen::Vector3d(hi, hi, kRiceLevel));
}

/// Grain-scale texture in [-1, 1]: value noise on a 1.5 mm lattice, trilinearly interpolated.
double rice_texture(const Eigen::Vector3d& p, std::uint32_t seed) {
  const auto lattice = [seed](std::int64_t x, std::int64_t y, std::int64_t z) {
    std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full ^
                      static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ull ^ (static_cast<std::uint64_t>(seed) << 32);
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 33;
    return static_cast<double>(h >> 11) / static_cast<double>(1ull << 53) * 2.0 - 1.0;
  };
  const Eigen::Vector3d g = p / 1.5;
  const Eigen::Vector3d f = g.array().floor();
  const Eigen::Vector3d t = g - f;
  const auto x = static_cast<std::int64_t>(f.x());
  const auto y = static_cast<std::int64_t>(f.y());
  const auto z = static_cast<std::int64_t>(f.z());
  double v = 0.0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const double w = (dx ? t.x() : 1 - t.x()) * (dy ? t.y() : 1 - t.y()) * (dz ? t.z() : 1 - t.z());
    v += w * lattice(x + dx, y + dy, z + dz);
  }
  return v;
}

struct Materials {
  const LegoPhantomOptions& o;
  bool rice;
  Eigen::Vector3d scene_lo;  // everything non-air lies inside this box (phantom frame)
  Eigen::Vector3d scene_hi;

  struct Sample {
    double hu;
    double boundary_mm;  // lower bound of the distance to the nearest material boundary
  };

  /// HU of one point (no partial volume) and how far the nearest boundary is at least.
  [[nodiscard]] Sample at(const Eigen::Vector3d& p) const {
    const double outside = box_sdf(p, scene_lo, scene_hi);
    if (outside > 0.5) return {o.air_hu, outside};  // most of the field of view: skip the parts
    const Distances d = phantom_distances(p);
    double boundary = std::min(std::abs(d.solid), std::abs(d.hull));
    double hu = o.air_hu;
    if (d.solid <= 0) {
      hu = o.abs_hu;
    } else if (rice) {
      const double wall = container_wall_sdf(p);
      const double region = rice_region_sdf(p);
      boundary = std::min({boundary, std::abs(wall), std::abs(region)});
      if (wall <= 0) {
        hu = o.container_hu;
      } else if (d.hull > 0 && region <= 0) {
        hu = o.rice_hu + o.rice_texture_hu * rice_texture(p, o.seed);
      }
    }
    return {hu, boundary};
  }
};

Result<void> check_options(const LegoPhantomOptions& o) {
  if (!o.spacing_mm.allFinite() || (o.spacing_mm.array() <= 0).any() || (o.spacing_mm.array() > 10).any()) {
    return fail(Errc::invalid_argument, fmt::format("spacing ({}, {}, {}) mm must be positive and at most 10 mm",
                                                    o.spacing_mm.x(), o.spacing_mm.y(), o.spacing_mm.z()));
  }
  if (o.supersampling < 1 || o.supersampling > 8) {
    return fail(Errc::invalid_argument, fmt::format("supersampling {} must be 1..8", o.supersampling));
  }
  for (const double v : {o.field_of_view_mm, o.tilt_deg, o.noise_hu, o.abs_hu, o.rice_hu, o.rice_texture_hu,
                         o.container_hu, o.air_hu}) {
    if (!std::isfinite(v)) return fail(Errc::invalid_argument, "phantom options hold NaN or Inf");
  }
  if (o.noise_hu < 0) return fail(Errc::invalid_argument, fmt::format("noise {} HU must be >= 0", o.noise_hu));
  return {};
}

Rigid3 scan_pose(const LegoPhantomOptions& o) {
  // Lying on the table: phantom x -> L, phantom y -> S, phantom z (studs up) -> A (= -P).
  Eigen::Matrix3d R_lps_table;
  R_lps_table.col(0) = Eigen::Vector3d::UnitX();
  R_lps_table.col(1) = Eigen::Vector3d::UnitZ();
  R_lps_table.col(2) = -Eigen::Vector3d::UnitY();
  const Eigen::Vector3d centre_phantom(kPitch * kPlateStuds / 2, kPitch * kPlateStuds / 2, 0.0);
  Rigid3 T = Rigid3::Identity();
  T.linear() = R_lps_table;
  if (o.scan == PhantomScan::angled) {
    const double a = o.tilt_deg * std::numbers::pi / 180.0;
    T.linear() = R_lps_table * (Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()) *
                                Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY())).toRotationMatrix();
    // Rotate about the middle of the bricks so the phantom stays centred in the field of view.
    const Eigen::Vector3d pivot_phantom(centre_phantom.x(), centre_phantom.y(), 15.0);
    T.translation() = Eigen::Vector3d(0.0, 20.0, -190.0) - T.linear() * pivot_phantom;
  } else {
    // The plate's underside rests 40 mm posterior of the isocentre, centred left-right.
    T.translation() = Eigen::Vector3d(0.0, 40.0, -190.0) - T.linear() * centre_phantom;
  }
  return T;
}

std::vector<TruthPoint> fiducials_for(const LegoPhantomOptions& o, const Rigid3& T_lps_phantom) {
  struct Stud {
    int ci, cj, on;  // on: -1 baseplate, else brick index
  };
  const std::array<Stud, 13> studs{{{0, 0, -1}, {15, 0, -1}, {0, 15, -1}, {15, 15, -1}, {2, 2, 0}, {12, 3, 1},
                                    {4, 10, 2}, {12, 12, 3}, {3, 3, 4}, {6, 4, 4}, {12, 6, 5}, {4, 3, 6}, {5, 4, 6}}};
  std::vector<TruthPoint> out;
  for (const Stud& s : studs) {
    const double base = s.on < 0 ? kPlateHeight : kBricks[static_cast<std::size_t>(s.on)].top();
    const double top = base + kStudHeight;
    if (o.scan == PhantomScan::rice && top < kRiceLevel) continue;  // buried: nothing to touch
    const Eigen::Vector3d p_phantom(kPitch * (s.ci + 0.5), kPitch * (s.cj + 0.5), top);
    const std::string on = s.on < 0 ? std::string("the baseplate")
                                    : fmt::format("brick {}", kBrickNames[static_cast<std::size_t>(s.on)]);
    out.push_back(TruthPoint{fmt::format("F-{}", out.size() + 1), T_lps_phantom * p_phantom,
                             fmt::format("top centre of stud ({}, {}) on {}", s.ci, s.cj, on)});
  }
  return out;
}

std::vector<TruthPoint> targets_for(const Rigid3& T_lps_phantom) {
  std::vector<TruthPoint> out;
  for (std::size_t b : {0u, 1u, 2u, 3u, 4u}) {
    const Brick& brick = kBricks[b];
    // Air inside the brick's cavity, at least 1.9 mm from walls, tubes and the studs below.
    const Eigen::Vector3d p(kPitch * brick.i + 4.0, kPitch * brick.j + 3.5, brick.bottom() + (kBrickHeight - kTop) / 2.0);
    out.push_back(TruthPoint{fmt::format("T-{}", out.size() + 1), T_lps_phantom * p,
                             fmt::format("air inside the cavity of brick {}", kBrickNames[b])});
  }
  const Eigen::Vector3d plate(kPitch * kPlateStuds / 2, kPitch * kPlateStuds / 2 - 20.0, kPlateHeight / 2);
  out.push_back(TruthPoint{fmt::format("T-{}", out.size() + 1), T_lps_phantom * plate, "inside the baseplate"});
  return out;
}

}  // namespace

std::string_view to_string(PhantomScan scan) noexcept {
  switch (scan) {
    case PhantomScan::aligned: return "aligned";
    case PhantomScan::angled: return "angled";
    case PhantomScan::rice: return "rice";
  }
  return "aligned";
}

bool lego_phantom_contains(const Eigen::Vector3d& p_phantom_mm) { return phantom_distances(p_phantom_mm).solid <= 0; }

Result<LegoPhantomCt> make_lego_phantom_ct(const LegoPhantomOptions& o) {
  if (auto ok = check_options(o); !ok) return std::unexpected(ok.error());
  const bool rice = o.scan == PhantomScan::rice;
  LegoPhantomCt out;
  out.truth.scan = o.scan;
  out.truth.T_lps_phantom = scan_pose(o);
  const Rigid3& T_lps_phantom = out.truth.T_lps_phantom;
  const Rigid3 T_phantom_lps = T_lps_phantom.inverse();

  // The corners of what the scan holds, to size the volume along z and check the field of view.
  const double lo = rice ? kContainerInset - kContainerWall : 0.0;
  const double hi = kPitch * kPlateStuds - lo;
  const double z_lo = rice ? -kContainerWall : 0.0;
  const double z_hi = rice ? kContainerTop : kPlateHeight + 3 * kBrickHeight + kStudHeight;
  Eigen::Vector3d min_lps = Eigen::Vector3d::Constant(1e9);
  Eigen::Vector3d max_lps = Eigen::Vector3d::Constant(-1e9);
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1) ? hi : lo, (c & 2) ? hi : lo, (c & 4) ? z_hi : z_lo);
    const Eigen::Vector3d p = T_lps_phantom * corner;
    min_lps = min_lps.cwiseMin(p);
    max_lps = max_lps.cwiseMax(p);
    if (std::hypot(p.x(), p.y()) > o.field_of_view_mm / 2 - 2.0) {
      return fail(Errc::invalid_argument,
                  fmt::format("the phantom reaches {:.1f} mm from the isocentre, outside a {:.1f} mm field of view",
                              std::hypot(p.x(), p.y()), o.field_of_view_mm));
    }
  }

  Volume& v = out.ct;
  const Eigen::Vector3d& s = o.spacing_mm;
  const auto n_in_plane = [&](double spacing) { return static_cast<std::size_t>(std::llround(o.field_of_view_mm / spacing)); };
  constexpr double kMargin = 8.0;
  v.dimensions = {n_in_plane(s.x()), n_in_plane(s.y()),
                  static_cast<std::size_t>(std::ceil((max_lps.z() - min_lps.z() + 2 * kMargin) / s.z())) + 1};
  if (v.voxel_count() > 400'000'000) {
    return fail(Errc::invalid_argument,
                fmt::format("spacing ({}, {}, {}) mm gives {}x{}x{} voxels; choose a coarser spacing", s.x(), s.y(),
                            s.z(), v.dimensions[0], v.dimensions[1], v.dimensions[2]));
  }
  v.spacing_mm = s;
  v.origin_lps_mm = Eigen::Vector3d(-o.field_of_view_mm / 2 + s.x() / 2, -o.field_of_view_mm / 2 + s.y() / 2,
                                    min_lps.z() - kMargin);
  v.direction = Eigen::Matrix3d::Identity();
  v.stored_type = ScalarType::int16;
  v.voxels.assign(v.voxel_count(), -3024.0f);

  const Materials materials{o, rice, Eigen::Vector3d(lo, lo, z_lo), Eigen::Vector3d(hi, hi, z_hi)};
  const double radius = 0.5 * s.norm();  // half the voxel diagonal
  const Eigen::Matrix3d R_phantom_lps = T_phantom_lps.linear();
  const int ss = o.supersampling;
  const double fov_r2 = std::pow(o.field_of_view_mm / 2, 2);
  const std::size_t nx = v.dimensions[0], ny = v.dimensions[1], nz = v.dimensions[2];

  const auto slice = [&](std::size_t k) {
    std::mt19937 rng(o.seed * 1'000'003u + static_cast<std::uint32_t>(k));
    std::normal_distribution<double> noise(0.0, 1.0);
    for (std::size_t j = 0; j < ny; ++j) {
      for (std::size_t i = 0; i < nx; ++i) {
        const Eigen::Vector3d p_lps = v.origin_lps_mm + Eigen::Vector3d(i * s.x(), j * s.y(), k * s.z());
        if (p_lps.x() * p_lps.x() + p_lps.y() * p_lps.y() > fov_r2) continue;  // outside the reconstruction
        const Eigen::Vector3d p = T_phantom_lps * p_lps;
        const Materials::Sample centre = materials.at(p);
        double hu = centre.hu;
        if (centre.boundary_mm <= radius && ss > 1) {
          hu = 0.0;
          // Partial volume: average ss^3 samples spread evenly over the voxel.
          for (int a = 0; a < ss; ++a) {
            for (int b = 0; b < ss; ++b) {
              for (int c = 0; c < ss; ++c) {
                const Eigen::Vector3d offset_lps(((a + 0.5) / ss - 0.5) * s.x(), ((b + 0.5) / ss - 0.5) * s.y(),
                                                 ((c + 0.5) / ss - 0.5) * s.z());
                hu += materials.at(p + R_phantom_lps * offset_lps).hu;
              }
            }
          }
          hu /= ss * ss * ss;
        }
        hu += o.noise_hu * noise(rng);
        v.voxels[v.index(i, j, k)] = static_cast<float>(std::clamp(std::round(hu), -3024.0, 32767.0));
      }
    }
  };

  // Slices in parallel; the calling thread works too and alone reports progress.
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  const auto worker = [&] {
    for (std::size_t k = next++; k < nz; k = next++) {
      slice(k);
      ++done;
    }
  };
  std::vector<std::jthread> pool;
  const unsigned helpers = std::max(1u, std::thread::hardware_concurrency()) - 1;
  for (unsigned t = 0; t < helpers; ++t) pool.emplace_back(worker);
  for (std::size_t k = next++; k < nz; k = next++) {
    slice(k);
    ++done;
    if (o.progress) o.progress(static_cast<double>(done) / static_cast<double>(nz));
  }
  pool.clear();  // joins
  if (o.progress) o.progress(1.0);

  out.truth.fiducials = fiducials_for(o, T_lps_phantom);
  out.truth.targets = targets_for(T_lps_phantom);
  return out;
}

}  // namespace ignav::sim
