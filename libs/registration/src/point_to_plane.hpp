// SPDX-License-Identifier: BSD-3-Clause
// The linearised point-to-plane step shared by ICP (icp.cpp) and Go-ICP's local refinement
// (go_icp.cpp). Internal to the registration module.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"

namespace ignav::registration::detail {

/// Rigid increment minimising sum (n_i . (R p_i + t - q_i))^2 about the current pose (small angles).
/// Linearised about the points' centroid c, with the rotation scaled by their RMS radius rho, so
/// that the six unknowns share a unit (mm) and the conditioning test means the same for any
/// placement and size of the patch.
Result<Rigid3> point_to_plane_step(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& q,
                                   const std::vector<Eigen::Vector3d>& n);

}  // namespace ignav::registration::detail
