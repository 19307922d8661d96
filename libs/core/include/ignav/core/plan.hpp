// SPDX-License-Identifier: BSD-3-Clause
// A surgical plan: named registration fiducials, targets, and entry -> target trajectories, in
// patient LPS millimetres. The one shape of a plan: io reads and writes it as Slicer markups
// (plan_io.hpp), the page gets it as JSON (navigation/viewer_protocol.hpp), the workflows register
// on its fiducials and check on its targets.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace ignav {

struct PlanPoint {
  std::string label;
  Eigen::Vector3d p_lps_mm = Eigen::Vector3d::Zero();
};

struct Trajectory {
  std::string label;
  Eigen::Vector3d entry_lps_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_lps_mm = Eigen::Vector3d::Zero();
};

struct Plan {
  std::vector<PlanPoint> fiducials;
  std::vector<PlanPoint> targets;
  std::vector<Trajectory> trajectories;
};

/// Every point the tip can be checked on or guided to: the targets, then each trajectory's target
/// (labelled as the trajectory).
[[nodiscard]] inline std::vector<PlanPoint> target_points(const Plan& plan) {
  std::vector<PlanPoint> out = plan.targets;
  for (const auto& t : plan.trajectories) out.push_back({t.label, t.target_lps_mm});
  return out;
}

}  // namespace ignav
