// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/rigid.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/SVD>
#include <fmt/format.h>

namespace ignav {

bool is_rotation(const Eigen::Matrix3d& R, double tol) {
  if (!R.allFinite()) return false;
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthogonality <= tol && std::abs(R.determinant() - 1.0) <= 3.0 * tol;
}

bool is_rigid(const Eigen::Matrix4d& T, double tol) {
  if (!T.allFinite()) return false;
  const Eigen::RowVector4d last(0, 0, 0, 1);
  return (T.row(3) - last).cwiseAbs().maxCoeff() <= tol && is_rotation(T.topLeftCorner<3, 3>(), tol);
}

Eigen::Matrix3d orthonormalize(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Result<Rigid3> to_rigid(const Eigen::Matrix4d& T, double tol) {
  if (!T.allFinite()) return fail(Errc::invalid_argument, "transform holds NaN or Inf");
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double last_row = (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  if (orthogonality > tol || R.determinant() < 0 || last_row > tol) {
    return fail(Errc::invalid_argument,
                fmt::format("transform is not rigid: max |R^T R - I| = {:.3g}, det(R) = {:.6g}, "
                            "max |last row - (0 0 0 1)| = {:.3g} (tolerance {:.3g})",
                            orthogonality, R.determinant(), last_row, tol));
  }
  Rigid3 out = Rigid3::Identity();
  out.linear() = orthonormalize(R);
  out.translation() = T.topRightCorner<3, 1>();
  return out;
}

Rigid3 compose(const Rigid3& T_a_b, const Rigid3& T_b_c) { return T_a_b * T_b_c; }

Rigid3 invert(const Rigid3& T_a_b) {
  Rigid3 T_b_a = Rigid3::Identity();
  T_b_a.linear() = T_a_b.linear().transpose();
  T_b_a.translation() = -(T_b_a.linear() * T_a_b.translation());
  return T_b_a;
}

double translation_distance_mm(const Rigid3& T_1, const Rigid3& T_2) {
  return (T_1.translation() - T_2.translation()).norm();
}

double rotation_angle_rad(const Eigen::Matrix3d& R) { return so3_log(R).norm(); }

double rotation_angle_rad(const Rigid3& T_1, const Rigid3& T_2) {
  return rotation_angle_rad(Eigen::Matrix3d(T_1.linear().transpose() * T_2.linear()));
}

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return W;
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& omega_rad) {
  // Through the unit quaternion (cos(t/2), sin(t/2)/t * omega): exact unit norm at every angle.
  const double theta = omega_rad.norm();
  const double half = 0.5 * theta;
  const double sinc_half = theta < 1e-6 ? 0.5 - theta * theta / 48.0 : std::sin(half) / theta;
  Eigen::Quaterniond q(std::cos(half), sinc_half * omega_rad.x(), sinc_half * omega_rad.y(),
                       sinc_half * omega_rad.z());
  return q.normalized().toRotationMatrix();
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);  // Eigen uses Shepperd's method: stable near pi
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double n = q.vec().norm();
  if (n < 1e-8) {
    // theta = 2 atan2(n, w) ~ 2 n / w (1 - n^2 / (3 w^2)); the direction is q.vec.
    return (2.0 / q.w()) * (1.0 - n * n / (3.0 * q.w() * q.w())) * q.vec();
  }
  const double theta = 2.0 * std::atan2(n, q.w());
  return (theta / n) * q.vec();
}

namespace {
// Coefficients of V = I + a W + b W^2 (the SE(3) left Jacobian of SO(3)).
void left_jacobian_coefficients(double theta, double& a, double& b) {
  if (theta < 1e-4) {
    const double t2 = theta * theta;
    a = 0.5 - t2 / 24.0;
    b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    a = (1.0 - std::cos(theta)) / (theta * theta);
    b = (theta - std::sin(theta)) / (theta * theta * theta);
  }
}
}  // namespace

Rigid3 se3_exp(const Vector6d& xi) {
  const Eigen::Vector3d v = xi.head<3>();
  const Eigen::Vector3d omega = xi.tail<3>();
  double a = 0, b = 0;
  left_jacobian_coefficients(omega.norm(), a, b);
  const Eigen::Matrix3d W = hat(omega);
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(omega);
  T.translation() = (Eigen::Matrix3d::Identity() + a * W + b * W * W) * v;
  return T;
}

Vector6d se3_log(const Rigid3& T) {
  const Eigen::Vector3d omega = so3_log(T.linear());
  const double theta = omega.norm();
  const Eigen::Matrix3d W = hat(omega);
  // V^-1 = I - W/2 + c W^2 with c = (1 - theta sin(theta) / (2 (1 - cos(theta)))) / theta^2.
  double c = 0;
  if (theta < 1e-4) {
    c = 1.0 / 12.0 + theta * theta / 720.0;
  } else {
    c = (1.0 - theta * std::sin(theta) / (2.0 * (1.0 - std::cos(theta)))) / (theta * theta);
  }
  const Eigen::Matrix3d V_inv = Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
  Vector6d xi;
  xi.head<3>() = V_inv * T.translation();
  xi.tail<3>() = omega;
  return xi;
}

Eigen::Quaterniond quaternion_from_rotation(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  return q;
}

Result<Eigen::Matrix3d> rotation_from_quaternion(const Eigen::Quaterniond& q) {
  const double n = q.norm();
  if (!std::isfinite(n) || n < 1e-12) {
    return fail(Errc::invalid_argument,
                fmt::format("quaternion ({}, {}, {}, {}) has norm {:.3g}; a rotation needs a non-zero, "
                            "finite quaternion",
                            q.w(), q.x(), q.y(), q.z(), n));
  }
  return q.normalized().toRotationMatrix();
}

AxisAngle axis_angle_from_rotation(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d omega = so3_log(R);
  const double theta = omega.norm();
  if (theta < 1e-15) return {};
  return AxisAngle{omega / theta, theta};
}

Result<Eigen::Matrix3d> rotation_from_axis_angle(const Eigen::Vector3d& axis, double angle_rad) {
  const double n = axis.norm();
  if (!std::isfinite(n) || !std::isfinite(angle_rad) || n < 1e-12) {
    return fail(Errc::invalid_argument,
                fmt::format("axis ({}, {}, {}) with angle {} rad: the axis must be non-zero and finite",
                            axis.x(), axis.y(), axis.z(), angle_rad));
  }
  return so3_exp(axis / n * angle_rad);
}

Result<RotationMean> mean_rotation(std::span<const Eigen::Matrix3d> rotations,
                                   std::span<const double> weights) {
  if (rotations.empty()) return fail(Errc::invalid_argument, "mean of rotations needs at least one rotation, got 0");
  if (!weights.empty() && weights.size() != rotations.size()) {
    return fail(Errc::invalid_argument, fmt::format("{} weights given for {} rotations", weights.size(),
                                                    rotations.size()));
  }
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  double total = 0.0;
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    if (!std::isfinite(w) || w < 0) {
      return fail(Errc::invalid_argument, fmt::format("weight {} is {}; weights must be finite and >= 0", i, w));
    }
    if (!rotations[i].allFinite()) {
      return fail(Errc::invalid_argument, fmt::format("rotation {} holds NaN or Inf", i));
    }
    M += w * rotations[i];
    total += w;
  }
  if (total <= 0) return fail(Errc::invalid_argument, "all weights are zero");
  M /= total;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M);
  const double smallest = svd.singularValues()(2);
  // The projection is unique while the sum keeps rank >= 2 with a well-defined sign; below 1e-9 the
  // rotations cancel out (e.g. two half turns in opposite senses) and no mean is defined.
  if (svd.singularValues()(1) < 1e-9) {
    return fail(Errc::ill_conditioned,
                fmt::format("rotations cancel out: singular values of their mean are ({:.3g}, {:.3g}, {:.3g})",
                            svd.singularValues()(0), svd.singularValues()(1), smallest));
  }
  return RotationMean{orthonormalize(M), smallest};
}

}  // namespace ignav
