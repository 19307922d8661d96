// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/calibration/pivot.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

namespace ignav::calibration {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

Result<void> check_poses(std::span<const Rigid3> poses, std::size_t min_poses, std::string_view what) {
  if (poses.size() < min_poses) {
    return fail(Errc::invalid_argument, fmt::format("{} needs at least {} poses, got {}", what, min_poses, poses.size()));
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!poses[i].matrix().allFinite()) return fail(Errc::invalid_argument, fmt::format("pose {} is NaN or Inf", i));
    if (!is_rigid(poses[i].matrix(), 1e-4)) {
      return fail(Errc::invalid_argument, fmt::format("pose {} is not a rigid transform (rotation not orthonormal)", i));
    }
  }
  return {};
}

struct Solution {
  Eigen::Vector3d tip;
  Eigen::Vector3d pivot;
  double condition;
};

/// [R_i | -I][tip; pivot] = -t_i over the chosen poses, by SVD.
Solution solve_stacked(std::span<const Rigid3> poses, const std::vector<std::size_t>& which) {
  Eigen::MatrixXd A(3 * which.size(), 6);
  Eigen::VectorXd b(3 * which.size());
  for (std::size_t k = 0; k < which.size(); ++k) {
    const Rigid3& T = poses[which[k]];
    const auto r = static_cast<Eigen::Index>(3 * k);
    A.block<3, 3>(r, 0) = T.linear();
    A.block<3, 3>(r, 3) = -Eigen::Matrix3d::Identity();
    b.segment<3>(r) = -T.translation();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd x = svd.solve(b);
  const auto& s = svd.singularValues();
  return {x.head<3>(), x.tail<3>(), s(s.size() - 1) > 0 ? s(0) / s(s.size() - 1) : std::numeric_limits<double>::infinity()};
}

double residual(const Rigid3& T, const Eigen::Vector3d& tip, const Eigen::Vector3d& pivot) { return (T * tip - pivot).norm(); }

/// The extent (deg) of the rotations about their second most rotated axis: the rotation vectors
/// relative to the mean rotation, projected on their principal axes, the range along the second.
/// Turning about one axis alone (a spin about the shaft, or a tilt in one plane only) leaves a
/// component of the tip undetermined; this is the number that says whether two axes were covered.
double second_axis_span_deg(std::span<const Rigid3> poses) {
  std::vector<Eigen::Matrix3d> rotations;
  for (const auto& T : poses) rotations.push_back(T.linear());
  const auto mean = mean_rotation(rotations);
  if (!mean) return 0.0;
  std::vector<Eigen::Vector3d> w;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& R : rotations) {
    w.push_back(so3_log(mean->R.transpose() * R));
    centre += w.back() / static_cast<double>(rotations.size());
  }
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& v : w) scatter += (v - centre) * (v - centre).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  const Eigen::Vector3d axis = eig.eigenvectors().col(1);  // ascending: col 2 the widest, col 1 the second
  double lo = 1e9, hi = -1e9;
  for (const auto& v : w) {
    lo = std::min(lo, v.dot(axis));
    hi = std::max(hi, v.dot(axis));
  }
  return (hi - lo) * kDeg;
}

}  // namespace

double rotation_span_deg(std::span<const Rigid3> poses) {
  std::vector<std::size_t> pick;
  const std::size_t n = poses.size();
  const std::size_t m = std::min<std::size_t>(n, 400);
  for (std::size_t k = 0; k < m; ++k) pick.push_back(m == n ? k : k * (n - 1) / (m - 1));
  double span = 0;
  for (std::size_t a = 0; a < pick.size(); ++a) {
    for (std::size_t b = a + 1; b < pick.size(); ++b) span = std::max(span, rotation_angle_rad(poses[pick[a]], poses[pick[b]]));
  }
  return span * kDeg;
}

