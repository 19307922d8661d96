// SPDX-License-Identifier: BSD-3-Clause
// `ignav eval needle-robot`: the robot needle-placement study's validation protocol, in simulation.
// Each group stands the simulated robot on the CT table a little differently (a few degrees and
// millimetres from sim::robot_on_table, as after each set-up); in each, the holder is scanned at
// home and at three known positions, with every distractor (the needle, the steel carriage,
// specks, a stray bead). Each scan's beads are detected and matched (tasks::find_holder), and
// scored against the truth: beads found, labelled correctly, RMS, the error at a needle tip 55 mm
// from the holder's centre. The registered motion (home to each position, from the two scans) is
// compared with the commanded motion (from the joints through the kinematics), both in the home
// holder's frame so that neither needs the robot's placement.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/robot/needle_robot.hpp"

namespace ignav::experiments {

struct NeedleRobotEvalOptions {
  std::size_t groups = 3;
  /// The known positions, each within the limits; home comes first on its own.
  std::vector<robot::Joints> positions{{{6, -4, 9, -2}}, {{-8, 5, -3, 9}}, {{12, 10, 4, 16}}};
  std::array<std::size_t, 3> dimensions{512, 512, 105};  ///< the study's scans
  Eigen::Vector3d spacing_mm{0.390625, 0.390625, 1.25};
  /// The holder as built: each bead this far from its model position (per axis, sd, mm), the
  /// same holder in every scan. 0: a perfect holder, which leaves the scanner's errors alone.
  double bead_build_error_mm = 0.0;
  /// How far a bead may lie from where the match puts its model point; 0: 0.5 mm, or four times
  /// the build error where that is more (a bead built 3.4 sd off, 1 in 100, is still matched).
  double tolerance_mm = 0.0;
  double tip_mm = 55.0;  ///< the needle tip's distance from the holder's centre, along -z
  std::uint32_t seed = 1;
  std::function<void(double)> progress;  ///< the fraction of scans done
};

/// JSON: scans [{group, position, joints_mm, candidates, matched, correct, rms_mm,
/// max_bead_error_mm, tip_error_mm, detect_seconds, baseline {correct, tip_error_mm} (the study's
/// own labelling of the same candidates, study_baseline.hpp), motion {commanded_mm, translation_error_mm,
/// angle_error_deg, tip_error_mm} (not for home)}], summary {scans, all_found, all_correct, rms_mm
/// {mean, sd, max}, baseline_all_correct, tip_error_mm {mean, max}, motion tip_error_mm {mean, max}, angle_error_deg
/// {mean, max}, detect_seconds {mean, max}}, study {rms_mm, seconds_per_scan}, seconds.
/// invalid_argument for no groups, a position outside the limits, an empty grid.
[[nodiscard]] Result<nlohmann::json> run_needle_robot_eval(const NeedleRobotEvalOptions& options);

}  // namespace ignav::experiments
