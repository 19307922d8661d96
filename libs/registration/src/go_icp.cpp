// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/go_icp.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <memory>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <numeric>
#include <new>
#include <queue>
#include <vector>
#ifdef __linux__
#include <sys/mman.h>
#endif

#include <Eigen/Dense>
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "ignav/core/rigid.hpp"
#include "ignav/registration/paired_point.hpp"
#include "point_to_plane.hpp"

namespace ignav::registration {

namespace {
constexpr double kDiskCells = 1.0;  ///< a sample's disk radius, in cells

/// Allocates in 2 MB pages where the system allows it (Linux: transparent huge pages on request).
/// The bounds read the field's grid at random; with 4 KB pages nearly every read misses the TLB.
template <class T>
struct HugePages {
  using value_type = T;
  HugePages() = default;
  template <class U>
  explicit HugePages(const HugePages<U>&) {}
  static constexpr std::size_t kPage = std::size_t{2} << 20;
  T* allocate(std::size_t n) {
    const std::size_t bytes = (n * sizeof(T) + kPage - 1) / kPage * kPage;
    void* p = std::aligned_alloc(kPage, bytes);
    if (!p) throw std::bad_alloc();
#ifdef __linux__
    madvise(p, bytes, MADV_HUGEPAGE);
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, std::size_t) { std::free(p); }
  bool operator==(const HugePages&) const { return true; }
};
}  // namespace

// ------------------------------------------------------------------------------------------------
// Distance field
// ------------------------------------------------------------------------------------------------

struct DistanceField::Impl {
  Eigen::Vector3d origin;  ///< centre of cell (0, 0, 0)
  double h = 1.0;
  double disk_mm = 1.0;
  int nx = 0, ny = 0, nz = 0;
  std::vector<std::uint32_t, HugePages<std::uint32_t>> nearest;  ///< the model sample nearest each cell's centre
  std::vector<DistanceField::Disk, HugePages<DistanceField::Disk>> disks;  ///< per model sample
  Eigen::Vector3d lower, upper;
};

namespace {

/// Squared distance transform of a sampled function along one line (Felzenszwalb and Huttenlocher,
/// "Distance Transforms of Sampled Functions", 2012): out[q] = min_p (q - p)^2 + f[p].
/// `from` carries, per position, the index of the sample its value came from.
void squared_edt_1d(const double* f, const std::uint32_t* from_in, double* out, std::uint32_t* from_out, int n, std::vector<int>& v,
                    std::vector<double>& z) {
  v.resize(static_cast<std::size_t>(n));
  z.resize(static_cast<std::size_t>(n) + 1);
  int k = 0;
  v[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  const auto intersect = [&](int q, int p) {
    return ((f[q] + static_cast<double>(q) * q) - (f[p] + static_cast<double>(p) * p)) / (2.0 * (q - p));
  };
  for (int q = 1; q < n; ++q) {
    double s = intersect(q, v[static_cast<std::size_t>(k)]);
    while (s <= z[static_cast<std::size_t>(k)]) {
      --k;
      s = intersect(q, v[static_cast<std::size_t>(k)]);
    }
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    z[static_cast<std::size_t>(k)] = s;
    z[static_cast<std::size_t>(k) + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[static_cast<std::size_t>(k) + 1] < q) ++k;
    const int p = v[static_cast<std::size_t>(k)];
    out[q] = static_cast<double>(q - p) * (q - p) + f[p];
    from_out[q] = from_in[p];
  }
}

/// The grid cell nearest p (clamped to the grid).
[[gnu::always_inline]] inline std::size_t cell_of(const DistanceField::Grid& g, double inv_h, const Eigen::Vector3d& p) {
  const Eigen::Vector3d c = (p - g.origin) * inv_h;
  const double x = std::clamp(c.x(), 0.0, g.nx - 1.0), y = std::clamp(c.y(), 0.0, g.ny - 1.0), z = std::clamp(c.z(), 0.0, g.nz - 1.0);
  return static_cast<std::size_t>(static_cast<int>(x + 0.5)) +
         static_cast<std::size_t>(g.nx) * (static_cast<std::size_t>(static_cast<int>(y + 0.5)) +
                                           static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(static_cast<int>(z + 0.5)));
}

/// Distance from p to a sample's disk: the surface near the sample, flat, out to the disk's radius.
[[gnu::always_inline]] inline double disk_distance(const DistanceField::Disk& k, const Eigen::Vector3d& p) {
  const double vx = p.x() - k.x, vy = p.y() - k.y, vz = p.z() - k.z;
  const double along = vx * k.nx + vy * k.ny + vz * k.nz;
  const double across = std::sqrt(std::max(vx * vx + vy * vy + vz * vz - along * along, 0.0));
  const double beyond = std::max(across - k.radius, 0.0);
  return std::sqrt(along * along + beyond * beyond);
}

}  // namespace

Result<DistanceField> DistanceField::build(const SurfaceModel& model, double cell_mm, double margin_fraction) {
  if (model.size() == 0) return fail(Errc::invalid_argument, "the model has no surface samples");
  if (!(cell_mm >= 0) || !std::isfinite(cell_mm) || !(margin_fraction >= 0) || !std::isfinite(margin_fraction)) {
    return fail(Errc::invalid_argument, fmt::format("distance field: cell {} mm and margin {} must be finite and >= 0", cell_mm, margin_fraction));
  }
  auto impl = std::make_shared<Impl>();
  impl->lower = impl->upper = model.point(0);
  for (std::size_t i = 1; i < model.size(); ++i) {
    impl->lower = impl->lower.cwiseMin(model.point(i));
    impl->upper = impl->upper.cwiseMax(model.point(i));
  }
  const double longest = (impl->upper - impl->lower).maxCoeff();
  if (!(longest > 0)) return fail(Errc::invalid_argument, "the model is a single point");
  impl->h = cell_mm > 0 ? cell_mm : longest / 100.0;
  const double margin = margin_fraction * longest;
  const Eigen::Vector3d lo = impl->lower.array() - margin, hi = impl->upper.array() + margin;
  const Eigen::Vector3d cells = ((hi - lo) / impl->h).array().ceil() + 1;
  if (cells.prod() > 4.0e8) {
    return fail(Errc::invalid_argument, fmt::format("distance field of {:.0f} x {:.0f} x {:.0f} cells is too large; use a larger cell than {} mm",
                                                    cells.x(), cells.y(), cells.z(), impl->h));
  }
  impl->nx = static_cast<int>(cells.x());
  impl->ny = static_cast<int>(cells.y());
  impl->nz = static_cast<int>(cells.z());
  impl->origin = lo;
  const std::size_t n = static_cast<std::size_t>(impl->nx) * static_cast<std::size_t>(impl->ny) * static_cast<std::size_t>(impl->nz);
  constexpr double kFar = 1e20;
  std::vector<double> f(n, kFar);
  std::vector<std::uint32_t> from(n, 0);
  const auto index = [&](int x, int y, int z) {
    return static_cast<std::size_t>(x) + static_cast<std::size_t>(impl->nx) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(impl->ny) * static_cast<std::size_t>(z));
  };
  // Each cell holding samples starts from the one nearest its centre.
  std::vector<float> seed(n, std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < model.size(); ++i) {
    const Eigen::Vector3d u = (model.point(i) - impl->origin) / impl->h;
    const Eigen::Vector3d c = u.array().round();
    const std::size_t cell = index(static_cast<int>(c.x()), static_cast<int>(c.y()), static_cast<int>(c.z()));
    const auto offset = static_cast<float>((u - c).squaredNorm());
    if (offset < seed[cell]) {
      seed[cell] = offset;
      f[cell] = 0.0;
      from[cell] = static_cast<std::uint32_t>(i);
    }
  }
  seed = {};
  // Separable: along x, then y, then z, each line through a scratch buffer.
  std::vector<int> v;
  std::vector<double> z, line_in, line_out;
  std::vector<std::uint32_t> from_in, from_out;
  const auto pass = [&](int length, int lines_a, int lines_b, auto at) {
    const auto len = static_cast<std::size_t>(length);
    line_in.resize(len);
    line_out.resize(len);
    from_in.resize(len);
    from_out.resize(len);
    for (int b = 0; b < lines_b; ++b) {
      for (int a = 0; a < lines_a; ++a) {
        for (int q = 0; q < length; ++q) {
          line_in[static_cast<std::size_t>(q)] = f[at(q, a, b)];
          from_in[static_cast<std::size_t>(q)] = from[at(q, a, b)];
        }
        squared_edt_1d(line_in.data(), from_in.data(), line_out.data(), from_out.data(), length, v, z);
        for (int q = 0; q < length; ++q) {
          f[at(q, a, b)] = line_out[static_cast<std::size_t>(q)];
          from[at(q, a, b)] = from_out[static_cast<std::size_t>(q)];
        }
      }
    }
  };
  pass(impl->nx, impl->ny, impl->nz, [&](int q, int a, int b) { return index(q, a, b); });
  pass(impl->ny, impl->nx, impl->nz, [&](int q, int a, int b) { return index(a, q, b); });
  pass(impl->nz, impl->nx, impl->ny, [&](int q, int a, int b) { return index(a, b, q); });
  // The transform measures between cell centres, so a cell's sample is the nearest only to within
  // about a cell; off the surface the next cell's sample is often nearer, and on a curved surface
  // it faces another way. Each cell takes the sample nearest its centre among its own and its 26
  // neighbours' (in place: a cell only ever gets nearer). Far from the surface, where the
  // choice matters little next to the distance, cells keep the transform's.
  {
    constexpr double kRefineCells = 8.0;
    const auto sample_d2 = [&](std::uint32_t i, double cx, double cy, double cz) {
      const Eigen::Vector3d& q = model.point(i);
      return (q.x() - cx) * (q.x() - cx) + (q.y() - cy) * (q.y() - cy) + (q.z() - cz) * (q.z() - cz);
    };
    for (int zz = 0; zz < impl->nz; ++zz) {
      for (int y = 0; y < impl->ny; ++y) {
        for (int x = 0; x < impl->nx; ++x) {
          const double cx = impl->origin.x() + impl->h * x, cy = impl->origin.y() + impl->h * y, cz = impl->origin.z() + impl->h * zz;
          const std::size_t here = index(x, y, zz);
          if (f[here] > kRefineCells * kRefineCells) continue;
          std::uint32_t chosen = from[here];
          double d2 = sample_d2(chosen, cx, cy, cz);
          for (int dz = -1; dz <= 1; ++dz) {
            for (int dy = -1; dy <= 1; ++dy) {
              for (int dx = -1; dx <= 1; ++dx) {
                const int ax = x + dx, ay = y + dy, az = zz + dz;
                if (ax < 0 || ay < 0 || az < 0 || ax >= impl->nx || ay >= impl->ny || az >= impl->nz) continue;
                const std::uint32_t candidate = from[index(ax, ay, az)];
                if (candidate == chosen) continue;
                const double e2 = sample_d2(candidate, cx, cy, cz);
                if (e2 < d2) {
                  d2 = e2;
                  chosen = candidate;
                }
              }
            }
          }
          from[here] = chosen;
        }
      }
    }
  }
  impl->nearest.assign(from.begin(), from.end());
  from = {};
  // A point in a cell is measured against the disk of the cell's nearest sample: the surface there,
  // taken as flat out to the radius. The radius reaches from the sample across the cell, so that a
  // point on the surface anywhere in the cell measures near zero whichever nearby sample the cell
  // got. A sample without a normal is a point (radius 0).
  impl->disk_mm = kDiskCells * impl->h;
  impl->disks.reserve(model.size());
  for (std::size_t i = 0; i < model.size(); ++i) {
    const Eigen::Vector3d& p = model.point(i);
    Eigen::Vector3d nrm = model.normal(i);
    const bool oriented = nrm.allFinite() && nrm.norm() > 0.5;
    nrm = oriented ? nrm.normalized() : Eigen::Vector3d::Zero();
    impl->disks.push_back(Disk{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), static_cast<float>(nrm.x()),
                               static_cast<float>(nrm.y()), static_cast<float>(nrm.z()), static_cast<float>(oriented ? impl->disk_mm : 0.0)});
  }
  return DistanceField(std::move(impl));
}