Result<PivotCalibration> calibrate_pivot(std::span<const Rigid3> poses, const PivotOptions& options) {
  if (auto ok = check_poses(poses, std::max<std::size_t>(options.min_poses, 3), "pivot calibration"); !ok) {
    return std::unexpected(ok.error());
  }
  if (!(options.inlier_threshold_mm > 0) || options.ransac_iterations < 1) {
    return fail(Errc::invalid_argument, fmt::format("RANSAC threshold {} mm and iterations {} must be positive",
                                                    options.inlier_threshold_mm, options.ransac_iterations));
  }
  PivotCalibration out;
  out.rotation_span_deg = second_axis_span_deg(poses);
  if (out.rotation_span_deg < options.min_rotation_span_deg) {
    return fail(Errc::ill_conditioned,
                fmt::format("the poses span {:.1f} degrees of rotation about their second axis (largest span {:.1f}); pivot "
                            "calibration needs at least {:.1f} about two axes: tilt the tool further about its tip, both "
                            "forwards-backwards and left-right",
                            out.rotation_span_deg, rotation_span_deg(poses), options.min_rotation_span_deg));
  }
  std::vector<std::size_t> all(poses.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  Solution s{};
  std::vector<std::size_t> chosen = all;
  switch (options.method) {
    case PivotMethod::least_squares:
      s = solve_stacked(poses, all);
      break;
    case PivotMethod::sphere: {
      // |t|^2 = 2 c.t + (r^2 - |c|^2): linear in (c, k).
      Eigen::MatrixXd A(static_cast<Eigen::Index>(poses.size()), 4);
      Eigen::VectorXd b(static_cast<Eigen::Index>(poses.size()));
      for (std::size_t i = 0; i < poses.size(); ++i) {
        const Eigen::Vector3d t = poses[i].translation();
        A.row(static_cast<Eigen::Index>(i)) << 2 * t.x(), 2 * t.y(), 2 * t.z(), 1.0;
        b(static_cast<Eigen::Index>(i)) = t.squaredNorm();
      }
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
      const Eigen::Vector4d x = svd.solve(b);
      s.pivot = x.head<3>();
      s.tip = Eigen::Vector3d::Zero();
      for (const Rigid3& T : poses) s.tip += T.linear().transpose() * (s.pivot - T.translation());
      s.tip /= static_cast<double>(poses.size());
      const auto& sv = svd.singularValues();
      s.condition = sv(3) > 0 ? sv(0) / sv(3) : std::numeric_limits<double>::infinity();
      break;
    }
    case PivotMethod::ransac: {
      std::mt19937 rng(options.seed);
      std::uniform_int_distribution<std::size_t> pick(0, poses.size() - 1);
      std::vector<std::size_t> best;
      for (int it = 0; it < options.ransac_iterations; ++it) {
        std::vector<std::size_t> sample;
        while (sample.size() < 3) {
          const std::size_t k = pick(rng);
          if (std::find(sample.begin(), sample.end(), k) == sample.end()) sample.push_back(k);
        }
        const Solution trial = solve_stacked(poses, sample);
        if (!trial.tip.allFinite() || trial.condition > 1e8) continue;
        std::vector<std::size_t> inliers;
        for (std::size_t i = 0; i < poses.size(); ++i) {
          if (residual(poses[i], trial.tip, trial.pivot) < options.inlier_threshold_mm) inliers.push_back(i);
        }
        if (inliers.size() > best.size()) best = std::move(inliers);
      }
      if (best.size() < std::max<std::size_t>(options.min_poses, 3)) {
        return fail(Errc::ill_conditioned, fmt::format("RANSAC found at most {} of {} poses agreeing within {} mm; at least {} are "
                                                       "needed (is the tip in one divot?)",
                                                       best.size(), poses.size(), options.inlier_threshold_mm,
                                                       options.min_poses));
      }
      // Refit on the consensus, then take every pose that agrees with the refit.
      s = solve_stacked(poses, best);
      chosen.clear();
      for (std::size_t i = 0; i < poses.size(); ++i) {
        if (residual(poses[i], s.tip, s.pivot) < options.inlier_threshold_mm) chosen.push_back(i);
      }
      if (chosen.size() >= 3) s = solve_stacked(poses, chosen);
      std::vector<Rigid3> inlier_poses;
      for (std::size_t i : chosen) inlier_poses.push_back(poses[i]);
      out.rotation_span_deg = second_axis_span_deg(inlier_poses);
      if (out.rotation_span_deg < options.min_rotation_span_deg) {
        return fail(Errc::ill_conditioned, fmt::format("the {} agreeing poses span {:.1f} degrees; at least {:.1f} are needed",
                                                       chosen.size(), out.rotation_span_deg, options.min_rotation_span_deg));
      }
      break;
    }
  }
  if (!s.tip.allFinite() || !s.pivot.allFinite()) return fail(Errc::ill_conditioned, "the pivot system has no finite solution");
  out.p_tool_tip = s.tip;
  out.p_tracker_pivot = s.pivot;
  out.condition = s.condition;
  out.used.assign(poses.size(), false);
  for (std::size_t i : chosen) out.used[i] = true;
  double sum = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    out.residuals_mm.push_back(residual(poses[i], s.tip, s.pivot));
    if (out.used[i]) sum += out.residuals_mm.back() * out.residuals_mm.back();
  }
  out.poses_used = chosen.size();
  out.rms_mm = std::sqrt(sum / static_cast<double>(chosen.size()));
  return out;
}

