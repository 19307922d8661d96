// SPDX-License-Identifier: BSD-3-Clause
// A simulated CT of a needle robot's holder on the CT table, with ground truth: metal beads in the
// holder (a spiral by default, any model may be given), the plastic holder, the needle in it, the
// robot's metal parts below it, calcification-like specks and a stray bead-sized object away from
// the holder, in a soft-tissue body with a bone. Every metal object is rendered with partial
// volume and the scanner's point spread (each voxel the mean over sub-samples of its box, each
// moved by a Gaussian offset), then the scanner's noise is added.
//
// The holder frame ("NeedleHolder"): origin at the holder's centre, z along its axis (the needle's
// direction of travel is -z), x and y across.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/robot/needle_robot.hpp"

namespace ignav::sim {

/// `count` beads on a helix of `radius_mm` around the holder's axis, `length_mm` long, turning
/// `turns` times, centred on the origin: the holder's model in its own frame. With irregularity 0
/// the beads are evenly spaced, and the model is symmetric (half a turn about a line across the
/// helix's middle maps it onto itself, reversed): no match can tell its two labellings apart. The
/// default spaces them unevenly, the steps growing from 1 - irregularity to 1 + irregularity of the
/// mean along the helix, which it can.
[[nodiscard]] std::vector<Eigen::Vector3d> spiral_bead_model(std::size_t count = 19, double radius_mm = 9.0, double length_mm = 54.0,
                                                             double turns = 1.25, double irregularity = 0.4);

struct NeedleHolderCtOptions {
  std::array<std::size_t, 3> dimensions{192, 192, 72};
  Eigen::Vector3d spacing_mm{0.390625, 0.390625, 1.25};
  std::vector<Eigen::Vector3d> beads_holder_mm = spiral_bead_model();
  double bead_diameter_mm = 1.0;
  double bead_hu = 11000.0;   ///< steel, before partial volume and blur (an extended-range scan)
  /// How far each bead sits from its model position as built (Gaussian, per axis, mm): a holder's
  /// drilling and gluing tolerance, drawn from build_seed (one holder: the same seed in every scan
  /// of it). The truth holds where the beads really are.
  double bead_build_error_mm = 0.0;
  std::uint32_t build_seed = 1;
  /// Where the holder lies, in the CT's patient space; identity: at the grid's centre, tilted as
  /// set by tilt_deg about x then y.
  std::optional<Rigid3> T_lps_holder;
  double tilt_deg = 12.0;
  double holder_radius_mm = 12.0;
  double holder_length_mm = 64.0;
  double holder_hu = 200.0;   ///< ABS or acetal
  bool needle = true;         ///< a 1.2 mm steel needle along the axis, far out of the holder's tip
  bool robot_parts = true;    ///< two steel blocks below the holder whose HU a high threshold breaks up
  std::size_t specks = 6;     ///< 0.6 mm calcification-like specks, 1500-2600 HU, scattered around
  bool stray_bead = true;     ///< a bead 35 mm from the holder's axis
  /// The scanner's point spread (Gaussian sigma per axis, mm) on the metal objects, beyond the
  /// voxel's own box (the slice's thickness).
  Eigen::Vector3d blur_sigma_mm{0.3, 0.3, 0.45};
  double noise_hu = 20.0;
  int supersampling = 4;      ///< sub-samples per axis (at least) in the voxels that a metal object touches
  std::uint32_t seed = 1;
};

struct NeedleHolderCt {
  Volume ct;
  Rigid3 T_lps_holder = Rigid3::Identity();
  std::vector<Eigen::Vector3d> beads_lps_mm;       ///< the holder's beads, in model order
  std::vector<Eigen::Vector3d> distractors_lps_mm; ///< the specks and the stray bead
};

/// The holder's pose where the options give none: the grid's centre, tilted by tilt_deg about x
/// and 0.7 tilt_deg about y.
[[nodiscard]] Rigid3 default_holder_pose(const NeedleHolderCtOptions& options);

/// Where the simulated needle robot stands on the CT table: T_lps_robot, the robot's frame in the
/// CT's patient space, such that at home (every joint 0) its holder lies where the scene puts it by
/// default. A CT of the holder at joints q then has T_lps_holder = T_lps_robot * holder_pose(g, q).
[[nodiscard]] Rigid3 robot_on_table(const NeedleHolderCtOptions& options, const robot::NeedleRobotGeometry& geometry = {});

/// invalid_argument for an empty grid, non-positive sizes, or fewer than one bead.
[[nodiscard]] Result<NeedleHolderCt> needle_holder_ct(const NeedleHolderCtOptions& options = {});

}  // namespace ignav::sim
