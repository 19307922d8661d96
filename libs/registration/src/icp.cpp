// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/icp.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <nanoflann.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "ignav/core/rigid.hpp"
#include "ignav/registration/paired_point.hpp"
#include "point_to_plane.hpp"

namespace ignav::registration {

struct SurfaceModel::Impl {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;  ///< zero vectors for a point cloud without normals
  double area_mm2 = 0.0;
  ModelKind kind = ModelKind::mesh;
  bool has_normals = true;
  // nanoflann's dataset interface
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return points.size(); }
  [[nodiscard]] double kdtree_get_pt(std::size_t i, std::size_t d) const { return points[i][static_cast<Eigen::Index>(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Impl>, Impl, 3, std::size_t>;
  std::unique_ptr<Tree> tree;
};

Result<SurfaceModel> SurfaceModel::from_points(std::span<const Eigen::Vector3d> points, std::span<const Eigen::Vector3d> normals) {
  constexpr std::size_t kMinPoints = 10;
  if (points.size() < kMinPoints) {
    return fail(Errc::invalid_argument, fmt::format("a point cloud model needs at least {} points, got {}", kMinPoints, points.size()));
  }
  if (!normals.empty() && normals.size() != points.size()) {
    return fail(Errc::invalid_argument, fmt::format("{} normals for {} points: give one per point, or none", normals.size(), points.size()));
  }
  auto impl = std::make_shared<Impl>();
  impl->kind = ModelKind::point_cloud;
  impl->has_normals = !normals.empty();
  impl->points.assign(points.begin(), points.end());
  impl->normals.resize(points.size(), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("model point {} is NaN or Inf", i));
    if (impl->has_normals) {
      const double length = normals[i].norm();
      if (!(length > 1e-12) || !std::isfinite(length)) {
        return fail(Errc::invalid_argument, fmt::format("model point {} has a normal of length {} (a unit direction is needed)", i, length));
      }
      impl->normals[i] = normals[i] / length;
    }
  }
  Eigen::Vector3d lo = impl->points[0], hi = impl->points[0];
  for (const auto& p : impl->points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (!((hi - lo).norm() > 0)) return fail(Errc::invalid_argument, "every point of the model cloud is the same point");
  impl->tree = std::make_unique<Impl::Tree>(3, *impl, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  return SurfaceModel(std::move(impl));
}

Result<SurfaceModel> SurfaceModel::from_mesh(const Mesh& mesh, double spacing_mm) {
  if (mesh.triangles.empty()) {
    if (mesh.points.empty()) return fail(Errc::invalid_argument, "the model has neither triangles nor points");
    return from_points(mesh.points, mesh.normals.size() == mesh.points.size() ? std::span<const Eigen::Vector3d>(mesh.normals)
                                                                               : std::span<const Eigen::Vector3d>{});
  }
  if (!(spacing_mm > 0) || !std::isfinite(spacing_mm)) {
    return fail(Errc::invalid_argument, fmt::format("surface sampling {} mm must be positive", spacing_mm));
  }
  auto impl = std::make_shared<Impl>();
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& tri = mesh.triangles[f];
    for (auto v : tri) {
      if (v >= mesh.points.size()) {
        return fail(Errc::invalid_argument, fmt::format("triangle {} refers to point {} of {}", f, v, mesh.points.size()));
      }
    }
    const Eigen::Vector3d a = mesh.points[tri[0]], b = mesh.points[tri[1]], c = mesh.points[tri[2]];
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    const double twice_area = cross.norm();
    if (!(twice_area > 0) || !std::isfinite(twice_area)) continue;  // degenerate triangle
    impl->area_mm2 += 0.5 * twice_area;
    const Eigen::Vector3d n = cross / twice_area;
    // Barycentric grid fine enough that its steps along the longest edge are at most the spacing.
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int steps = std::max(1, static_cast<int>(std::ceil(longest / spacing_mm)));
    for (int i = 0; i <= steps; ++i) {
      for (int j = 0; i + j <= steps; ++j) {
        const double u = static_cast<double>(i) / steps, v = static_cast<double>(j) / steps;
        impl->points.push_back(a + u * (b - a) + v * (c - a));
        impl->normals.push_back(n);
      }
    }
  }
  if (impl->points.empty()) return fail(Errc::invalid_argument, "every triangle of the model mesh is degenerate");
  impl->tree = std::make_unique<Impl::Tree>(3, *impl, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  return SurfaceModel(std::move(impl));
}

std::size_t SurfaceModel::size() const { return impl_->points.size(); }
ModelKind SurfaceModel::kind() const { return impl_->kind; }
bool SurfaceModel::has_normals() const { return impl_->has_normals; }
const Eigen::Vector3d& SurfaceModel::point(std::size_t i) const { return impl_->points[i]; }
const Eigen::Vector3d& SurfaceModel::normal(std::size_t i) const { return impl_->normals[i]; }
double SurfaceModel::surface_area_mm2() const { return impl_->area_mm2; }

namespace {
/// nanoflann result set for the single nearest sample, started from a known candidate: the search
/// then prunes every branch further than it (ICP's points move little between iterations).
struct BoundedNearest {
  double best;
  std::size_t index;
  [[nodiscard]] bool full() const { return true; }
  bool addPoint(double d, std::size_t i) {
    if (d < best) {
      best = d;
      index = i;
    }
    return true;
  }
  [[nodiscard]] double worstDist() const { return best; }
};
}  // namespace

std::pair<std::size_t, double> SurfaceModel::nearest(const Eigen::Vector3d& p, std::size_t hint) const {
  if (hint >= impl_->points.size()) return nearest(p);
  BoundedNearest result{(p - impl_->points[hint]).squaredNorm(), hint};
  impl_->tree->findNeighbors(result, p.data(), nanoflann::SearchParams());
  return {result.index, result.best};
}

std::pair<std::size_t, double> SurfaceModel::nearest(const Eigen::Vector3d& p) const {
  std::size_t index = 0;
  double d2 = 0;
  impl_->tree->knnSearch(p.data(), 1, &index, &d2);
  return {index, d2};
}

namespace detail {

Result<Rigid3> point_to_plane_step(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q,
                                   const std::vector<Eigen::Vector3d>& n) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& x : p) c += x / static_cast<double>(p.size());
  double rho = 0;
  for (const auto& x : p) rho += (x - c).squaredNorm() / static_cast<double>(p.size());
  rho = std::max(std::sqrt(rho), 1e-9);
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    Eigen::Matrix<double, 6, 1> J;
    J << (p[i] - c).cross(n[i]) / rho, n[i];
    const double r = n[i].dot(q[i] - p[i]);
    A += J * J.transpose();
    b += J * r;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(A);
  if (!(eig.eigenvalues()(0) > 1e-6 * eig.eigenvalues()(5))) {
    return fail(Errc::ill_conditioned, "the paired points lie on a surface patch that does not fix all six degrees of freedom "
                                       "(a plane, a cylinder or a sphere): trace a part of the surface with more shape");
  }
  const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
  // x -> R (x - c) + c + v
  Rigid3 step = Rigid3::Identity();
  step.linear() = so3_exp(x.head<3>() / rho);
  step.translation() = c + x.tail<3>() - step.linear() * c;
  return step;
}

}  // namespace detail

Result<IcpResult> icp(const SurfaceModel& model, std::span<const Eigen::Vector3d> points, const IcpOptions& o) {
  if (points.size() < 6) return fail(Errc::invalid_argument, fmt::format("ICP needs at least 6 points, got {}", points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("point {} is NaN or Inf", i));
  }
  if (!(o.trim_fraction >= 0.3 && o.trim_fraction <= 1.0) || o.max_iterations < 1 || !(o.tolerance_mm >= 0) || !(o.max_distance_mm > 0)) {
    return fail(Errc::invalid_argument, fmt::format("ICP options: trim fraction {} must be 0.3..1, iterations {} >= 1, tolerance "
                                                    "{} >= 0, max distance {} > 0",
                                                    o.trim_fraction, o.max_iterations, o.tolerance_mm, o.max_distance_mm));
  }
  if (!is_rigid(o.initial.matrix())) return fail(Errc::invalid_argument, "the initial transform is not rigid");
  IcpResult out;
  // Point-to-plane needs the model's normals; a point cloud without them is matched point to point.
  const IcpMetric metric = o.metric == IcpMetric::point_to_plane && !model.has_normals() ? IcpMetric::point_to_point : o.metric;
  out.metric = metric;
  Rigid3 T = o.initial;
  std::vector<std::size_t> match(points.size());
  std::vector<double> d2(points.size());
  std::vector<std::size_t> order(points.size());
  double previous = std::numeric_limits<double>::infinity();
  for (int it = 0; it < o.max_iterations; ++it) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 256), [&](const tbb::blocked_range<std::size_t>& range) {
      for (std::size_t i = range.begin(); i < range.end(); ++i) {
        std::tie(match[i], d2[i]) = it == 0 ? model.nearest(T * points[i]) : model.nearest(T * points[i], match[i]);
      }
    });
    // Trim: the closest fraction of pairs, within the distance limit.
    std::iota(order.begin(), order.end(), 0);
    const auto keep = static_cast<std::size_t>(std::ceil(o.trim_fraction * static_cast<double>(points.size())));
    std::nth_element(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep - 1), order.end(),
                     [&](std::size_t a, std::size_t b) { return d2[a] < d2[b]; });
    std::vector<Eigen::Vector3d> p, q, n;
    double sum = 0;
    for (std::size_t k = 0; k < keep; ++k) {
      const std::size_t i = order[k];
      if (d2[i] > o.max_distance_mm * o.max_distance_mm) continue;
      p.push_back(T * points[i]);
      q.push_back(model.point(match[i]));
      n.push_back(model.normal(match[i]));
      sum += metric == IcpMetric::point_to_plane ? std::pow(n.back().dot(q.back() - p.back()), 2) : d2[i];
    }
    if (p.size() < 6) {
      return fail(Errc::ill_conditioned, fmt::format("only {} points lie within {} mm of the model; start closer (an initial "
                                                     "alignment) or raise the distance limit",
                                                     p.size(), o.max_distance_mm));
    }
    const double rms = std::sqrt(sum / static_cast<double>(p.size()));
    out.rms_history_mm.push_back(rms);
    out.rms_mm = rms;
    out.inlier_fraction = static_cast<double>(p.size()) / static_cast<double>(points.size());
    out.iterations = it + 1;
    if (std::abs(previous - rms) < o.tolerance_mm) {
      out.converged = true;
      break;
    }
    previous = rms;
    if (metric == IcpMetric::point_to_plane) {
      auto step = detail::point_to_plane_step(p, q, n);
      if (!step) return std::unexpected(step.error());
      T = *step * T;
    } else {
      T = fit_rigid(q, p) * T;  // the increment taking the current points onto their closest points
    }
    T.linear() = orthonormalize(T.linear());
  }
  out.T_model_points = T;
  return out;
}

