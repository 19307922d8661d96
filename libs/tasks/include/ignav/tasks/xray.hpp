// SPDX-License-Identifier: BSD-3-Clause
// `ignav drr`: one digitally reconstructed radiograph per view of a C-arm geometry file, the CT
// where T_carm_ct puts it, each written as DIR/<name>.nrrd (2D float32: the line integral of
// attenuation, mu = 0.02 mm^-1 * max(0, 1 + HU/1000)), with a geometry file beside them that names
// them, so that the folder is a complete set of radiographs for `ignav register xray`.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <nlohmann/json.hpp>

#include "ignav/core/carm.hpp"
#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/volume.hpp"
#include "ignav/sim/simulated_carm.hpp"
#include "ignav/sim/spine_phantom.hpp"
#include "ignav/xray/drr.hpp"
#include "ignav/xray/component.hpp"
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
/// green, for a person to judge. With a component (a closed mesh, xray/component.hpp) it is
/// registered next, on the patient's DRRs at the result, from component_init or, without one,
/// from where the residuals put it (locate_component, then a search twice as wide); it writes
/// T_carm_component.txt and T_ct_component.txt too, and the overlays' edges include it.
struct XrayRegistrationTaskOptions {
  std::filesystem::path ct;
  std::filesystem::path geometry;
  std::filesystem::path init;  ///< T_carm_ct to start from, 4x4 text; empty: the isocentre
  std::filesystem::path out = "xray-registration";
  xray::Registration3d2dOptions registration;
  double mu_water_per_mm = 0.02;
  std::filesystem::path component;       ///< a closed surface mesh (STL, PLY, VTK, OBJ); empty: none
  std::filesystem::path component_init;  ///< T_carm_component to start from; empty: located
  double component_mu_per_mm = 0.18;
  xray::ComponentRegistrationOptions component_registration;
};

/// What a registration works on, read and checked before it starts: the radiographs with their
/// views, the CT and its attenuation, the start (given, or the CT's centre at the views'
/// isocentre), the component and its given start where there is one.
struct XrayInputs {
  std::vector<xray::XrayView> views;
  Volume ct;
  xray::AttenuationVolume mu;
  Rigid3 T_start = Rigid3::Identity();
  std::optional<Eigen::Vector3d> isocentre_mm;  ///< when the start is the isocentre's
  std::optional<xray::Component> component;
  std::optional<Rigid3> T_component_start;      ///< --component-init; none: located
};

/// The files' errors, a view without an image, a component that make_component refuses (naming the
/// file), a component start without a component.
[[nodiscard]] Result<XrayInputs> load_xray_inputs(const XrayRegistrationTaskOptions& options);

/// JSON: T_carm_ct (row-major), T_start, metric, similarity (per view {name, value} and the mean),
/// evaluations, overlays (files), isocentre_mm (when no start was given), seconds; with a
/// component also T_carm_component, T_ct_component and component {start ("given" or "located"),
/// T_start, metric, similarity, evaluations, seconds}.
[[nodiscard]] Result<nlohmann::json> register_xray(const XrayRegistrationTaskOptions& options);
/// The same on inputs already loaded (the options' files other than `out` are not read again);
/// the options' progress callbacks see the patient's search, then the component's.
[[nodiscard]] Result<nlohmann::json> register_xray(const XrayInputs& inputs, const XrayRegistrationTaskOptions& options);

/// What a view's overlay outlines: the CT's DRR at T_carm_ct, plus the component's projection at
/// T_carm_component where the inputs have a component and the pose is given. invalid_argument
/// for a view that is not there (naming the range).
[[nodiscard]] Result<Radiograph> overlay_model(const XrayInputs& inputs, std::size_t view, const Rigid3& T_carm_ct,
                                               const std::optional<Rigid3>& T_carm_component = std::nullopt);

/// A PNG of the radiograph in grey (its 1st to 99th percentile, dense bone dark) with the model's
/// strongest 5 % of edges in green; invalid_argument for images of different sizes.
[[nodiscard]] Result<std::string> overlay_png(const Radiograph& image, const Radiograph& model);

/// The point nearest every view's central ray (from the source through the detector's centre),
/// least squares; invalid_argument for fewer than 2 views or parallel central rays.
[[nodiscard]] Result<Eigen::Vector3d> views_isocentre(const std::vector<CarmView>& views);

/// JSON: views [{name, file, columns, rows, max, mean, seconds}], geometry (the written file),
/// seconds. invalid_argument for a pose that is not rigid and for a view that misses the CT
/// (naming it); the files' errors.
[[nodiscard]] Result<nlohmann::json> render_drrs(const DrrTaskOptions& options);

/// `ignav sim spine-xray`: a complete X-ray dataset with its truth, in `out`: the spine phantom's
/// CT (ct.nrrd) and plan (plan.mrk.json, its pedicle trajectories), the drill guide's mesh
/// (drill_guide.stl), the simulated C-arm's radiographs of both (<view>.nrrd) with geometry.json,
/// truth.json (T_carm_ct, T_carm_component, T_ct_component, the trajectory the guide stands on),
/// and T_carm_component_start.txt: the guide's pose start_mm and start_deg off the truth in random
/// directions, as a robot's kinematics would report it (a start for --component-init). The CT's centre is put at the isocentre and then moved by offset_mm and turned by
/// offset_deg in random directions (pose_seed), so that `ignav register xray` has something to find.
struct SpineXrayTaskOptions {
  std::filesystem::path out;
  sim::SpinePhantomOptions phantom;
  std::vector<double> view_angles_deg{0, 90, 40};  ///< AP, lateral, oblique (names AP, LAT, OBL<angle>)
  StandardViewGeometry geometry;
  std::string guide_on;          ///< a trajectory's label; empty: the middle vertebra's; "none": no guide
  double stand_off_mm = 5.0;
  double roll_deg = 20.0;
  double offset_mm = 5.0;
  double offset_deg = 3.0;
  double start_mm = 5.0;
  double start_deg = 5.0;
  std::uint32_t pose_seed = 1;
  sim::CarmExposure exposure;
};

/// "L2-L4" (or one name, "L3") as the phantom's first and last vertebra indices (T1 = 0 ... L5 = 16);
/// invalid_argument naming the text for anything else or a reversed range.
[[nodiscard]] Result<std::pair<int, int>> parse_vertebra_range(std::string_view text);

/// JSON: ct, plan, mesh and component_start (empty without a guide), geometry, views [{name, file}], truth (the file),
/// guide_trajectory, T_carm_ct, T_carm_component, seconds. invalid_argument for a guide on a
/// trajectory the phantom does not hold (naming those it does), no views, bad phantom options.
[[nodiscard]] Result<nlohmann::json> simulate_spine_xray(const SpineXrayTaskOptions& options);

}  // namespace ignav::tasks
