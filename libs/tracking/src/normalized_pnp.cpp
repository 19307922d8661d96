// SPDX-License-Identifier: BSD-3-Clause
#include "normalized_pnp.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

namespace ignav::tracking::detail {
namespace {

/// Sum of squared residuals, and the normal equations J^T J and J^T r (6 parameters: the
/// rotation's left perturbation, then the translation). False when a point is not in front.
bool normal_equations(const Rigid3& T, std::span<const Eigen::Vector3d> object, std::span<const Eigen::Vector2d> normalized,
                      Eigen::Matrix<double, 6, 6>& JtJ, Eigen::Matrix<double, 6, 1>& Jtr, double& cost) {
  JtJ.setZero();
  Jtr.setZero();
  cost = 0;
  for (std::size_t i = 0; i < object.size(); ++i) {
    const Eigen::Vector3d q = T * object[i];
    if (!(q.z() > 1e-9)) return false;
    const double iz = 1.0 / q.z();
    const double u = q.x() * iz, v = q.y() * iz;
    const Eigen::Vector2d r(u - normalized[i].x(), v - normalized[i].y());
    cost += r.squaredNorm();
    // d(u, v)/dq, then dq/d(omega, t) = [-hat(q), I].
    Eigen::Matrix<double, 2, 3> dp;
    dp << iz, 0, -u * iz, 0, iz, -v * iz;
    Eigen::Matrix<double, 2, 6> J;
    J.leftCols<3>() = -dp * hat(q);
    J.rightCols<3>() = dp;
    JtJ.noalias() += J.transpose() * J;
    Jtr.noalias() += J.transpose() * r;
  }
  return true;
}

double cost_of(const Rigid3& T, std::span<const Eigen::Vector3d> object, std::span<const Eigen::Vector2d> normalized) {
  double cost = 0;
  for (std::size_t i = 0; i < object.size(); ++i) {
    const Eigen::Vector3d q = T * object[i];
    if (!(q.z() > 1e-9)) return std::numeric_limits<double>::infinity();
    cost += (Eigen::Vector2d(q.x() / q.z(), q.y() / q.z()) - normalized[i]).squaredNorm();
  }
  return cost;
}

}  // namespace

double normalized_rms(const Rigid3& T_camera_object, std::span<const Eigen::Vector3d> object, std::span<const Eigen::Vector2d> normalized) {
  if (object.empty()) return std::numeric_limits<double>::infinity();
  return std::sqrt(cost_of(T_camera_object, object, normalized) / static_cast<double>(object.size()));
}

NormalizedPose refine_normalized(const Rigid3& start, std::span<const Eigen::Vector3d> object, std::span<const Eigen::Vector2d> normalized) {
  NormalizedPose out{start, normalized_rms(start, object, normalized), 0};
  if (object.size() < 3 || !std::isfinite(out.rms)) return out;
  Rigid3 T = start;
  double lambda = 1e-3;
  Eigen::Matrix<double, 6, 6> JtJ;
  Eigen::Matrix<double, 6, 1> Jtr;
  double cost = 0;
  if (!normal_equations(T, object, normalized, JtJ, Jtr, cost)) return out;
  for (int it = 0; it < 30; ++it) {
    out.iterations = it + 1;
    Eigen::Matrix<double, 6, 6> A = JtJ;
    A.diagonal() *= 1.0 + lambda;
    const Eigen::Matrix<double, 6, 1> step = -A.ldlt().solve(Jtr);
    if (!step.allFinite()) break;
    Rigid3 next = Rigid3::Identity();
    next.linear() = so3_exp(step.head<3>()) * T.linear();
    next.translation() = so3_exp(step.head<3>()) * T.translation() + step.tail<3>();
    const double next_cost = cost_of(next, object, normalized);
    if (next_cost < cost) {
      T = next;
      lambda = std::max(lambda / 10, 1e-9);
      // Converged when the step is below 1e-9 (radians, and relative to the distance) or the cost
      // no longer falls by a part in 1e12: at 1e-3 normalised residuals, far below a micrometre.
      const bool small = step.norm() < 1e-9 * (1.0 + T.translation().norm()) || cost - next_cost < 1e-12 * cost;
      if (!normal_equations(T, object, normalized, JtJ, Jtr, cost) || small) break;
    } else {
      lambda *= 10;
      if (lambda > 1e4) break;  // at a minimum: even short steps do not lower the cost
    }
  }
  out.T_camera_object = T;
  out.rms = normalized_rms(T, object, normalized);
  return out;
}

}  // namespace ignav::tracking::detail
