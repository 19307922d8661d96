// SPDX-License-Identifier: BSD-3-Clause
// A simulated C-arm: radiographs of a CT and of known components (closed meshes of one material
// each) at known poses, as a flat-panel detector records them and a flat field turns them back into
// line integrals. Per pixel: the line integral L (the CT's DRR plus each component's mu times its
// path length), the primary photons I0 exp(-L), scatter (the primary blurred broadly, a fraction of
// it), Poisson counting at the dose, the detector's blur (after the counting, so that its noise is
// correlated as a scintillator's is), electronic noise, the detector's gain and saturation; then
// -log(signal / (gain I0)). The noise-free line integrals come with it as the truth.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "ignav/core/carm.hpp"
#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/xray/component.hpp"
#include "ignav/xray/drr.hpp"

namespace ignav::sim {

struct CarmExposure {
  double photons_per_pixel = 2.0e4;  ///< I0: the unattenuated count per pixel (the dose)
  double scatter_fraction = 0.05;    ///< scatter as a fraction of the primary, blurred by scatter_sigma_mm
  double scatter_sigma_mm = 15.0;    ///< at the detector
  double detector_blur_px = 0.6;     ///< the detector's point spread (Gaussian sigma, pixels)
  double electronic_noise = 5.0;     ///< Gaussian, in photons
  double gain = 1.0;                 ///< counts per photon
  double saturation = 0.0;           ///< the detector's full scale in counts; 0: none
  std::uint32_t seed = 1;
  bool noise = true;                 ///< false: the expected signal (scatter and blur kept, no counting noise)
};

struct PlacedComponent {
  const xray::Component* component = nullptr;
  Rigid3 T_carm_component = Rigid3::Identity();
};

struct SimulatedShot {
  Radiograph radiograph;  ///< what the flat field gives: -log(signal / (gain I0))
  Radiograph truth;       ///< the noise-free line integrals
};

/// The shots of the views; ct may be null (components only). invalid_argument for a view
/// check_view refuses, a dose, blur or fraction that is not positive (or not 0 or more where 0
/// means none), a null component; errors of rendering pass through.
[[nodiscard]] Result<std::vector<SimulatedShot>> simulate_radiographs(const xray::AttenuationVolume* ct, const Rigid3& T_carm_ct,
                                                                      std::span<const PlacedComponent> components, std::span<const CarmView> views,
                                                                      const CarmExposure& exposure = {});

}  // namespace ignav::sim