float DistanceField::distance(const Eigen::Vector3d& p) const { return lookup(p).first; }

std::pair<float, std::uint32_t> DistanceField::lookup(const Eigen::Vector3d& p) const {
  const std::uint32_t nearest = impl_->nearest[cell_of(grid(), 1.0 / impl_->h, p)];
  return {static_cast<float>(disk_distance(impl_->disks[nearest], p)), nearest};
}

double DistanceField::cell_mm() const { return impl_->h; }
double DistanceField::disk_mm() const { return impl_->disk_mm; }
DistanceField::Grid DistanceField::grid() const {
  return Grid{impl_->nearest.data(), impl_->disks.data(), impl_->origin, impl_->h, impl_->nx, impl_->ny, impl_->nz};
}
Eigen::Vector3d DistanceField::lower() const { return impl_->lower; }
Eigen::Vector3d DistanceField::upper() const { return impl_->upper; }

// ------------------------------------------------------------------------------------------------
// Go-ICP
// ------------------------------------------------------------------------------------------------

namespace {

constexpr std::size_t kHints = 8;
struct Cube {
  Eigen::Vector3d centre;
  double half = 0;
  double lower = 0;  ///< bound on the trimmed error over the cube
  /// The points that were furthest from the surface when this cube was bounded: its children's
  /// bounds take them first, as they are the likeliest to rule a child out.
  std::array<std::uint8_t, kHints> hint{};
  std::uint8_t hints = 0;
  bool operator>(const Cube& o) const { return lower > o.lower; }
};
/// A rotation cube, with the translation cubes its inner search left open. Lowest bound first;
/// among equal bounds (all zero while the cubes are large), the one whose centre fits best.
struct RotationCube {
  Cube cube;
  double centre_error = 0;
  std::shared_ptr<const std::vector<Cube>> translations;
  Eigen::Vector3d open_lo, open_hi;  ///< the box around the translations its inner search left open
  bool operator>(const RotationCube& o) const {
    return cube.lower > o.cube.lower || (cube.lower == o.cube.lower && centre_error > o.centre_error);
  }
};
using CubeQueue = std::priority_queue<Cube, std::vector<Cube>, std::greater<>>;

Eigen::Vector3d corner(int k) { return Eigen::Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1); }

