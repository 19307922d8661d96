// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/registration/paired_point.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>

namespace ignav::registration {
namespace {

struct Moments {
  Eigen::Vector3d centroid;
  Eigen::Vector3d values;  ///< largest first (mean squared distance along each principal axis)
  Eigen::Matrix3d axes;    ///< columns, matching values
};

Moments moments_of(std::span<const Eigen::Vector3d> p) {
  Moments m;
  m.centroid = Eigen::Vector3d::Zero();
  for (const auto& x : p) m.centroid += x / static_cast<double>(p.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& x : p) C += (x - m.centroid) * (x - m.centroid).transpose() / static_cast<double>(p.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  for (int k = 0; k < 3; ++k) {
    m.values(k) = std::max(0.0, eig.eigenvalues()(2 - k));
    m.axes.col(k) = eig.eigenvectors().col(2 - k);
  }
  return m;
}

Result<void> check(std::span<const Eigen::Vector3d> points, std::string_view which) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) return fail(Errc::invalid_argument, fmt::format("{} point {} is NaN or Inf", which, i));
  }
  return {};
}

}  // namespace

/// Weighted Arun/Horn/Umeyama solve (weights already validated, sizes equal, N >= 3).
Rigid3 fit_rigid(std::span<const Eigen::Vector3d> fixed, std::span<const Eigen::Vector3d> moving, std::span<const double> w) {
  // The points as 3 x N matrices (Vector3d is three packed doubles), so that the sums vectorise.
  const auto n = static_cast<Eigen::Index>(fixed.size());
  const Eigen::Map<const Eigen::Matrix3Xd> F(fixed.data()->data(), 3, n), M(moving.data()->data(), 3, n);
  Eigen::Vector3d cf, cm;
  Eigen::Matrix3d H;
  if (w.empty()) {
    cf = F.rowwise().mean();
    cm = M.rowwise().mean();
    H = (M.colwise() - cm) * (F.colwise() - cf).transpose();
  } else {
    const Eigen::Map<const Eigen::VectorXd> W(w.data(), n);
    const double total = W.sum();
    cf = F * W / total;
    cm = M * W / total;
    H = (M.colwise() - cm) * W.asDiagonal() * (F.colwise() - cf).transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;  // never a reflection
  Rigid3 T = Rigid3::Identity();
  T.linear() = svd.matrixV() * D * svd.matrixU().transpose();
  T.translation() = cf - T.linear() * cm;
  return T;
}

Result<PairedPointRegistration> register_paired_points(std::span<const Eigen::Vector3d> fixed, std::span<const Eigen::Vector3d> moving,
                                                       std::span<const double> weights) {
  if (fixed.size() != moving.size()) {
    return fail(Errc::invalid_argument, fmt::format("{} fixed points but {} moving points; they must pair up", fixed.size(), moving.size()));
  }
  if (fixed.size() < 3) return fail(Errc::invalid_argument, fmt::format("paired-point registration needs at least 3 pairs, got {}", fixed.size()));
  if (auto ok = check(fixed, "fixed"); !ok) return std::unexpected(ok.error());
  if (auto ok = check(moving, "moving"); !ok) return std::unexpected(ok.error());
  if (!weights.empty()) {
    if (weights.size() != fixed.size()) {
      return fail(Errc::invalid_argument, fmt::format("{} weights for {} pairs", weights.size(), fixed.size()));
    }
    double sum = 0;
    for (std::size_t i = 0; i < weights.size(); ++i) {
      if (!(weights[i] >= 0) || !std::isfinite(weights[i])) {
        return fail(Errc::invalid_argument, fmt::format("weight {} is {}; weights must be finite and >= 0", i, weights[i]));
      }
      sum += weights[i];
    }
    if (!(sum > 0)) return fail(Errc::invalid_argument, "the weights sum to zero");
  }
  const Moments mf = moments_of(fixed), mm = moments_of(moving);
  // A rotation needs points off a line: the second principal moment must not vanish against the first.
  for (const auto* m : {&mf, &mm}) {
    const bool coincident = m->values(0) < 1e-12;
    if (coincident || m->values(1) < 1e-8 * m->values(0)) {
      return fail(Errc::ill_conditioned,
                  fmt::format("the {} points are {}: a rotation about their line is not determined; use fiducials that are not "
                              "in a line",
                              m == &mf ? "fixed" : "moving", coincident ? "all at one place" : "collinear"));
    }
  }
  PairedPointRegistration out;
  out.T_fixed_moving = fit_rigid(fixed, moving, weights);
  const std::size_t n = fixed.size();
  double sum_sq = 0, sum_w = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = (out.T_fixed_moving * moving[i] - fixed[i]).norm();
    out.residuals_mm.push_back(r);
    const double wi = weights.empty() ? 1.0 : weights[i];
    sum_sq += wi * r * r;
    sum_w += wi;
  }
  out.fre_mm = std::sqrt(sum_sq / sum_w);
  out.principal_moments_mm2 = mf.values;
  if (n >= 4) {
    std::vector<Eigen::Vector3d> f, m;
    std::vector<double> w;
    for (std::size_t i = 0; i < n; ++i) {
      f.clear();
      m.clear();
      w.clear();
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        f.push_back(fixed[j]);
        m.push_back(moving[j]);
        if (!weights.empty()) w.push_back(weights[j]);
      }
      const Moments rest = moments_of(f);
      if (rest.values(1) < 1e-8 * rest.values(0)) {
        out.leave_one_out_mm.push_back(std::numeric_limits<double>::quiet_NaN());  // the others alone are collinear
        continue;
      }
      out.leave_one_out_mm.push_back((fit_rigid(f, m, w) * moving[i] - fixed[i]).norm());
    }
    out.fle_estimate_mm = std::sqrt(out.fre_mm * out.fre_mm / (1.0 - 2.0 / static_cast<double>(n)));
  } else {
    out.warnings.push_back("3 fiducials: the registration fits them whatever their error, so FRE says nothing about FLE; use 4 or more");
  }
  if (mf.values(1) < 0.01 * mf.values(0)) {
    out.warnings.push_back(fmt::format("the fiducials are nearly collinear (principal moments {:.1f}, {:.2f}, {:.2f} mm^2): the "
                                       "rotation about their line is weak and targets away from it will be off",
                                       mf.values(0), mf.values(1), mf.values(2)));
  }
  return out;
}

