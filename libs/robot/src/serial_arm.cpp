// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/robot/serial_arm.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

namespace ignav::robot {

SerialArm ur5() {
  constexpr double half = std::numbers::pi / 2;
  SerialArm arm;
  arm.name = "UR5";
  arm.links = {{0, half, 89.159, 0}, {-425.0, 0, 0, 0}, {-392.25, 0, 0, 0}, {0, half, 109.15, 0}, {0, -half, 94.65, 0}, {0, 0, 82.3, 0}};
  return arm;
}

namespace {

Rigid3 link_transform(const DhLink& l, double q) {
  const double t = q + l.theta_offset_rad;
  const double ct = std::cos(t), st = std::sin(t), ca = std::cos(l.alpha_rad), sa = std::sin(l.alpha_rad);
  Rigid3 T = Rigid3::Identity();
  T.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0, sa, ca;
  T.translation() = Eigen::Vector3d(l.a_mm * ct, l.a_mm * st, l.d_mm);
  return T;
}

/// The frames of the chain: frames[0] the base, frames[i] after link i.
std::vector<Rigid3> frames(const SerialArm& arm, std::span<const double> q) {
  std::vector<Rigid3> out{Rigid3::Identity()};
  for (std::size_t i = 0; i < arm.links.size(); ++i) out.push_back(out.back() * link_transform(arm.links[i], q[i]));
  return out;
}

Eigen::Matrix<double, 6, 1> pose_error(const Rigid3& target, const Rigid3& at) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.translation() - at.translation();
  e.tail<3>() = so3_log(target.linear() * at.linear().transpose());
  return e;
}

}  // namespace

Result<Rigid3> forward_kinematics(const SerialArm& arm, std::span<const double> q) {
  if (q.size() != arm.links.size()) return fail(Errc::invalid_argument, fmt::format("{} has {} joints, not {}", arm.name, arm.links.size(), q.size()));
  for (std::size_t i = 0; i < q.size(); ++i)
    if (!std::isfinite(q[i])) return fail(Errc::invalid_argument, fmt::format("{}'s joint {} is not finite", arm.name, i + 1));
  return frames(arm, q).back();
}

Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(const SerialArm& arm, std::span<const double> q) {
  const auto f = frames(arm, q);
  const Eigen::Vector3d tip = f.back().translation();
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, static_cast<Eigen::Index>(arm.links.size()));
  for (std::size_t i = 0; i < arm.links.size(); ++i) {
    const Eigen::Vector3d z = f[i].linear().col(2), o = f[i].translation();  // joint i turns about its frame's z
    J.col(static_cast<Eigen::Index>(i)) << z.cross(tip - o), z;
  }
  return J;
}

Result<void> check_arm_limits(const SerialArm& arm, std::span<const double> q) {
  if (q.size() != arm.links.size()) return fail(Errc::invalid_argument, fmt::format("{} has {} joints, not {}", arm.name, arm.links.size(), q.size()));
  for (std::size_t i = 0; i < q.size(); ++i) {
    const auto& l = arm.links[i];
    if (!(q[i] >= l.min_rad && q[i] <= l.max_rad))
      return fail(Errc::invalid_argument, fmt::format("{}'s joint {} at {:.2f} degrees is outside its limits [{:.1f}, {:.1f}]", arm.name, i + 1,
                                                      q[i] * 180 / std::numbers::pi, l.min_rad * 180 / std::numbers::pi, l.max_rad * 180 / std::numbers::pi));
  }
  return {};
}