Result<std::vector<Eigen::Vector3d>> downsample(std::span<const Eigen::Vector3d> points, double spacing) {
  if (!(spacing > 0) || !std::isfinite(spacing)) return fail(Errc::invalid_argument, fmt::format("spacing {} mm must be positive", spacing));
  // A hash grid of cells one spacing wide: only the 27 cells around a point can hold a neighbour.
  struct Key {
    long long x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      return static_cast<std::size_t>(k.x * 73856093LL ^ k.y * 19349663LL ^ k.z * 83492791LL);
    }
  };
  std::unordered_map<Key, std::vector<std::size_t>, Hash> grid;
  std::vector<Eigen::Vector3d> kept;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    if (!p.allFinite()) return fail(Errc::invalid_argument, fmt::format("point {} is NaN or Inf", i));
    const Key k{static_cast<long long>(std::floor(p.x() / spacing)), static_cast<long long>(std::floor(p.y() / spacing)),
                static_cast<long long>(std::floor(p.z() / spacing))};
    bool near = false;
    for (long long dx = -1; dx <= 1 && !near; ++dx) {
      for (long long dy = -1; dy <= 1 && !near; ++dy) {
        for (long long dz = -1; dz <= 1 && !near; ++dz) {
          const auto it = grid.find(Key{k.x + dx, k.y + dy, k.z + dz});
          if (it == grid.end()) continue;
          for (std::size_t j : it->second) {
            if ((kept[j] - p).norm() < spacing) {
              near = true;
              break;
            }
          }
        }
      }
    }
    if (near) continue;
    grid[k].push_back(kept.size());
    kept.push_back(p);
  }
  return kept;
}

std::vector<Eigen::Vector3d> farthest_point_sample(std::span<const Eigen::Vector3d> points, std::size_t count) {
  if (points.size() <= count) return {points.begin(), points.end()};
  std::vector<double> gap(points.size(), std::numeric_limits<double>::infinity());
  std::vector<Eigen::Vector3d> out;
  std::size_t next = 0;
  while (out.size() < count) {
    out.push_back(points[next]);
    std::size_t far = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      gap[i] = std::min(gap[i], (points[i] - points[next]).squaredNorm());
      if (gap[i] > gap[far]) far = i;
    }
    next = far;
  }
  return out;
}

}  // namespace ignav::registration
