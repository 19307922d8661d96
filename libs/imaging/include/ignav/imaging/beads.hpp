// SPDX-License-Identifier: BSD-3-Clause
// Metal beads in a CT (the fiducials of a robot's needle holder): thresholds, connected
// components, a size and extent filter derived from the bead's diameter and the voxel size, and a
// sub-voxel centre for each bead with its expected localisation error.
//
// The two-stage scheme of the needle-robot study is the default: a high threshold over the whole
// volume finds the beads that are certain; their bounding box, grown by the model's extent, is the
// volume of interest; a lower threshold there finds the rest (a 1 mm bead at 1.25 mm slices often
// peaks below the high one). Other metal is refused by shape, not by position: the needle and the
// robot's parts are too large or too long at the low threshold, where they hold together.
//
// The centre uses the HU above the local background (the median of the ring just outside), over
// the voxels within the bead's radius plus a voxel and a half of its peak. Along each voxel axis it
// is where the bead's profile (a sphere of the given diameter blurred by the scanner's point
// spread, integrated over each slice) fits the slices' sums best: a plain weighted centroid of a
// 1 mm bead over two or three 1.25 mm slices is pulled towards the nearest slice centre, by up to
// 0.2 mm. Its expected error propagates the background's noise (from the ring's spread) through
// the centroid: sigma^2 * sum((x_i - c)^2) / (sum w_i)^2 per axis.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"

namespace ignav::imaging {

enum class Connectivity { faces, all };  ///< 6 or 26 neighbours

struct BeadDetectionOptions {
  double diameter_mm = 1.0;
  double high_threshold_hu = 3000.0;  ///< certain beads (two-stage)
  double low_threshold_hu = 2000.0;   ///< every candidate, within the volume of interest
  bool two_stage = true;              ///< false: the low threshold over the whole volume
  /// The certain beads' box is grown by this on every side (the model's extent: the largest
  /// distance between two of its points).
  double roi_margin_mm = 50.0;
  /// Components of fewer or more voxels above the low threshold are not beads; 0 derives them
  /// from the diameter and the voxel size (see BeadDetection::min_voxels).
  std::size_t min_voxels = 0;
  std::size_t max_voxels = 0;
  Connectivity connectivity = Connectivity::all;
  /// The scanner's point spread (Gaussian sigma along i, j, k, mm) beyond the voxel's own box,
  /// that the bead's slice profile is fitted with. A bead that lies wholly within one slice leaves
  /// that slice's thickness less its diameter undetermined but for this spread.
  Eigen::Vector3d psf_sigma_mm{0.3, 0.3, 0.45};
};

struct Bead {
  Eigen::Vector3d p_lps_mm = Eigen::Vector3d::Zero();
  double peak_hu = 0.0;
  std::size_t voxels = 0;           ///< above the low threshold
  /// RMS over the three axes, from the background's noise alone (a point spread unlike the one
  /// assumed adds to it: on the simulated holder the errors reach 0.075 mm where this says 0.02).
  double expected_error_mm = 0.0;
  bool certain = false;             ///< its peak reached the high threshold
};

struct BeadDetection {
  std::vector<Bead> beads;          ///< brightest first
  std::size_t components = 0;       ///< above the low threshold within the volume of interest
  std::size_t too_small = 0;
  std::size_t too_large = 0;        ///< more voxels than a bead leaves (the needle, robot parts)
  std::size_t too_long = 0;         ///< longer along an axis than a bead blurred by a voxel each side
  std::size_t certain = 0;          ///< beads found at the high threshold
  std::size_t min_voxels = 0;       ///< as used
  std::size_t max_voxels = 0;
  std::array<std::size_t, 3> roi_first{0, 0, 0};  ///< the volume of interest, voxel indices (inclusive)
  std::array<std::size_t, 3> roi_last{0, 0, 0};
  double noise_hu = 0.0;            ///< the median of the beads' background noise
};

/// invalid_argument for an empty volume, a non-positive diameter, non-finite thresholds or a low
/// threshold above the high one; not_found (naming the brightest voxel) when nothing reaches the
/// low threshold: no metal, so probably not a CT of the holder.
[[nodiscard]] Result<BeadDetection> detect_beads(const Volume& ct, const BeadDetectionOptions& options = {});

}  // namespace ignav::imaging
