// SPDX-License-Identifier: BSD-3-Clause
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <fmt/format.h>

#include "ignav/xray/component.hpp"
#include "ignav/xray/metrics.hpp"
#include "internal.hpp"

namespace ignav::xray {

namespace {

/// The component's projection at T, in pixels of `view`: the box of its points' projections, or
/// nullopt when none lands on the image.
std::optional<std::array<double, 4>> footprint(const Component& c, const CarmView& view, const Rigid3& T) {
  double c0 = 1e300, r0 = 1e300, c1 = -1e300, r1 = -1e300;
  for (const auto& p : c.mesh.points) {
    const auto q = project(view, T * p);
    if (!q) continue;
    c0 = std::min(c0, q->x());
    r0 = std::min(r0, q->y());
    c1 = std::max(c1, q->x());
    r1 = std::max(r1, q->y());
  }
  if (c1 < -0.5 || r1 < -0.5 || c0 > view.size_px[0] - 0.5 || r0 > view.size_px[1] - 0.5 || c0 > c1) return std::nullopt;
  return std::array<double, 4>{c0, r0, c1, r1};
}

/// The pixels within `margin_mm` (at the detector) of the footprint.
Mask neighbourhood(const CarmView& view, const std::array<double, 4>& box, double margin_mm) {
  Mask m(static_cast<std::size_t>(view.size_px[0]) * static_cast<std::size_t>(view.size_px[1]), 0);
  const double mc = margin_mm / view.pixel_mm.x(), mr = margin_mm / view.pixel_mm.y();
  const int c0 = std::max(0, static_cast<int>(std::floor(box[0] - mc))), c1 = std::min(view.size_px[0] - 1, static_cast<int>(std::ceil(box[2] + mc)));
  const int r0 = std::max(0, static_cast<int>(std::floor(box[1] - mr))), r1 = std::min(view.size_px[1] - 1, static_cast<int>(std::ceil(box[3] + mr)));
  for (int r = r0; r <= r1; ++r)
    for (int c = c0; c <= c1; ++c) m[static_cast<std::size_t>(r) * static_cast<std::size_t>(view.size_px[0]) + static_cast<std::size_t>(c)] = 1;
  return m;
}

struct LevelViews {
  std::vector<XrayView> views;
  std::vector<Radiograph> backgrounds;
  std::vector<Mask> masks;
};

}  // namespace

Result<ComponentRegistrationResult> register_component(const Component& component, std::span<const XrayView> views, std::span<const Radiograph> backgrounds,
                                                       const Rigid3& T_start, const ComponentRegistrationOptions& o) {
  const auto start_time = std::chrono::steady_clock::now();
  if (views.empty()) return fail(Errc::invalid_argument, "no views to register the component to");
  if (!backgrounds.empty() && backgrounds.size() != views.size())
    return fail(Errc::invalid_argument, fmt::format("{} backgrounds for {} views", backgrounds.size(), views.size()));
  if (!T_start.matrix().allFinite()) return fail(Errc::invalid_argument, "the component's starting pose holds NaN or Inf");
  bool seen = false;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const auto& v = views[i];
    if (auto ok = detail::check_image(v.view, v.image); !ok) return std::unexpected(ok.error());
    if (!backgrounds.empty())
      if (auto ok = detail::check_image(v.view, backgrounds[i], "background"); !ok) return std::unexpected(ok.error());
    seen = seen || footprint(component, v.view, T_start).has_value();
  }
  if (!seen) return fail(Errc::ill_conditioned, "the component projects onto no view at its starting pose: give a start that puts it in view");
  if (o.levels.empty() || std::any_of(o.levels.begin(), o.levels.end(), [](int f) { return f < 1; }))
    return fail(Errc::invalid_argument, "the pyramid's levels must be factors of 1 or more");
  if (!(o.search_mm > 0) || !(o.search_deg > 0) || !(o.narrowing >= 1) || o.evaluations_per_level < 10)
    return fail(Errc::invalid_argument, "the search ranges must be positive, the narrowing at least 1, and each level at least 10 evaluations");

  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : component.mesh.points) centre += p;
  centre /= static_cast<double>(component.mesh.points.size());
  double radius = 0;
  for (const auto& p : component.mesh.points) radius = std::max(radius, (p - centre).norm());

  LevelViews level_views;
  // Each level's images, and its neighbourhoods: the projection at the level's start, widened by
  // what its search may move a point (translation plus the rotation's sweep at the component's
  // radius, twice the spread), magnified onto the detector.
  const auto before = [&](std::size_t level, const Eigen::VectorXd& best, const Eigen::VectorXd& scale) {
    const int f = o.levels[level];
    level_views = {};
    const Rigid3 T = detail::pose_about(T_start, centre, best);
    const double reach_mm = 2 * (scale[3] * std::sqrt(3.0) + radius * scale[0] * std::numbers::pi / 180);
    for (std::size_t i = 0; i < views.size(); ++i) {
      const CarmView cv = downsampled(views[i].view, f);
      level_views.views.push_back({cv, downsample_image(views[i].image, f)});
      level_views.backgrounds.push_back(backgrounds.empty() ? Radiograph{cv.size_px[0], cv.size_px[1], std::vector<float>(level_views.views.back().image.values.size(), 0.0f)}
                                                            : downsample_image(backgrounds[i], f));
      const double magnification = (pixel_centre(cv, 0.5 * (cv.size_px[0] - 1), 0.5 * (cv.size_px[1] - 1)) - cv.source_mm).norm() /
                                   std::max(1.0, (T * centre - cv.source_mm).norm());
      const auto box = footprint(component, cv, T);
      level_views.masks.push_back(box ? neighbourhood(cv, *box, reach_mm * magnification) : Mask(level_views.views.back().image.values.size(), 0));
    }
  };
  const auto score_at = [&](const Rigid3& T, std::vector<double>* per_view) -> double {
    double sum = 0;
    int counted = 0;
    for (std::size_t i = 0; i < level_views.views.size(); ++i) {
      if (std::none_of(level_views.masks[i].begin(), level_views.masks[i].end(), [](unsigned char m) { return m != 0; })) continue;
      auto r = render_component(component, level_views.views[i].view, T);
      if (!r) return std::numeric_limits<double>::infinity();
      const auto& bg = level_views.backgrounds[i].values;
      for (std::size_t k = 0; k < r->values.size(); ++k) r->values[k] += bg[k];
      const auto s = detail::score(*r, level_views.views[i].image, o.metric, level_views.masks[i]);
      if (!s) return std::numeric_limits<double>::infinity();
      if (per_view) per_view->push_back(*s);
      sum += *s;
      ++counted;
    }
    return counted == 0 ? std::numeric_limits<double>::infinity() : -sum / counted;
  };
  const detail::LevelSearch search = detail::level_search(o);
  auto found = detail::coarse_to_fine([&](std::size_t, const Eigen::VectorXd& p) { return score_at(detail::pose_about(T_start, centre, p), nullptr); }, search,
                                      [&](const detail::RunDone& d) {
                                        if (o.progress) o.progress(detail::progress_of(d, o.levels, T_start, centre));
                                      },
                                      before);
  if (!found) return std::unexpected(found.error());
  ComponentRegistrationResult out;
  out.T_carm_component = detail::pose_about(T_start, centre, found->best);
  out.evaluations = found->evaluations;
  const double f = score_at(out.T_carm_component, &out.similarity_per_view);
  if (out.similarity_per_view.empty())
    return fail(Errc::ill_conditioned, "the component left every view during the search (or reached the source): give a start nearer the truth");
  out.similarity = std::isfinite(f) ? -f : 0.0;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return out;
}

}  // namespace ignav::xray