/// The bounds of the nested branch and bound, over points centred at their centroid.
class Search {
 public:
  Search(const SurfaceModel& model, const DistanceField& field, std::vector<Eigen::Vector3d> centred, std::size_t keep)
      : model_(model), field_(field), grid_(field.grid()), x_(std::move(centred)), keep_(keep), ub_(x_.size()),
        y_(x_.size()), radius_(x_.size()), d_(x_.size()), cells_(x_.size()), disk_(x_.size()), order_(x_.size()), furthest_(x_.size()), seen_(x_.size(), 0) {
    hints_usable_ = x_.size() <= 256;
    norms_.reserve(x_.size());
    for (const auto& p : x_) norms_.push_back(p.norm());
    inv_h_ = 1.0 / grid_.cell_mm;
  }

  /// The field's distance at p (DistanceField::distance, inlined for the inner loops).
  [[nodiscard]] double distance(const Eigen::Vector3d& p) const { return disk_distance(grid_.disks[grid_.nearest[cell_of(grid_, inv_h_, p)]], p); }

  /// Trimmed error of (R, t): the sum of the `keep` smallest squared distances.
  double error(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
    for (std::size_t i = 0; i < x_.size(); ++i) {
      const double d = distance(R * x_[i] + t);
      ub_[i] = d * d;
    }
    return trimmed(ub_);
  }