Result<std::vector<double>> predict_tre_mm(std::span<const Eigen::Vector3d> fixed, std::span<const Eigen::Vector3d> targets, double fle_mm) {
  if (fixed.size() < 3) return fail(Errc::invalid_argument, fmt::format("TRE prediction needs at least 3 fiducials, got {}", fixed.size()));
  if (!(fle_mm >= 0) || !std::isfinite(fle_mm)) return fail(Errc::invalid_argument, fmt::format("FLE {} mm must be finite and >= 0", fle_mm));
  if (auto ok = check(fixed, "fiducial"); !ok) return std::unexpected(ok.error());
  if (auto ok = check(targets, "target"); !ok) return std::unexpected(ok.error());
  const Moments m = moments_of(fixed);
  // f_k^2: mean squared distance of the fiducials from principal axis k = sum of the other two moments.
  const Eigen::Vector3d f2(m.values(1) + m.values(2), m.values(0) + m.values(2), m.values(0) + m.values(1));
  if (!(f2.minCoeff() > 0)) return fail(Errc::ill_conditioned, "the fiducials are collinear: TRE is unbounded off their line");
  const double n = static_cast<double>(fixed.size());
  std::vector<double> out;
  for (const auto& target : targets) {
    const Eigen::Vector3d r = target - m.centroid;
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
      const double along = r.dot(m.axes.col(k));
      sum += (r.squaredNorm() - along * along) / f2(k);
    }
    out.push_back(std::sqrt(fle_mm * fle_mm / n * (1.0 + sum / 3.0)));
  }
  return out;
}

}  // namespace ignav::registration
