// SPDX-License-Identifier: BSD-3-Clause
// Digitally reconstructed radiographs: per detector pixel, the line integral of attenuation along
// the ray from the source to the pixel's centre through the CT, with
//   mu = mu_water * max(0, 1 + HU / 1000)   (mm^-1; water 0.02 mm^-1, air 0, bone about twice water).
// Each ray is clipped to the volume's box (the voxels' outer faces) first; a ray that misses it
// integrates to 0. By default the ray visits each voxel plane across its main axis (the index
// that changes fastest along it), each plane standing for the slab a voxel thick around it,
// weighted by the ray's length in that slab (the end slabs cut by the clip), its value bilinear
// within the plane: 4 voxels per plane. With step_mm it is sampled trilinearly instead, at the
// midpoints of equal steps of at most step_mm. Rows are cast in parallel (TBB).
#pragma once

#include <array>
#include <optional>

#include <Eigen/Core>

#include "ignav/core/carm.hpp"
#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"

namespace ignav::xray {

/// The CT as attenuation (mm^-1) per voxel, computed once for many DRRs, with its grid. The voxels
/// are stored with a border of one voxel on every side, copies of their neighbours, so that a ray
/// sampled anywhere within the voxels' outer faces interpolates without bounds checks.
struct AttenuationVolume {
  std::array<int, 3> dimensions{0, 0, 0};   ///< the CT's
  Affine3 T_ijk_lps = Affine3::Identity();  ///< patient mm to (fractional) voxel indices of the CT
  Eigen::Vector3d spacing_mm = Eigen::Vector3d::Ones();
  std::vector<float> mu;                    ///< (n + 2) per axis, i fastest, then j, then k; voxel (i, j, k) at (i + 1, j + 1, k + 1)
};

/// invalid_argument for an empty volume or a non-positive, non-finite mu_water.
[[nodiscard]] Result<AttenuationVolume> attenuation(const Volume& ct, double mu_water_per_mm = 0.02);

/// The volume `factor` times coarser along each axis: each voxel the mean of a block of factor^3,
/// its centre where the block's is, the padding remade; factor 1: a copy. Where a side is not a
/// multiple of factor, the last block is partial but stands for a whole one, so the coarse volume
/// reaches up to factor - 1 voxels past that face (filled with the partial block's mean).
[[nodiscard]] AttenuationVolume coarser(const AttenuationVolume& mu, int factor);

struct DrrOptions {
  double step_mm = 0.0;  ///< 0: plane by plane along the main axis; > 0: trilinear samples this far apart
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