  /// Trimmed point-to-point ICP with closest points from the field's closest-point transform, then
  /// point to plane on the field's disks (cheap enough to run from every improved bound); returns
  /// the refined (R, t) and its error.
  double local_icp(Eigen::Matrix3d& R, Eigen::Vector3d& t) {
    std::vector<std::pair<double, std::size_t>> order(x_.size());
    std::vector<Eigen::Vector3d> fixed(keep_), moving(keep_);
    std::vector<std::size_t> idx(x_.size());
    double previous = std::numeric_limits<double>::infinity();
    for (int it = 0; it < 50; ++it) {
      for (std::size_t i = 0; i < x_.size(); ++i) {
        const auto [d, nearest] = field_.lookup(R * x_[i] + t);
        order[i] = {static_cast<double>(d) * d, nearest};
        y_[i] = model_.point(nearest);
      }
      std::iota(idx.begin(), idx.end(), 0);
      std::nth_element(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(keep_ - 1), idx.end(),
                       [&](std::size_t a, std::size_t b) { return order[a].first < order[b].first; });
      double e = 0;
      for (std::size_t k = 0; k < keep_; ++k) {
        fixed[k] = y_[idx[k]];
        moving[k] = x_[idx[k]];
        e += order[idx[k]].first;
      }
      if (previous - e < 1e-6 * std::max(1.0, e)) break;
      previous = e;
      const Rigid3 T = fit_rigid(fixed, moving);
      R = T.linear();
      t = T.translation();
    }
    // Then point to plane on the disks, accepted only while the field's trimmed error falls: the
    // closest samples' points leave it a little above the minimum of the error the bounds measure
    // (the distance to the disks), and a lower best prunes more. On the bench the final pose now
    // comes from the first ICP starts instead of seconds into the search, and the search needs a
    // third less time.
    double e_now = error(R, t);
    std::vector<std::pair<double, std::uint32_t>> dist(x_.size());
    std::vector<Eigen::Vector3d> plane_p, plane_q, plane_n;
    for (int it = 0; it < 20; ++it) {
      for (std::size_t i = 0; i < x_.size(); ++i) {
        const Eigen::Vector3d q = R * x_[i] + t;
        const std::uint32_t k = grid_.nearest[cell_of(grid_, inv_h_, q)];
        dist[i] = {disk_distance(grid_.disks[k], q), k};
      }
      std::iota(idx.begin(), idx.end(), 0);
      std::nth_element(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(keep_ - 1), idx.end(),
                       [&](std::size_t a, std::size_t b) { return dist[a].first < dist[b].first; });
      plane_p.clear();
      plane_q.clear();
      plane_n.clear();
      for (std::size_t j = 0; j < keep_; ++j) {
        const DistanceField::Disk& k = grid_.disks[dist[idx[j]].second];
        const Eigen::Vector3d n(k.nx, k.ny, k.nz);
        if (n.squaredNorm() < 0.25) continue;  // a sample without a normal: no plane
        plane_p.push_back(R * x_[idx[j]] + t);
        plane_q.emplace_back(k.x, k.y, k.z);
        plane_n.push_back(n);
      }
      const auto step = detail::point_to_plane_step(plane_p, plane_q, plane_n);
      if (!step) break;  // the kept points do not fix all six degrees of freedom
      const Eigen::Matrix3d R2 = step->linear() * R;
      const Eigen::Vector3d t2 = *step * t;
      const double e2 = error(R2, t2);
      if (!(e2 < e_now - 1e-9)) break;
      R = R2;
      t = t2;
      e_now = e2;
    }
    return e_now;
  }

