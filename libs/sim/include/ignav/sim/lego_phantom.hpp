// SPDX-License-Identifier: BSD-3-Clause
// A simulated CT of a LEGO phantom built to real LEGO dimensions, with ground truth.
//
// The phantom frame ("Phantom"): origin at a corner of the baseplate's underside, x and y along the
// stud rows, z up (out of the studs). Bricks follow the LEGO system: 8.0 mm pitch, 9.6 mm brick
// height, 3.2 mm plate height, studs 4.8 mm across and 1.7 mm high, hollow bricks with 1.5 mm walls,
// a 1.0 mm top and, in 2xN bricks, tubes (6.51 mm outside, 4.8 mm inside) that grip the studs below.
// Parts are 0.1 mm smaller than the pitch on each side, as real bricks are.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"

namespace ignav::sim {

/// The seed's three scans: lying square on the table, tilted about two axes, and buried in rice.
enum class PhantomScan { aligned, angled, rice };

struct LegoPhantomOptions {
  PhantomScan scan = PhantomScan::aligned;
  Eigen::Vector3d spacing_mm{0.390625, 0.390625, 1.25};  ///< voxel size (i, j, k), LPS axes
  double field_of_view_mm = 200.0;  ///< in-plane reconstruction circle; outside it voxels are -3024
  int supersampling = 3;            ///< samples per axis in voxels that a surface crosses (partial volume)
  double tilt_deg = 20.0;           ///< angled scan: tilt about the phantom's x and then y axis
  double noise_hu = 15.0;           ///< CT noise, Gaussian sigma per voxel
  double abs_hu = 250.0;            ///< ABS plastic (the real LEGO CT in tests/data shows 150-350 HU)
  double rice_hu = -250.0;          ///< packed dry rice (grains and air), mean
  double rice_texture_hu = 120.0;   ///< grain-scale variation of the rice
  double container_hu = -90.0;      ///< polypropylene box that holds the rice
  double air_hu = -1000.0;
  std::uint32_t seed = 1;
  /// Called with the fraction done (0..1), from the calling thread only.
  std::function<void(double)> progress;
};

struct TruthPoint {
  std::string label;        ///< "F-1", "T-1"
  Eigen::Vector3d p_lps_mm; ///< patient space of the generated CT
  std::string description;  ///< e.g. "top of stud (0, 0) on the baseplate"
};

struct PhantomTruth {
  PhantomScan scan = PhantomScan::aligned;
  Rigid3 T_lps_phantom = Rigid3::Identity();
  std::vector<TruthPoint> fiducials;  ///< centres of stud tops that are exposed
  std::vector<TruthPoint> targets;    ///< points inside the phantom (air pockets in bricks, inside walls)
};

struct LegoPhantomCt {
  Volume ct;  ///< int16 HU, LPS
  PhantomTruth truth;
};

/// invalid_argument for non-positive spacing, supersampling outside 1..8, a field of view that cannot
/// hold the phantom, or NaN options.
[[nodiscard]] Result<LegoPhantomCt> make_lego_phantom_ct(const LegoPhantomOptions& options = {});

/// The phantom's solid ABS occupancy at a point in the phantom frame (mm). Exposed for tests and
/// for the surface models of later tools.
[[nodiscard]] bool lego_phantom_contains(const Eigen::Vector3d& p_phantom_mm);

[[nodiscard]] std::string_view to_string(PhantomScan scan) noexcept;

}  // namespace ignav::sim
