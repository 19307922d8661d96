// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/robot/needle_robot.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <fmt/format.h>

namespace ignav::robot {
namespace {

Eigen::Vector3d lower_point(const NeedleRobotGeometry& g, const Joints& q) { return {q[0], q[1], g.z_lower_mm}; }
Eigen::Vector3d upper_point(const NeedleRobotGeometry& g, const Joints& q) { return {q[2], q[3], g.z_upper_mm}; }

double tilt_of(const NeedleRobotGeometry& g, const Joints& q) {
  const Eigen::Vector3d d = upper_point(g, q) - lower_point(g, q);
  return std::atan2(d.head<2>().norm(), d.z());
}

/// The axis through the two stage points of q, and how far `target` lies from it and from `along`.
struct AxisError {
  double angle_rad;
  double offset_mm;
};
AxisError axis_error(const NeedleRobotGeometry& g, const Joints& q, const Eigen::Vector3d& along, const Eigen::Vector3d& target) {
  const Eigen::Vector3d a = lower_point(g, q);
  const Eigen::Vector3d u = (upper_point(g, q) - a).normalized();
  const Eigen::Vector3d w = along.normalized();
  const Eigen::Vector3d rel = target - a;
  return {std::atan2(u.cross(w).norm(), std::abs(u.dot(w))), (rel - rel.dot(u) * u).norm()};
}

}  // namespace

std::string_view joint_name(std::size_t joint) noexcept {
  switch (joint) {
    case 0: return "x1";
    case 1: return "y1";
    case 2: return "x2";
    case 3: return "y2";
    default: return "?";
  }
}

Rigid3 holder_pose(const NeedleRobotGeometry& g, const Joints& q) {
  const Eigen::Vector3d a = lower_point(g, q);
  const Eigen::Vector3d z = (upper_point(g, q) - a).normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z;
  x.normalize();
  Rigid3 T = Rigid3::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = a + g.holder_offset_mm * z / z.z();  // holder_offset_mm above the lower stage, along the axis
  return T;
}

LimitCheck check_limits(const NeedleRobotGeometry& g, const Joints& q) {
  LimitCheck out;
  out.nearest = q;
  for (std::size_t j = 0; j < 4; ++j) {
    if (!std::isfinite(q[j])) {
      out.within = false;
      out.reason = fmt::format("{} is not a number", joint_name(j));
      out.nearest[j] = 0.0;
      continue;
    }
    const double over = std::abs(q[j]) - g.travel_mm;
    if (over > 1e-9) {
      if (out.within) out.reason = fmt::format("{} is {:.2f} mm, {:.2f} mm beyond its {:g} mm travel", joint_name(j), q[j], over, g.travel_mm);
      out.within = false;
      out.nearest[j] = std::clamp(q[j], -g.travel_mm, g.travel_mm);
    }
  }
  const double tilt = tilt_of(g, out.nearest);
  if (tilt > g.max_tilt_rad + 1e-12) {
    if (out.within)
      out.reason = fmt::format("the axis tilts {:.2f} deg, {:.2f} deg beyond the {:.0f} deg allowed", tilt * 180 / 3.14159265358979323846,
                               (tilt - g.max_tilt_rad) * 180 / 3.14159265358979323846, g.max_tilt_rad * 180 / 3.14159265358979323846);
    out.within = false;
    // About the axis's midpoint: both stage points move towards it until the tilt is the limit.
    const double keep = std::tan(g.max_tilt_rad) / std::tan(tilt);
    for (std::size_t a = 0; a < 2; ++a) {
      const double mid = 0.5 * (out.nearest[a] + out.nearest[a + 2]);
      out.nearest[a] = mid + keep * (out.nearest[a] - mid);
      out.nearest[a + 2] = mid + keep * (out.nearest[a + 2] - mid);
    }
  }
  return out;
}

Result<Alignment> align_to_path(const NeedleRobotGeometry& g, const Eigen::Vector3d& entry, const Eigen::Vector3d& target) {
  if (!entry.allFinite() || !target.allFinite()) return fail(Errc::invalid_argument, "the entry and the target must be finite points");
  const Eigen::Vector3d d = entry - target;
  if (d.norm() < 1e-6) return fail(Errc::invalid_argument, "the entry is on the target: the path has no direction");
  if (std::abs(d.z()) < 1e-6 * d.norm())
    return fail(Errc::invalid_argument, "the path lies across the stages (perpendicular to the robot's z): no axis through both stages follows it");
  // Where the path's line crosses each stage's plane.
  const auto at = [&](double z) -> Eigen::Vector3d { return target + (z - target.z()) / d.z() * d; };
  const Eigen::Vector3d p1 = at(g.z_lower_mm), p2 = at(g.z_upper_mm);
  Alignment out;
  out.joints = {p1.x(), p1.y(), p2.x(), p2.y()};
  const auto limits = check_limits(g, out.joints);
  out.reachable = limits.within;
  out.reason = limits.reason;
  if (!limits.within) out.joints = limits.nearest;
  const auto e = axis_error(g, out.joints, d, target);
  out.residual_angle_rad = e.angle_rad;
  out.residual_offset_mm = e.offset_mm;
  return out;
}

}  // namespace ignav::robot