namespace ignav::xray {

namespace {

/// The volume's centroid and covariance (mm, mm^2) of a closed, outward mesh, from signed
/// tetrahedra on the origin: per tetrahedron, the integral of x x^T is V/20 (sum v v^T + s s^T).
std::pair<Eigen::Vector3d, Eigen::Matrix3d> volume_moments(const Mesh& m) {
  double volume = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d &a = m.points[t[0]], &b = m.points[t[1]], &c = m.points[t[2]];
    const double v = a.dot(b.cross(c)) / 6;
    const Eigen::Vector3d s = a + b + c;
    volume += v;
    first += v * s / 4;
    second += v / 20 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  const Eigen::Vector3d centroid = first / volume;
  return {centroid, second / volume - centroid * centroid.transpose()};
}

}  // namespace

Result<Rigid3> locate_component(const Component& component, std::span<const XrayView> views, std::span<const Radiograph> backgrounds) {
  if (views.empty()) return fail(Errc::invalid_argument, "no views to find the component in");
  if (!backgrounds.empty() && backgrounds.size() != views.size())
    return fail(Errc::invalid_argument, fmt::format("{} backgrounds for {} views", backgrounds.size(), views.size()));
  struct Seen {
    const CarmView* view;
    Eigen::Vector2d centre;
    Eigen::Matrix2d covariance;  // pixels^2
  };
  std::vector<Seen> seen;
  std::string cut;  // the views whose residual reaches the image's border: the component is not whole there
  for (std::size_t i = 0; i < views.size(); ++i) {
    const auto& v = views[i];
    if (auto ok = detail::check_image(v.view, v.image); !ok) return std::unexpected(ok.error());
    if (!backgrounds.empty())
      if (auto ok = detail::check_image(v.view, backgrounds[i], "background"); !ok) return std::unexpected(ok.error());
    const auto n = v.image.values.size();
    std::vector<float> residual(n);
    for (std::size_t k = 0; k < n; ++k) {
      residual[k] = v.image.values[k] - (backgrounds.empty() ? 0.0f : backgrounds[i].values[k]);
      if (!std::isfinite(residual[k])) residual[k] = 0.0f;
    }
    // The component's pixels: above the residual's median (scatter biases it) by three robust
    // deviations (the noise, and what the background's pose left) and by at least 0.15 (about a
    // millimetre of titanium).
    std::vector<float> sorted = residual;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2), sorted.end());
    const float median = sorted[n / 2];
    for (float& x : sorted) x = std::abs(x - median);
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2), sorted.end());
    const float threshold = median + std::max(0.15f, 3 * 1.4826f * sorted[n / 2]);
    // The component is the heaviest 8-connected blob above the threshold; noise that crosses it
    // here and there (behind thick tissue, where counts are few) makes small blobs of its own.
    const int W = v.view.size_px[0], H = v.view.size_px[1];
    std::vector<int> blob(n, -1);
    double mass = 0;
    bool touches = false;
    Eigen::Vector2d m1 = Eigen::Vector2d::Zero();
    Eigen::Matrix2d m2 = Eigen::Matrix2d::Zero();
    std::vector<std::size_t> stack;
    int blobs = 0;
    for (std::size_t seed = 0; seed < n; ++seed) {
      if (blob[seed] >= 0 || !(residual[seed] > threshold)) continue;
      double bm = 0;
      bool bt = false;
      Eigen::Vector2d b1 = Eigen::Vector2d::Zero();
      Eigen::Matrix2d b2 = Eigen::Matrix2d::Zero();
      stack.assign(1, seed);
      blob[seed] = blobs;
      while (!stack.empty()) {
        const std::size_t k = stack.back();
        stack.pop_back();
        const int c = static_cast<int>(k % static_cast<std::size_t>(W)), r = static_cast<int>(k / static_cast<std::size_t>(W));
        const Eigen::Vector2d q(c, r);
        bm += residual[k];
        b1 += residual[k] * q;
        b2 += residual[k] * q * q.transpose();
        bt = bt || c == 0 || r == 0 || c == W - 1 || r == H - 1;
        for (int dr = -1; dr <= 1; ++dr)
          for (int dc = -1; dc <= 1; ++dc) {
            const int cc = c + dc, rr = r + dr;
            if (cc < 0 || rr < 0 || cc >= W || rr >= H) continue;
            const std::size_t j = static_cast<std::size_t>(rr) * static_cast<std::size_t>(W) + static_cast<std::size_t>(cc);
            if (blob[j] < 0 && residual[j] > threshold) {
              blob[j] = blobs;
              stack.push_back(j);
            }
          }
      }
      ++blobs;
      if (bm > mass) {
        mass = bm;
        touches = bt;
        m1 = b1;
        m2 = b2;
      }
    }
    if (!(mass > 0)) continue;
    if (touches) {
      cut += (cut.empty() ? "'" : ", '") + v.view.name + "'";
      continue;
    }
    const Eigen::Vector2d centre = m1 / mass;
    seen.push_back({&v.view, centre, m2 / mass - centre * centre.transpose()});
  }
  if (seen.size() < 2)
    return fail(Errc::ill_conditioned, fmt::format("the component shows whole in {} view(s){}: locating it needs two; give a start", seen.size(),
                                                   cut.empty() ? "" : fmt::format(" (it leaves the image in {})", cut)));
  // The centroid: the point nearest every view's ray through its residual's centre.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& s : seen) {
    const Eigen::Vector3d d = (pixel_centre(*s.view, s.centre.x(), s.centre.y()) - s.view->source_mm).normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * s.view->source_mm;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> rays(A);
  if (!(rays.eigenvalues()(0) > 1e-6 * rays.eigenvalues()(2))) return fail(Errc::ill_conditioned, "the views that show the component look along one line");
  const Eigen::Vector3d centroid = A.ldlt().solve(b);
  // The 3D covariance S from each view's: C_i = P_i S P_i^T, P_i its local projection at the
  // centroid (detector axes, magnified, in pixels); six unknowns, three equations a view.
  Eigen::MatrixXd M(3 * static_cast<Eigen::Index>(seen.size()), 6);
  Eigen::VectorXd y(3 * static_cast<Eigen::Index>(seen.size()));
  const std::array<std::pair<int, int>, 6> entries{{{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}}};
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const CarmView& v = *seen[i].view;
    const Eigen::Vector3d n = detector_normal(v);
    const double magnification = n.dot(v.detector_origin_mm - v.source_mm) / n.dot(centroid - v.source_mm);
    Eigen::Matrix<double, 2, 3> P;
    P.row(0) = v.detector_u.transpose() * magnification / v.pixel_mm.x();
    P.row(1) = v.detector_v.transpose() * magnification / v.pixel_mm.y();
    const std::array<std::pair<int, int>, 3> rows{{{0, 0}, {1, 1}, {0, 1}}};
    for (std::size_t r = 0; r < 3; ++r) {
      const auto [a, c] = rows[r];
      const auto row = static_cast<Eigen::Index>(3 * i + r);
      for (std::size_t e = 0; e < 6; ++e) {
        const auto [j, k] = entries[e];
        M(row, static_cast<Eigen::Index>(e)) = j == k ? P(a, j) * P(c, k) : P(a, j) * P(c, k) + P(a, k) * P(c, j);
      }
      y(row) = seen[i].covariance(a, c);
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
  if (!(svd.singularValues()(5) > 1e-3 * svd.singularValues()(0)))
    return fail(Errc::ill_conditioned, "the views do not determine the component's orientation (two views about one axis?): add an oblique view or give a start");
  const Eigen::VectorXd s = svd.solve(y);
  Eigen::Matrix3d S;
  S << s(0), s(3), s(4), s(3), s(1), s(5), s(4), s(5), s(2);
  const auto [body_centroid, body_covariance] = volume_moments(component.mesh);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> seen_axes(S), body_axes(body_covariance);
  const Eigen::Vector3d ev = body_axes.eigenvalues();
  if (!(ev(1) - ev(0) > 0.05 * ev(2)) || !(ev(2) - ev(1) > 0.05 * ev(2)))
    return fail(Errc::ill_conditioned, "the component's own axes are not distinct (it looks alike turned): give a start");
  // The four rotations that take the mesh's axes onto the seen ones; the best by GC.
  std::optional<Rigid3> best;
  double best_score = -std::numeric_limits<double>::infinity();
  for (int signs = 0; signs < 4; ++signs) {
    const Eigen::Vector3d d((signs & 1) ? -1.0 : 1.0, (signs & 2) ? -1.0 : 1.0, 1.0);
    Eigen::Matrix3d R = seen_axes.eigenvectors() * d.asDiagonal() * body_axes.eigenvectors().transpose();
    if (R.determinant() < 0) R = seen_axes.eigenvectors() * Eigen::Vector3d(d.x(), d.y(), -1.0).asDiagonal() * body_axes.eigenvectors().transpose();
    Rigid3 T = Rigid3::Identity();
    T.linear() = R;
    T.translation() = centroid - R * body_centroid;
    double score = 0;
    for (std::size_t i = 0; i < views.size(); ++i) {
      auto r = render_component(component, views[i].view, T);
      if (!r) {
        score = -std::numeric_limits<double>::infinity();
        break;
      }
      const auto box = footprint(component, views[i].view, T);
      if (!box) continue;
      if (!backgrounds.empty())
        for (std::size_t k = 0; k < r->values.size(); ++k) r->values[k] += backgrounds[i].values[k];
      auto g = gradient_correlation(*r, views[i].image, neighbourhood(views[i].view, *box, 10.0));
      if (g) score += *g;
    }
    if (score > best_score) {
      best_score = score;
      best = T;
    }
  }
  if (!best) return fail(Errc::ill_conditioned, "no orientation of the component renders in the views: give a start");
  return *best;
}

}  // namespace ignav::xray