Result<IkSolution> inverse_kinematics(const SerialArm& arm, const Rigid3& target, std::span<const double> q_seed, const IkOptions& o) {
  const std::size_t n = arm.links.size();
  if (q_seed.size() != n) return fail(Errc::invalid_argument, fmt::format("{} has {} joints; the seed has {}", arm.name, n, q_seed.size()));
  if (!target.matrix().allFinite()) return fail(Errc::invalid_argument, "the flange's target pose holds NaN or Inf");
  for (const double x : q_seed)
    if (!std::isfinite(x)) return fail(Errc::invalid_argument, "the seed holds NaN or Inf");
  // One damped least-squares descent from q: the step J^T (J J^T + lambda^2 I)^-1 e, lambda
  // adapted as Levenberg-Marquardt does, rotations weighted as 100 mm of lever, limits clamped.
  const auto descend = [&](std::vector<double> q) {
    IkSolution s;
    double lambda = 1.0;
    const Eigen::Matrix<double, 6, 1> w = (Eigen::Matrix<double, 6, 1>() << 1, 1, 1, 100, 100, 100).finished();
    auto current = pose_error(target, frames(arm, q).back());
    double cost = current.cwiseProduct(w).squaredNorm();
    for (s.iterations = 0; s.iterations < o.max_iterations; ++s.iterations) {
      if (current.head<3>().norm() < o.tolerance_mm && current.tail<3>().norm() < o.tolerance_rad) break;
      const Eigen::MatrixXd J = w.asDiagonal() * jacobian(arm, q);
      const Eigen::VectorXd e = current.cwiseProduct(w);
      const Eigen::VectorXd dq = J.transpose() * (J * J.transpose() + lambda * lambda * Eigen::MatrixXd::Identity(6, 6)).ldlt().solve(e);
      std::vector<double> next = q;
      for (std::size_t i = 0; i < n; ++i) next[i] = std::clamp(q[i] + dq(static_cast<Eigen::Index>(i)), arm.links[i].min_rad, arm.links[i].max_rad);
      const auto trial = pose_error(target, frames(arm, next).back());
      const double c = trial.cwiseProduct(w).squaredNorm();
      if (c < cost) {
        q = std::move(next);
        current = trial;
        cost = c;
        lambda = std::max(1e-6, lambda / 3);
      } else {
        lambda *= 4;
        if (lambda > 1e8) break;
      }
    }
    s.q_rad = std::move(q);
    s.position_error_mm = current.head<3>().norm();
    s.rotation_error_rad = current.tail<3>().norm();
    return s;
  };
  const auto converged = [&](const IkSolution& s) { return s.position_error_mm < 1e3 * o.tolerance_mm && s.rotation_error_rad < 1e3 * o.tolerance_rad; };
  const auto distance = [&](const IkSolution& s) {
    double d = 0;
    for (std::size_t i = 0; i < n; ++i) d += (s.q_rad[i] - q_seed[i]) * (s.q_rad[i] - q_seed[i]);
    return d;
  };
  std::vector<double> seed(q_seed.begin(), q_seed.end());
  for (std::size_t i = 0; i < n; ++i) seed[i] = std::clamp(seed[i], arm.links[i].min_rad, arm.links[i].max_rad);
  IkSolution best = descend(seed);
  if (converged(best)) return best;
  std::mt19937 rng(o.seed);
  std::optional<IkSolution> found;
  IkSolution closest = best;
  for (int r = 0; r < o.restarts; ++r) {
    std::vector<double> start(n);
    for (std::size_t i = 0; i < n; ++i) {
      // Near the seed first, then anywhere within the limits (and no wider than a turn either way).
      const double lo = std::max(arm.links[i].min_rad, q_seed[i] - std::numbers::pi), hi = std::min(arm.links[i].max_rad, q_seed[i] + std::numbers::pi);
      start[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    IkSolution s = descend(start);
    if (converged(s) && (!found || distance(s) < distance(*found))) found = s;
    if (s.position_error_mm < closest.position_error_mm) closest = s;
  }
  if (found) return *found;
  return fail(Errc::ill_conditioned, fmt::format("{} cannot reach the pose: the nearest it came was {:.1f} mm and {:.2f} degrees off", arm.name,
                                                 closest.position_error_mm, closest.rotation_error_rad * 180 / std::numbers::pi));
}

SerialArm perturbed(const SerialArm& nominal, double length_sd, double angle_sd, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> mm(0, std::max(0.0, length_sd)), rad(0, std::max(0.0, angle_sd));
  SerialArm out = nominal;
  out.name = nominal.name + " (as built)";
  for (auto& l : out.links) {
    l.a_mm += mm(rng);
    l.d_mm += mm(rng);
    l.alpha_rad += rad(rng);
    l.theta_offset_rad += rad(rng);
  }
  return out;
}

}  // namespace ignav::robot