Result<AxisCalibration> calibrate_axis(std::span<const Rigid3> poses, const AxisOptions& options) {
  if (auto ok = check_poses(poses, std::max<std::size_t>(options.min_poses, 3), "axis calibration"); !ok) return std::unexpected(ok.error());
  AxisCalibration out;
  out.rotation_span_deg = rotation_span_deg(poses);
  if (out.rotation_span_deg < options.min_rotation_span_deg) {
    return fail(Errc::ill_conditioned, fmt::format("the poses span {:.1f} degrees of spin; axis calibration needs at least {:.1f}",
                                                   out.rotation_span_deg, options.min_rotation_span_deg));
  }
  // Each pose's rotation relative to the first is a turn about the axis, in the tool frame. Sum
  // the axes (sign-aligned to the largest turn) weighted by how far each turned.
  const Eigen::Matrix3d R0 = poses[0].linear();
  std::size_t reference = 0;
  double largest = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const double a = rotation_angle_rad(Eigen::Matrix3d(R0.transpose() * poses[i].linear()));
    if (a > largest) {
      largest = a;
      reference = i;
    }
  }
  const Eigen::Vector3d w_ref = so3_log(R0.transpose() * poses[reference].linear());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 1; i < poses.size(); ++i) {
    Eigen::Vector3d w = so3_log(R0.transpose() * poses[i].linear());
    if (w.dot(w_ref) < 0) w = -w;
    sum += w;  // |w| is the turn: larger turns weigh more
  }
  Eigen::Vector3d a = sum.normalized();
  if (a.z() < 0) a = -a;
  out.direction_tool = a;
  double axis_sq = 0;
  std::size_t axis_n = 0;
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Eigen::Vector3d w = so3_log(R0.transpose() * poses[i].linear());
    if (w.norm() < 5.0 / kDeg) continue;  // too small a turn to say where its axis points
    const double angle = std::acos(std::clamp(std::abs(w.normalized().dot(a)), 0.0, 1.0));
    axis_sq += angle * angle;
    ++axis_n;
  }
  out.rms_axis_deg = axis_n ? std::sqrt(axis_sq / static_cast<double>(axis_n)) * kDeg : 0.0;
  // Points of the axis do not move: [R_i | -I][q; c] = -t_i, with the line's direction free.
  // Minimum-norm SVD solution, then slid along the line to the point nearest the tool origin.
  std::vector<std::size_t> all(poses.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  Eigen::MatrixXd A(3 * poses.size(), 6);
  Eigen::VectorXd b(3 * poses.size());
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const auto r = static_cast<Eigen::Index>(3 * k);
    A.block<3, 3>(r, 0) = poses[k].linear();
    A.block<3, 3>(r, 3) = -Eigen::Matrix3d::Identity();
    b.segment<3>(r) = -poses[k].translation();
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU | Eigen::ComputeThinV);
  svd.setThreshold(1e-6);
  const Eigen::VectorXd x = svd.solve(b);
  Eigen::Vector3d q = x.head<3>();
  Eigen::Vector3d c = x.tail<3>();
  const double along = q.dot(a);
  q -= along * a;
  c -= along * (R0 * a);
  out.point_tool = q;
  double sq = 0;
  for (const Rigid3& T : poses) sq += (T * q - c).squaredNorm();
  out.rms_mm = std::sqrt(sq / static_cast<double>(poses.size()));
  out.poses_used = poses.size();
  return out;
}

}  // namespace ignav::calibration
