// SPDX-License-Identifier: BSD-3-Clause
// Conventions shared by every ignav command: exit codes, one JSON object with --json, a progress
// bar on stderr only when it is a terminal, one clear line on stderr for errors.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/core/statistics.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/tasks/options.hpp"
#include "ignav/tracking/camera_tracker.hpp"

namespace ignav::cli {

enum ExitCode : int { kOk = 0, kInternal = 1, kBadInput = 2 };

/// Options every command has.
struct Common {
  bool json = false;
  bool quiet = false;
};

void add_common(CLI::App& command, Common& common);

/// Prints "ignav <command>: <message>" on stderr and returns the exit code for the error's kind.
int report(std::string_view command, const Error& error);

/// Prints exactly one JSON object on stdout.
void print_json(const nlohmann::json& object);

/// Ends a command: an error is reported on stderr (and sets exit_code); a result is printed as one
/// JSON object with --json, else handed to `human` for the summary (nothing with --quiet).
template <class Human>
void conclude(std::string_view command, const Result<nlohmann::json>& result, const Common& common, int& exit_code,
              Human&& human) {
  if (!result) {
    exit_code = report(command, result.error());
    return;
  }
  if (common.json) {
    print_json(*result);
  } else if (!common.quiet) {
    human(*result);
  }
}

/// A one-line progress bar on stderr; silent when stderr is not a terminal or with --quiet.
class ProgressBar {
 public:
  ProgressBar(std::string label, const Common& common);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  void update(double fraction);

 private:
  std::string label_;
  bool enabled_;
  int last_percent_ = -1;
};

using tasks::parse_triplet;

using io::json_xyz;
using io::to_json_row_major;
using io::write_json_file;

using tasks::BoardSpec;
using tasks::parse_board;

using tasks::parse_size;


/// A camera tracker as `ignav track` and `ignav navigate` open it: camera is INDEX, DEVICE,
/// VIDEO, 'GLOB', a folder, or sim (the simulated webcam); intrinsics may be empty with sim.
struct CameraTrackerArgs {
  std::string camera;
  std::filesystem::path intrinsics;
  std::filesystem::path tools;
  std::string reference;
  bool realtime = false;
  std::string size;
  double fps = 0;
  bool filter = false;
};
[[nodiscard]] Result<std::unique_ptr<tracking::CameraTracker>> make_camera_tracker(const CameraTrackerArgs& args);

// Commands (one file each).
/// A number from lo to hi (above lo when lo_open), finite: CLI11's Range lets NaN through. The
/// error names the value and the range; CLI11 prefixes the option's name.
[[nodiscard]] CLI::Validator finite_range(double lo, double hi, bool lo_open = false);
/// Every floating-point option of app and its subcommands refuses NaN and Inf ("--x nan").
void refuse_non_finite_numbers(CLI::App& app);

void add_info_command(CLI::App& app, int& exit_code);
void add_convert_command(CLI::App& app, int& exit_code);
void add_sim_command(CLI::App& app, int& exit_code);
void add_calibrate_command(CLI::App& app, int& exit_code);
void add_track_command(CLI::App& app, int& exit_code);
void add_print_command(CLI::App& app, int& exit_code);
void add_eval_command(CLI::App& app, int& exit_code);
void add_register_command(CLI::App& app, int& exit_code);
void add_detect_command(CLI::App& app, int& exit_code);
void add_drr_command(CLI::App& app, int& exit_code);
void add_laser_command(CLI::App& app, int& exit_code);
/// `register xray`, beside `register points` and `register surface`.
void add_xray_registration(CLI::App& reg, int& exit_code);
void add_spine_xray(CLI::App& sim_cmd, int& exit_code);
void add_robot_command(CLI::App& app, int& exit_code);
void add_bench_command(CLI::App& app, int& exit_code);
void add_plan_command(CLI::App& app, int& exit_code);
void add_navigate_command(CLI::App& app, int& exit_code);

}  // namespace ignav::cli