  struct Inner {
    double lower = 0;              ///< no translation does better than this (relaxed by the rotation radius)
    std::vector<Cube> frontier;    ///< translation cubes still open: where the children start
    bool frontier_usable = false;  ///< false: the children start from the whole domain
    Eigen::Vector3d open_lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());  ///< the box around all of them
    Eigen::Vector3d open_hi = -open_lo;
  };

  /// Inner branch and bound over translations, the points rotated by R and each allowed to move
  /// by `rotation_radius` times its distance from the centroid. It stops as soon as some
  /// translation does better than `limit` (the rotation cube must then be split), or when none can
  /// (lower = limit: the cube is discarded). It starts from `start`, the parent rotation cube's open
  /// translation cubes (whatever the parent ruled out holds for its children too), or from the
  /// whole domain. t_best: the translation of the smallest relaxed error seen. `exhaustive`: no
  /// early stop, so that the open cubes left are all too small to split (for a rotation cube that
  /// is itself too small to split: what stays open there is what the search could not resolve).
  Inner translations(const Eigen::Matrix3d& R, double rotation_radius, double limit, double tolerance, Eigen::Vector3d& t_best,
                     const std::vector<Cube>* start, bool exhaustive) {
    for (std::size_t i = 0; i < x_.size(); ++i) {
      y_[i] = R * x_[i];
      radius_[i] = rotation_radius * norms_[i];
    }
    double best = limit;
    CubeQueue queue;
    std::vector<Cube> leaves;  // too small to split further, still open
    const double min_half = 0.25 * field_.cell_mm();
    // A cube's lower bound is the trimmed sum over the points taken so far (the sum of all but the
    // `drop` largest of them never exceeds the trimmed sum over all the points), so a cube is ruled
    // out as soon as it passes the limit. The points go in the order likeliest to get there
    // soon: first those that were furthest from the surface in the parent cube (its hints), then
    // the rest nearest the centroid first (the least rotation radius, so the largest bounds). On
    // the bench a translation cube takes 10-12 point reads on average, most of them in the cubes
    // left open: only those need every point, and their error at the centre (the upper bound).
    const std::size_t drop = x_.size() - keep_;
    // The order: the parent's hints, then the rest nearest the centroid first. The same for all
    // eight children of a cube, so it is made once for them.
    const std::size_t n = x_.size();
    const auto prepare = [&](const Cube* parent) {
      std::size_t m = 0;
      ++stamp_;
      if (parent) {
        for (std::size_t k = 0; k < parent->hints; ++k) {
          order_[m++] = parent->hint[k];
          seen_[parent->hint[k]] = stamp_;
        }
      }
      for (std::size_t i = 0; i < n; ++i) {
        if (seen_[i] != stamp_) order_[m++] = i;
      }
    };
    const double threshold = limit - tolerance;
    const auto bound = [&](const Eigen::Vector3d& c, double h, double parent_lower) {
      ++translation_cubes;
      if (parent_lower >= threshold) return;
      const double gamma_t = std::sqrt(3.0) * h;
      if (drop > 0) std::fill(largest_.begin(), largest_.end(), 0.0);  // ascending
      double sum = 0, dropped = 0;
      // The grid's cells are read at random: a software pipeline keeps a few reads in flight. A
      // point's cell is found and its entry prefetched kAhead points before it is bounded, and its
      // disk kDisk points before.
      constexpr std::size_t kAhead = 6, kDisk = 3;
      const auto cell = [&](std::size_t j) {
        const std::size_t i = order_[j];
        cells_[j] = cell_of(grid_, inv_h_, y_[i] + c);
        __builtin_prefetch(grid_.nearest + cells_[j]);
      };
      const auto disk = [&](std::size_t j) {
        disk_[j] = grid_.disks + grid_.nearest[cells_[j]];
        __builtin_prefetch(disk_[j]);
      };
      for (std::size_t j = 0; j < std::min(n, kAhead); ++j) cell(j);
      for (std::size_t j = 0; j < std::min(n, kDisk); ++j) disk(j);
      for (std::size_t j = 0; j < n; ++j) {
        if (j + kAhead < n) cell(j + kAhead);
        if (j + kDisk < n) disk(j + kDisk);
        const std::size_t i = order_[j];
        const double d = disk_distance(*disk_[j], y_[i] + c) - radius_[i];
        d_[i] = d;
        const double l = std::max(d - gamma_t, 0.0);
        const double v = l * l;
        sum += v;
        if (drop > 0 && v > largest_[0]) {  // keep the `drop` largest, and their sum
          dropped += v - largest_[0];
          std::size_t k = 0;
          while (k + 1 < drop && largest_[k + 1] < v) {
            largest_[k] = largest_[k + 1];
            ++k;
          }
          largest_[k] = v;
        }
        if (sum - dropped >= threshold) return;
      }
      for (std::size_t i = 0; i < x_.size(); ++i) {
        const double u = std::max(d_[i], 0.0);
        ub_[i] = u * u;
      }
      const double upper = trimmed(ub_);
      if (upper < best) {
        best = upper;
        t_best = c;
      }
      const double lower = std::max(parent_lower, sum - dropped);
      if (lower >= threshold) return;
      Cube open{c, h, lower};
      if (hints_usable_) {  // the points furthest out, for the children
        std::iota(furthest_.begin(), furthest_.end(), 0);
        const std::size_t k = std::min(kHints, n);
        std::nth_element(furthest_.begin(), furthest_.begin() + static_cast<std::ptrdiff_t>(k - 1), furthest_.end(),
                         [&](std::size_t a, std::size_t b2) { return d_[a] > d_[b2]; });
        for (std::size_t j = 0; j < k; ++j) open.hint[j] = static_cast<std::uint8_t>(furthest_[j]);
        open.hints = static_cast<std::uint8_t>(k);
      }
      (h > min_half ? queue.push(open) : leaves.push_back(open));
    };
    if (start) {
      for (const Cube& c : *start) {
        prepare(&c);
        bound(c.centre, c.half, c.lower);
      }
    } else {
      prepare(nullptr);
      bound(t_centre_, t_half_, 0.0);
    }
    while (!queue.empty() && (exhaustive || best >= threshold)) {
      const Cube cube = queue.top();
      if (cube.lower >= threshold) break;
      queue.pop();
      prepare(&cube);
      for (int k = 0; k < 8; ++k) bound(cube.centre + cube.half / 2 * corner(k), cube.half / 2, cube.lower);
    }
    Inner out;
    out.lower = best;
    const auto keep_open = [&](const Cube& c) {
      if (c.lower >= threshold) return;
      out.lower = std::min(out.lower, c.lower);
      out.frontier.push_back(c);
      out.open_lo = out.open_lo.cwiseMin((c.centre.array() - c.half).matrix());
      out.open_hi = out.open_hi.cwiseMax((c.centre.array() + c.half).matrix());
    };
    for (; !queue.empty(); queue.pop()) keep_open(queue.top());
    for (const Cube& c : leaves) keep_open(c);
    // Too many to carry, or none (the best translation was a leaf too small to split): the
    // children then search the whole domain again. An empty list would rule everything out.
    out.frontier_usable = !out.frontier.empty() && out.frontier.size() <= max_open_;
    if (!out.frontier_usable) out.frontier.clear();
    return out;
  }

  void set_max_open(std::size_t n) { max_open_ = n; }

  void set_translation_domain(const Eigen::Vector3d& centre, double half) {
    t_centre_ = centre;
    t_half_ = half;
  }
  [[nodiscard]] double largest_norm() const { return *std::max_element(norms_.begin(), norms_.end()); }

  std::size_t translation_cubes = 0;

 private:
  /// The sum of the `keep` smallest: all of them less the few largest, kept in a small sorted list.
  double trimmed(const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    const std::size_t drop = v.size() - keep_;
    if (drop == 0) return s;
    largest_.assign(drop, -1.0);  // ascending
    for (double x : v) {
      if (x <= largest_[0]) continue;
      std::size_t k = 0;
      while (k + 1 < drop && largest_[k + 1] < x) {
        largest_[k] = largest_[k + 1];
        ++k;
      }
      largest_[k] = x;
    }
    for (double x : largest_) s -= x;
    return s;
  }
  std::vector<double> largest_;
  double inv_h_ = 1.0;

  const SurfaceModel& model_;
  const DistanceField& field_;
  DistanceField::Grid grid_;
  std::vector<Eigen::Vector3d> x_;
  std::vector<double> norms_;
  std::size_t keep_;
  std::vector<double> ub_;
  std::vector<Eigen::Vector3d> y_;
  std::vector<double> radius_;
  std::vector<double> d_;  ///< per point: the field's distance at the cube's centre less its rotation radius
  std::vector<std::size_t> cells_;  ///< per point in bound order: its cell in the grid
  std::vector<const DistanceField::Disk*> disk_;  ///< per point in bound order: its cell's disk
  std::vector<std::size_t> order_;  ///< the order in which a bound takes the points
  std::vector<std::size_t> furthest_;  ///< scratch: the points furthest from the surface
  std::vector<std::uint64_t> seen_;  ///< per point: the stamp of the last bound that ordered it
  std::uint64_t stamp_ = 0;
  bool hints_usable_ = false;  ///< point indices fit a hint
  Eigen::Vector3d t_centre_ = Eigen::Vector3d::Zero();
  double t_half_ = 1.0;
  std::size_t max_open_ = 2048;
};

}  // namespace

