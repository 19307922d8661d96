// SPDX-License-Identifier: BSD-3-Clause
// `ignav eval xray-robot`: the X-ray guided robot study in simulation. A UR5 (its twin built off
// the nominal parameters) holds the drill guide on its flange, beside the spine phantom; the
// simulated C-arm images both.
//
// Calibration: the robot moves the guide to `calibration_poses` random poses in a cube of
// calibration_cube_mm (turned up to calibration_tilt_deg); at each, known-component registration
// on `calibration_views` radial views gives T_carm_guide, and the eight hand-eye solvers of the
// calibration module give X = T_flange_guide, each with its leave-one-out error; the one with the
// smallest mean leave-one-out error is used.
//
// Guidance, per trajectory: the C-arm at the vertebra (its placement unknown), the robot holding
// the guide on an approach pose 20 mm back along the path; three views; the patient registered
// (3D-2D, about the isocentre), then the guide (known component) on the patient's DRRs; the robot
// located in the C-arm frame, T_carm_base = T_carm_guide X^-1 G^-1; the desired flange pose (the
// study's eq. 3) T_base_flange = T_carm_base^-1 T_carm_ct T_ct_guide X^-1, commanded through the
// nominal inverse kinematics; the guide where the twin really puts it, against the plan: TRE_x
// (the tip, mm) and TRE_phi (the axis, degrees).
//
// The baseline, optical-tracker guidance: fiducials around the lumbar spine only (L1 to L5)
// localised in the CT and with a tracked pointer (each with its FLE) and registered point to
// point; the guide's marker calibrated by pivoting (the tip) and spinning (the axis); the robot
// servoed until the tracked guide matches the plan, so that the guide ends where the tracker's
// errors put it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ignav/core/carm.hpp"
#include "ignav/core/result.hpp"
#include "ignav/sim/simulated_carm.hpp"

namespace ignav::experiments {

struct XrayRobotOptions {
  std::vector<std::string> trajectories;  ///< labels ("L3 left"); empty: all 17, T1 to L5
  double ct_spacing_mm = 1.5;
  std::vector<double> guidance_angles_deg{0, 90, 40};
  StandardViewGeometry guidance_geometry = [] {
    StandardViewGeometry g;
    g.size_px = {256, 256};
    g.pixel_mm = {1.2, 1.2};
    return g;
  }();
  int calibration_poses = 32;
  double calibration_cube_mm = 50.0;
  double calibration_tilt_deg = 15.0;
  int calibration_views = 8;  ///< radial, over 180 degrees
  StandardViewGeometry calibration_geometry = [] {
    StandardViewGeometry g;
    g.size_px = {160, 160};
    g.pixel_mm = {1.6, 1.6};
    return g;
  }();
  sim::CarmExposure exposure;
  double stand_off_mm = 5.0;
  /// How far off the truth the registrations start: the C-arm's and the robot's own idea of
  /// where the patient and the guide are.
  double patient_start_mm = 5.0, patient_start_deg = 3.0;
  /// The patient's global stage: narrower than register_3d2d's default 20 mm, since a spine looks
  /// alike one level (about 26 mm) up or down; the default let T8's registration jump a level.
  double patient_search_mm = 10.0, patient_search_deg = 5.0;
  double guide_start_mm = 5.0, guide_start_deg = 5.0;
  double arm_length_sd_mm = 0.1;    ///< the twin's DH lengths off the nominal ones
  double arm_angle_sd_rad = 3e-4;   ///< and its angles
  double tracker_fle_mm = 0.25;     ///< per marker, per axis (RMS over the three: 0.43)
  double ct_fle_mm = 0.4;           ///< the fiducials' localisation in the CT
  std::uint32_t seed = 1;
  std::filesystem::path tip_plot, axis_plot;  ///< PNGs; empty: none
  std::function<void(double, const std::string&)> progress;  ///< the fraction done, and what runs
};

/// JSON: calibration {poses, views, methods [{method, X_tip_error_mm, X_axis_error_deg,
/// leave_one_out_mm {mean, max}}], used}, trajectories [{label, kc {tip_mm, axis_deg,
/// patient_target_mm (the registered CT's error at the trajectory's target), guide_tip_mm (the
/// registered guide's), patient_seconds, guide_seconds}, tracker {tip_mm, axis_deg}}], summary {kc, tracker: each
/// tip_mm and axis_deg {mean, sd, max}}, targets {tip_mm 1.5, axis_deg 1, met}, study (its numbers),
/// plots, seconds. invalid_argument for an unknown trajectory (naming those there are) or bad counts.
[[nodiscard]] Result<nlohmann::json> run_xray_robot_eval(const XrayRobotOptions& options);

}  // namespace ignav::experiments
