// SPDX-License-Identifier: BSD-3-Clause
// `ignav sim`: the simulated twins written to files with their ground truth, each a report (JSON).
//   phantom  the LEGO phantom's CT (aligned or tilted scan) with its fiducials and targets
//   tracker  an optical tracker's recording of a pointer (pivot, dwell, trace or free motion)
//   camera   a webcam's views of a calibration board, or tracking frames of marker tools
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/sim/lego_phantom.hpp"
#include "ignav/sim/needle_holder.hpp"
#include "ignav/tasks/options.hpp"

namespace ignav::tasks {

struct PhantomOptions {
  std::string scan = "aligned";
  std::string spacing;
  std::filesystem::path out;
  std::filesystem::path truth;
  std::filesystem::path fiducials;
  sim::LegoPhantomOptions options;
  std::function<void(double)> progress;  ///< the fraction done
};

struct TrackerRecordingOptions {
  std::string motion = "pivot";
  double duration_s = 20.0;
  double rate_hz = 60.0;
  std::string fle_mm = "0.25";
  double dropout = 0.0;
  double latency_ms = 0.0;
  double jitter_ms = 0.0;
  std::uint32_t seed = 1;
  bool realtime = false;
  std::filesystem::path out;
  std::filesystem::path truth;
  std::function<void(double)> progress;  ///< the fraction done
};

struct CameraImagesOptions {
  std::string board = "chessboard:9x6";
  double square_mm = 25.0;
  int views = 12;
  std::string size = "640x480";
  double fov_deg = 60.0;
  double noise = 2.0;
  double blur_px = 0.0;
  std::uint32_t seed = 1;
  std::filesystem::path tools;  // set: render tracking frames of these tools instead of a board
  std::string reference;
  double rate_hz = 30.0;
  std::filesystem::path out;
  std::function<void(double)> progress;  ///< the fraction done
};

/// The needle holder's CT with every distractor (sim/needle_holder.hpp), its bead model (x y z
/// text, holder frame) and the truth (T_lps_holder, the beads and distractors in LPS; with the robot,
/// T_lps_robot and the joints).
/// At the robot's pose: with `joints`, or with `robot` (the joints read from a robot server, which
/// must be at rest), the holder is where the simulated robot puts it, T_lps_robot * holder_pose(q),
/// the robot standing where T_lps_robot says (sim::robot_on_table by default).
struct NeedleHolderCtTaskOptions {
  sim::NeedleHolderCtOptions scene;
  std::optional<robot::Joints> joints;
  std::optional<Endpoint> robot;
  std::optional<Rigid3> T_lps_robot;
  std::filesystem::path out;    ///< the CT (.nrrd, .nii, .nii.gz, .mha)
  std::filesystem::path model;  ///< the bead model, when given
  std::filesystem::path truth;  ///< JSON, when given
};

[[nodiscard]] Result<nlohmann::json> simulate_phantom(PhantomOptions options);
[[nodiscard]] Result<nlohmann::json> simulate_needle_holder(const NeedleHolderCtTaskOptions& options);
[[nodiscard]] Result<nlohmann::json> simulate_tracker_recording(const TrackerRecordingOptions& options);
[[nodiscard]] Result<nlohmann::json> simulate_camera_images(const CameraImagesOptions& options);

}  // namespace ignav::tasks