Result<GoIcpResult> go_icp(const SurfaceModel& model, const DistanceField& field, std::span<const Eigen::Vector3d> points,
                           const GoIcpOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (points.size() < 6) return fail(Errc::invalid_argument, fmt::format("Go-ICP needs at least 6 points, got {}", points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("point {} is NaN or Inf", i));
  }
  if (!(o.outlier_fraction >= 0 && o.outlier_fraction <= 0.5) || !(o.tolerance_mm2 >= 0) || !(o.tolerance_mm2 > 0 || o.tolerance_normalized > 0) ||
      !std::isfinite(o.tolerance_mm2) || !std::isfinite(o.tolerance_normalized) || !(o.time_limit_s > 0) || o.search_points < 6 ||
      !(o.basin_mm >= 0) || !std::isfinite(o.basin_mm)) {
    return fail(Errc::invalid_argument, fmt::format("Go-ICP options: outlier fraction {} must be 0..0.5, tolerance {} mm^2 (or, at 0, the "
                                                    "normalised {}) and time limit {} s positive, search points {} >= 6, basin {} mm "
                                                    "finite and >= 0",
                                                    o.outlier_fraction, o.tolerance_mm2, o.tolerance_normalized, o.time_limit_s, o.search_points,
                                                    o.basin_mm));
  }
  // The search runs on a spread subset of the points, centred at their centroid.
  const std::vector<Eigen::Vector3d> subset = farthest_point_sample(points, o.search_points);
  const std::size_t n = subset.size();
  const std::size_t keep = std::max<std::size_t>(6, n - static_cast<std::size_t>(std::floor(o.outlier_fraction * static_cast<double>(n))));
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : subset) centroid += p / static_cast<double>(n);
  std::vector<Eigen::Vector3d> centred;
  for (const auto& p : subset) centred.push_back(p - centroid);
  // Nearest the centroid first: the bounds take the points in this order (see Search::translations).
  std::sort(centred.begin(), centred.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.squaredNorm() < b.squaredNorm(); });
  // The traced points' centroid lies on or near the model: translations over its bounding box.
  const Eigen::Vector3d box_centre = 0.5 * (field.lower() + field.upper());
  const double domain_half = 0.5 * (field.upper() - field.lower()).maxCoeff() + field.cell_mm();
  const Eigen::Vector3d domain_lo = box_centre.array() - domain_half, domain_hi = box_centre.array() + domain_half;
  const auto make_search = [&] {
    Search s(model, field, centred, keep);
    s.set_translation_domain(box_centre, domain_half);
    s.set_max_open(o.max_open_translations);
    return s;
  };
  // One search for the sequential parts (ICP from improved bounds), and one per worker thread for
  // the bounds, which run in parallel (each holds its own scratch space).
  Search search = make_search();
  tbb::enumerable_thread_specific<Search> workers(make_search);
  const double half_size = 0.5 * (field.upper() - field.lower()).maxCoeff();
  const double tolerance_mm2 = o.tolerance_mm2 > 0 ? o.tolerance_mm2 : o.tolerance_normalized * half_size * half_size;
  const double tolerance = tolerance_mm2 * static_cast<double>(keep);

  GoIcpResult out;
  out.tolerance_mm2 = tolerance_mm2;
  Eigen::Matrix3d best_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d best_t = box_centre;
  double best = search.error(best_R, best_t);
  // A pose ICP arrived at: kept when it lowers the best error.
  const auto offer = [&](double e, const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
    ++out.icp_runs;
    if (e < best) {
      best = e;
      best_R = R;
      best_t = t;
      out.seconds_to_best = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
  };
  // Local ICP from (R, t).
  const auto refine = [&](Eigen::Matrix3d R, Eigen::Vector3d t) {
    const double e = search.local_icp(R, t);
    offer(e, R, t);
  };
  const double pi = std::numbers::pi;
  // A first upper bound: ICP from the identity and from the centres of a coarse grid of rotations,
  // in parallel, taken in order (the same best on any number of threads).
  {
    // Per axis: rotation vectors 45 degrees apart, 280 starts in the ball (and the identity). On
    // the bench the answer comes from them as it did from 912 starts 30 degrees apart, in a third
    // of the time.
    constexpr int kStarts = 8;
    struct Start {
      Eigen::Matrix3d R;
      Eigen::Vector3d t;
      double e = 0;
    };
    std::vector<Start> starts{{Eigen::Matrix3d::Identity(), box_centre}};
    for (int a = 0; a < kStarts * kStarts * kStarts; ++a) {
      const Eigen::Vector3d cell(a % kStarts, (a / kStarts) % kStarts, a / (kStarts * kStarts));
      const Eigen::Vector3d r = pi * ((cell.array() + 0.5) * (2.0 / kStarts) - 1.0).matrix();
      if (r.norm() < pi) starts.push_back({so3_exp(r), box_centre});
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, starts.size(), 8), [&](const tbb::blocked_range<std::size_t>& range) {
      Search& s = workers.local();
      for (std::size_t i = range.begin(); i != range.end(); ++i) starts[i].e = s.local_icp(starts[i].R, starts[i].t);
    });
    for (const Start& s : starts) offer(s.e, s.R, s.t);
  }

  std::priority_queue<RotationCube, std::vector<RotationCube>, std::greater<>> queue;
  for (int k = 0; k < 8; ++k) queue.push(RotationCube{Cube{0.5 * pi * corner(k), 0.5 * pi, 0.0}, 0.0, nullptr, domain_lo, domain_hi});
  // How far the poses of a rotation cube (centre R, radius) with translations in [lo, hi] move the
  // search points from where the best pose puts them, at most: a point moves by radius |x| from
  // the centre rotation, and the farthest translation in a box is at one of its corners. Stops
  // early once past `enough`.
  const auto reach = [&](const Eigen::Matrix3d& R, double radius, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double enough) {
    double far = 0;
    for (const Eigen::Vector3d& x : centred) {
      const Eigen::Vector3d a = (R - best_R) * x - best_t;
      double corner_far = 0;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d t(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
        corner_far = std::max(corner_far, (a + t).squaredNorm());
      }
      far = std::max(far, std::sqrt(corner_far) + radius * x.norm());
      if (far > enough) break;
    }
    return far;
  };
  const double total_volume = std::pow(2 * pi, 3);
  double settled_volume = 0;
  const double finest_radius = 0.25 * field.cell_mm();  // below this, rotating further moves no point by a cell
  bool stopped = false;
  // Rotation cubes too small to split whose bound stayed below the best: the poses the search
  // could not tell from the answer. Each with the box around its open translations.
  struct Unresolved {
    Eigen::Vector3d r;
    double radius;
    Eigen::Vector3d t_lo, t_hi;
    double lower;
  };
  std::vector<Unresolved> unresolved;
  // Rounds: the kBatch lowest-bound cubes are split, their children bounded in parallel against
  // the best error at the start of the round, then taken in order: ICP from each improved bound,
  // then kept or settled against the best as it then stands. The rounds do not depend on the
  // number of threads, so neither does the result.
  constexpr std::size_t kBatch = 8;
  struct Child {
    Eigen::Vector3d r;
    double half = 0, radius = 0;
    bool smallest = false;
    /// The rotation alone keeps every search point within basin_mm of where the best pose puts it:
    /// the inner search runs to the end, so that the box around its open translations holds only
    /// those it could not rule out, tight enough to tell whether the whole cube lies in the
    /// answer's neighbourhood. (A search that stops at the first translation fitting better than
    /// the best leaves large cubes open, and their box reaches past the basin.)
    bool near = false;
    const RotationCube* parent = nullptr;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    Search::Inner inner;
    double centre_error = 0;
  };
  std::vector<RotationCube> parents;
  std::vector<Child> children;
  while (!queue.empty()) {
    if (best - queue.top().cube.lower <= tolerance) break;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed > o.time_limit_s || (o.progress && !o.progress(settled_volume / total_volume))) {
      stopped = true;
      break;
    }
    parents.clear();
    while (parents.size() < kBatch && !queue.empty() && best - queue.top().cube.lower > tolerance) {
      parents.push_back(queue.top());
      queue.pop();
    }
    children.clear();
    for (const RotationCube& parent : parents) {
      const Cube& cube = parent.cube;
      const double half = cube.half / 2;
      const double radius = 2 * std::sin(std::min(std::sqrt(3.0) * half / 2, pi / 2));
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d r = cube.centre + half * corner(k);
        // Cubes wholly outside the ball of rotation vectors (|r| <= pi) hold no rotation.
        if ((r.cwiseAbs().array() - half).max(0.0).matrix().norm() > pi) {
          settled_volume += std::pow(2 * half, 3);
          continue;
        }
        Child c;
        c.r = r;
        c.half = half;
        c.radius = radius;
        c.smallest = radius * search.largest_norm() <= finest_radius;
        c.parent = &parent;
        c.R = so3_exp(c.r);
        // Within the answer's neighbourhood already, with the parent's open translations: set
        // aside without a search (the parent's bound holds for it).
        if (o.basin_mm > 0 && reach(c.R, c.radius, parent.open_lo, parent.open_hi, o.basin_mm) <= o.basin_mm) {
          ++out.rotation_cubes;
          unresolved.push_back(Unresolved{c.r, c.radius, parent.open_lo, parent.open_hi, cube.lower});
          settled_volume += std::pow(2 * half, 3);
          continue;
        }
        c.near = o.basin_mm > 0 && reach(c.R, c.radius, best_t, best_t, o.basin_mm) <= o.basin_mm;
        children.push_back(std::move(c));
      }
    }
    const double limit = best;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, children.size(), 1), [&](const tbb::blocked_range<std::size_t>& range) {
      Search& s = workers.local();
      for (std::size_t i = range.begin(); i != range.end(); ++i) {
        Child& c = children[i];
        c.t = box_centre;
        c.inner = s.translations(c.R, c.radius, limit, tolerance, c.t, c.parent->translations.get(), c.smallest || c.near);
        // The centre rotation at the most promising translation: an upper bound.
        c.centre_error = s.error(c.R, c.t);
      }
    });
    for (Child& c : children) {
      ++out.rotation_cubes;
      if (c.centre_error < best) refine(c.R, c.t);
      const bool open = c.inner.lower < best - tolerance;
      if (open && !c.smallest && o.basin_mm > 0 && c.inner.open_lo.allFinite() &&
          reach(c.R, c.radius, c.inner.open_lo, c.inner.open_hi, o.basin_mm) <= o.basin_mm) {
        // Within the answer's neighbourhood, with its own open translations: not split further.
        unresolved.push_back(Unresolved{c.r, c.radius, c.inner.open_lo, c.inner.open_hi, c.inner.lower});
        settled_volume += std::pow(2 * c.half, 3);
      } else if (open && !c.smallest) {
        auto frontier = c.inner.frontier_usable ? std::make_shared<const std::vector<Cube>>(std::move(c.inner.frontier)) : nullptr;
        // Children that start from the whole domain search all of it.
        const Eigen::Vector3d lo = frontier ? c.inner.open_lo : domain_lo, hi = frontier ? c.inner.open_hi : domain_hi;
        queue.push(RotationCube{Cube{c.r, c.half, c.inner.lower}, c.centre_error, std::move(frontier), lo, hi});
      } else {
        if (open) unresolved.push_back(Unresolved{c.r, c.radius, c.inner.open_lo, c.inner.open_hi, c.inner.lower});
        settled_volume += std::pow(2 * c.half, 3);
      }
    }
  }
  out.upper_bound_mm2 = best;
  // How far those poses move the search points from where the answer puts them, at most.
  for (const Unresolved& u : unresolved) {
    if (u.lower >= best - tolerance) continue;  // ruled out by a best found later
    ++out.unresolved_cubes;
    out.unresolved_within_mm = std::max(out.unresolved_within_mm, reach(so3_exp(u.r), u.radius, u.t_lo, u.t_hi, std::numeric_limits<double>::infinity()));
  }
  out.lower_bound_mm2 = queue.empty() ? best : std::min(best, queue.top().cube.lower);
  out.optimal = !stopped;
  out.translation_cubes = search.translation_cubes;
  for (const Search& s : workers) out.translation_cubes += s.translation_cubes;
  Rigid3 best_T = Rigid3::Identity();
  best_T.linear() = best_R;
  best_T.translation() = best_t - best_R * centroid;
  // Polish on the exact surface, with every point.
  IcpOptions polish;
  polish.initial = best_T;
  polish.trim_fraction = std::max(0.3, 1.0 - o.outlier_fraction);
  auto final_fit = icp(model, points, polish);
  if (final_fit) {
    out.T_model_points = final_fit->T_model_points;
    out.rms_mm = final_fit->rms_mm;
    out.inlier_fraction = final_fit->inlier_fraction;
  } else {
    out.T_model_points = best_T;
    out.rms_mm = std::sqrt(best / static_cast<double>(keep));
    out.inlier_fraction = static_cast<double>(keep) / static_cast<double>(n);
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace ignav::registration
