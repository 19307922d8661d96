// SPDX-License-Identifier: BSD-3-Clause
// Digitally reconstructed radiographs: per detector pixel, the line integral of attenuation along
// the ray from the source to the pixel's centre through the CT, with
//   mu = mu_water * max(0, 1 + HU / 1000)   (mm^-1; water 0.02 mm^-1, air 0, bone about twice water),
// sampled trilinearly every step_mm. Each ray is clipped to the volume's box (the voxels' outer
// faces) first; a ray that misses it integrates to 0. Rows are cast in parallel (TBB).
#pragma once

#include <array>
#include <optional>

#include <Eigen/Core>

#include "ignav/core/carm.hpp"
#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"

namespace ignav::xray {

/// The CT as attenuation (mm^-1) per voxel, computed once for many DRRs, with its grid.
struct AttenuationVolume {
  std::array<int, 3> dimensions{0, 0, 0};
  Affine3 T_ijk_lps = Affine3::Identity();  ///< patient mm to (fractional) voxel indices
  Eigen::Vector3d spacing_mm = Eigen::Vector3d::Ones();
  std::vector<float> mu;                    ///< i fastest, then j, then k
};

/// invalid_argument for an empty volume or a non-positive, non-finite mu_water.
[[nodiscard]] Result<AttenuationVolume> attenuation(const Volume& ct, double mu_water_per_mm = 0.02);

struct DrrOptions {
  double step_mm = 0.0;  ///< 0: the smallest voxel spacing
  /// Only these pixels: first column, first row, columns, rows (the rest of the image is 0).
  std::optional<std::array<int, 4>> roi;
};

/// The DRR of the view, the CT at T_carm_ct (CT patient mm to C-arm mm). invalid_argument for a
/// view check_view refuses, an empty attenuation volume, a non-finite pose or step, or a ROI
/// outside the image.
[[nodiscard]] Result<Radiograph> render_drr(const AttenuationVolume& mu, const CarmView& view, const Rigid3& T_carm_ct, const DrrOptions& options = {});

/// A coarser level of a pyramid: the same detector with pixels `factor` times larger (the image's
/// size divided, rounded down, at least 1), pixel (0, 0)'s centre moved to the centre of the
/// block it covers.
[[nodiscard]] CarmView downsampled(const CarmView& view, int factor);

/// Whether any ray of the view meets the volume's box (a view that misses the CT is a user's
/// error to name before any registration runs).
[[nodiscard]] bool view_sees_volume(const AttenuationVolume& mu, const CarmView& view, const Rigid3& T_carm_ct);

}  // namespace ignav::xray
