// SPDX-License-Identifier: BSD-3-Clause
// `ignav drr`: one digitally reconstructed radiograph per view of a C-arm geometry file, the CT
// where T_carm_ct puts it, each written as DIR/<name>.nrrd (2D float32: the line integral of
// attenuation, mu = 0.02 mm^-1 * max(0, 1 + HU/1000)), with a geometry file beside them that names
// them, so that the folder is a complete set of radiographs for `ignav register xray`.
#pragma once

#include <filesystem>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/xray/drr.hpp"
#include "ignav/xray/registration.hpp"

namespace ignav::tasks {

struct DrrTaskOptions {
  std::filesystem::path ct;
  std::filesystem::path geometry;  ///< views (io/carm_io.hpp)
  std::filesystem::path pose;      ///< T_carm_ct, 4x4 text (mm)
  std::filesystem::path out;       ///< a folder, created if missing
  xray::DrrOptions drr;
  double mu_water_per_mm = 0.02;
  std::function<void(double)> progress;  ///< the fraction of views done
};

/// `ignav register xray`: the CT registered to the radiographs of a geometry file (each view's
/// `image`, beside the file), xray/registration.hpp. Without a start, the CT's centre is put at the
/// views' isocentre (the point nearest every view's central ray). Writes, into `out`, T_carm_ct.txt
/// and per view <name>_overlay.png: the radiograph in grey with the DRR's edges at the result in
/// green, for a person to judge.
struct XrayRegistrationTaskOptions {
  std::filesystem::path ct;
  std::filesystem::path geometry;
  std::filesystem::path init;  ///< T_carm_ct to start from, 4x4 text; empty: the isocentre
  std::filesystem::path out = "xray-registration";
  xray::Registration3d2dOptions registration;
  double mu_water_per_mm = 0.02;
};

/// JSON: T_carm_ct (row-major), T_start, metric, similarity (per view {name, value} and the mean),
/// evaluations, overlays (files), isocentre_mm (when no start was given), seconds.
[[nodiscard]] Result<nlohmann::json> register_xray(const XrayRegistrationTaskOptions& options);

/// The point nearest every view's central ray (from the source through the detector's centre),
/// least squares; invalid_argument for fewer than 2 views or parallel central rays.
[[nodiscard]] Result<Eigen::Vector3d> views_isocentre(const std::vector<CarmView>& views);

/// JSON: views [{name, file, columns, rows, max, mean, seconds}], geometry (the written file),
/// seconds. invalid_argument for a pose that is not rigid and for a view that misses the CT
/// (naming it); the files' errors.
[[nodiscard]] Result<nlohmann::json> render_drrs(const DrrTaskOptions& options);

}  // namespace ignav::tasks
