// SPDX-License-Identifier: BSD-3-Clause
// The simulated optical tracker's standard tools, as `ignav sim tracker`, `ignav navigate --tracker
// sim` and the demo use them: a passive four-sphere pointer, reference and keyboard panel (tool
// frame, mm), none symmetric, so every pose is unique.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace ignav::sim {

inline const std::vector<Eigen::Vector3d> kStylusMarkers{{0, 0, 0}, {0, 50, 0}, {35, 85, 0}, {-25, 115, 0}};
inline const std::vector<Eigen::Vector3d> kReferenceMarkers{{0, 0, 0}, {60, 0, 0}, {0, 45, 0}, {80, 70, 0}};
inline const std::vector<Eigen::Vector3d> kKeyboardMarkers{{-40, -30, 0}, {40, -30, 0}, {-40, 35, 0}, {25, 45, 0}};
inline const Eigen::Vector3d kStylusTip{0, -160, 0};  ///< 160 mm down the shaft from the first sphere

}  // namespace ignav::sim
