// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/navigation/guidance.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace ignav::navigation {

std::string_view to_string(Visibility v) noexcept {
  switch (v) {
    case Visibility::ok: return "ok";
    case Visibility::pointer_not_seen: return "pointer_not_seen";
    case Visibility::reference_not_seen: return "reference_not_seen";
    case Visibility::stale: return "stale";
    case Visibility::no_data: return "no_data";
    case Visibility::unregistered: return "unregistered";
  }
  return "?";
}

const ToolPose* find_tool(const TrackingFrame& frame, const FrameId& tool) {
  const auto it = std::find_if(frame.tools.begin(), frame.tools.end(), [&](const ToolPose& p) { return p.tool == tool; });
  return it == frame.tools.end() ? nullptr : &*it;
}

PointerView locate_pointer(const std::optional<TrackingFrame>& latest, Clock::time_point now, const PointerSetup& setup) {
  PointerView view;
  if (!latest) return view;
  view.age = std::chrono::duration_cast<std::chrono::nanoseconds>(now - latest->stamp);
  const ToolPose* pointer = find_tool(*latest, setup.pointer);
  if (!pointer || pointer->status != ToolStatus::ok) {
    view.visibility = Visibility::pointer_not_seen;
    return view;
  }
  Rigid3 T_reference_pointer = pointer->T_tracker_tool;
  if (!setup.reference.name.empty()) {
    const ToolPose* reference = find_tool(*latest, setup.reference);
    if (!reference || reference->status != ToolStatus::ok) {
      view.visibility = Visibility::reference_not_seen;
      return view;
    }
    T_reference_pointer = reference->T_tracker_tool.inverse() * pointer->T_tracker_tool;
  }
  if (view.age > setup.validity) {
    view.visibility = Visibility::stale;
    return view;
  }
  view.visibility = Visibility::ok;
  view.T_reference_pointer = T_reference_pointer;
  place_in_image(view, setup);
  return view;
}

void place_in_image(PointerView& view, const PointerSetup& setup) {
  view.T_image_pointer = setup.T_image_reference * view.T_reference_pointer;
  view.tip_image = view.T_image_pointer * setup.p_pointer_tip;
  const Eigen::Vector3d toward_tip = setup.p_pointer_tip.norm() > 1e-6 ? setup.p_pointer_tip.normalized() : Eigen::Vector3d(-Eigen::Vector3d::UnitZ());
  view.pointing_image = view.T_image_pointer.linear() * toward_tip;
}

PointGuidance guide_to_point(const Eigen::Vector3d& tip, const Eigen::Vector3d& target) {
  PointGuidance g;
  g.tip_to_target = target - tip;
  g.distance_mm = g.tip_to_target.norm();
  return g;
}

TrajectoryGuidance guide_along(const Eigen::Vector3d& tip, const Eigen::Vector3d& pointing, const Eigen::Vector3d& entry,
                               const Eigen::Vector3d& target) {
  TrajectoryGuidance g;
  g.distance_to_target_mm = (target - tip).norm();
  const Eigen::Vector3d path = target - entry;
  const double length = path.norm();
  if (length < 1e-9) return g;
  const Eigen::Vector3d u = path / length;
  g.depth_to_target_mm = (target - tip).dot(u);
  const Eigen::Vector3d closest = target - g.depth_to_target_mm * u;
  g.tip_to_line = closest - tip;
  g.lateral_mm = g.tip_to_line.norm();
  const double n = pointing.norm();
  if (n > 1e-12) g.angle_rad = std::acos(std::clamp(pointing.dot(u) / n, -1.0, 1.0));
  return g;
}

}  // namespace ignav::navigation
