// SPDX-License-Identifier: BSD-3-Clause
// `ignav eval xray-capture`: the 3D-2D registration's capture range on the simulated C-arm. The
// spine phantom's radiographs (simulate_radiographs, with noise and scatter) at a known pose; for
// each initial offset (a translation of offset_mm and a rotation of offset_mm * deg_per_mm about
// the CT's centre, each in a random direction), `trials` registrations from that far away; a
// success is a mean target registration error (over the plan's trajectories' entries and
// targets) below success_mm. The success rate against the offset, as a table and a plot.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

#include <nlohmann/json.hpp>

#include "ignav/core/carm.hpp"
#include "ignav/core/result.hpp"
#include "ignav/sim/simulated_carm.hpp"
#include "ignav/sim/spine_phantom.hpp"
#include "ignav/xray/registration.hpp"

namespace ignav::experiments {

struct XrayCaptureOptions {
  sim::SpinePhantomOptions phantom = [] {
    sim::SpinePhantomOptions p;
    p.first = 13;  // L2 to L4
    p.last = 15;
    p.spacing_mm = Eigen::Vector3d::Constant(2.0);
    p.supersampling = 1;
    return p;
  }();
  std::vector<double> view_angles_deg{0, 90, 40};
  StandardViewGeometry geometry = [] {
    StandardViewGeometry g;
    g.size_px = {128, 128};
    g.pixel_mm = {2.4, 2.4};
    return g;
  }();
  sim::CarmExposure exposure;
  std::vector<double> offsets_mm{0, 5, 10, 15, 20, 25, 30};
  double deg_per_mm = 0.5;  ///< 30 mm with 15 degrees
  int trials = 10;
  double success_mm = 2.0;
  xray::Registration3d2dOptions registration;  ///< its defaults: a 20 mm / 10 degree global stage
  std::uint32_t seed = 1;
  std::filesystem::path plot;  ///< PNG; empty: none
  std::function<void(double)> progress;
};

/// JSON: rows [{offset_mm, offset_deg, trials, successes, success_rate, mtre_mm {median, max}}],
/// views, success_mm, capture_mm (the largest offset with every trial a success), plot, seconds.
[[nodiscard]] Result<nlohmann::json> run_xray_capture_range(const XrayCaptureOptions& options);

}  // namespace ignav::experiments
