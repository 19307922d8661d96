// SPDX-License-Identifier: BSD-3-Clause
// A spine-like CT phantom for X-ray guidance, with ground truth: the vertebrae T1 to L5 on a
// curved spine (thoracic kyphosis, lumbar lordosis), each a vertebral body (a cortical shell over
// cancellous bone), two pedicles, the lamina, the spinous process and two transverse processes,
// discs between the bodies, in soft tissue; its sizes grow from T1 to L5 as an adult's do. With it
// come the planned pedicle trajectories, one per vertebra (left and right in turn): the entry where
// the pedicle meets the lamina, the target in the anterior half of the body, along the pedicle's
// axis (its medial angle from 8 degrees at T6 to 28 at L5), 1.5 half depths of the body beyond the
// pedicle: 24 mm long at T1 to 45 mm at L5.
//
// A vertebra's frame ("Vertebra"): origin at its body's centre, x to the patient's left, y
// posterior, z superior along the spine's local axis; patient space is LPS with the spine along z.
//
// The drill guide: a cannula with saw teeth at its tip and an L-shaped part of its handle, so that
// no rigid motion but the identity maps it onto itself. Its frame ("DrillGuide"): origin at the
// teeth's points on the cannula's axis, z along the cannula away from the tip (a drill advances
// along -z), the handle towards +x.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/mesh.hpp"
#include "ignav/core/plan.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"

namespace ignav::sim {

/// "T1" ... "T12", "L1" ... "L5": index 0 to 16.
[[nodiscard]] std::string vertebra_name(int index);
inline constexpr int vertebra_count = 17;

struct SpinePhantomOptions {
  int first = 0;   ///< the first vertebra rendered (0: T1)
  int last = 16;   ///< the last (16: L5)
  Eigen::Vector3d spacing_mm{1.0, 1.0, 1.0};
  int supersampling = 2;       ///< per axis, for partial volume at the bones' edges
  double noise_hu = 10.0;      ///< Gaussian, per voxel
  std::uint32_t seed = 1;
};

struct Vertebra {
  std::string name;
  Rigid3 T_lps_vertebra = Rigid3::Identity();
  double half_width_mm = 0;   ///< the body's, along x
  double half_depth_mm = 0;   ///< along y
  double height_mm = 0;
  double medial_angle_rad = 0;
  Eigen::Vector3d spinous_tip_lps_mm = Eigen::Vector3d::Zero();  ///< the spinous process's posterior end (a landmark)
  std::array<Eigen::Vector3d, 2> transverse_tips_lps_mm{};       ///< the transverse processes' ends, left then right
};

struct SpinePhantom {
  Volume ct;                        ///< HU, LPS
  std::vector<Vertebra> vertebrae;  ///< the rendered ones, superior first
  Plan plan;                        ///< one trajectory per rendered vertebra, "T1 left", "T2 right", ...
};

/// invalid_argument for a vertebra range outside 0..16 or reversed, a spacing that is not positive,
/// supersampling below 1 or above 4.
[[nodiscard]] Result<SpinePhantom> spine_phantom(const SpinePhantomOptions& options = {});

/// The drill guide's closed surface in its own frame (mm): a 6 mm cannula with a 3 mm bore, 90 mm
/// long, four 2 mm teeth; the handle's part 15 mm wide from z = 60 to 75, reaching 45 mm out.
[[nodiscard]] Mesh drill_guide_mesh();

/// The guide's pose aligned with a trajectory (T_lps_guide): its tip stand_off_mm before the
/// entry on the trajectory's line, -z along it (entry to target), turned roll_rad about it from
/// the handle's pointing along the trajectory's direction crossed with the patient's z.
[[nodiscard]] Rigid3 drill_guide_on(const Trajectory& trajectory, double stand_off_mm = 5.0, double roll_rad = 0.0);

}  // namespace ignav::sim
