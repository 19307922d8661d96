// SPDX-License-Identifier: BSD-3-Clause
// `ignav drr`: one digitally reconstructed radiograph per view of a C-arm geometry file, the CT
// where T_carm_ct puts it, each written as DIR/<name>.nrrd (2D float32: the line integral of
// attenuation, mu = 0.02 mm^-1 * max(0, 1 + HU/1000)), with a geometry file beside them that names
// them, so that the folder is a complete set of radiographs for `ignav register xray`.
#pragma once

#include <filesystem>
#include <functional>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/xray/drr.hpp"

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

/// JSON: views [{name, file, columns, rows, max, mean, seconds}], geometry (the written file),
/// seconds. invalid_argument for a pose that is not rigid and for a view that misses the CT
/// (naming it); the files' errors.
[[nodiscard]] Result<nlohmann::json> render_drrs(const DrrTaskOptions& options);

}  // namespace ignav::tasks
