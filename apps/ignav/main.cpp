// SPDX-License-Identifier: BSD-3-Clause
// ignav: the one command-line tool. `ignav <command> [<sub>] ...`, --help at every level.
#include <csignal>
#include <cstdio>
#include <exception>

#include <fmt/format.h>
#include <opencv2/core/utils/logger.hpp>

#include "cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"ignav: image-guided navigation toolkit (tracking, calibration, registration, navigation)"};
  app.set_version_flag("--version", "ignav 0.1.0");
  app.require_subcommand(1);
  // OpenCV's backends (GStreamer, V4L) log warnings on stderr; ignav reports failures itself, in one line.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  int exit_code = ignav::cli::kOk;
  ignav::cli::add_info_command(app, exit_code);
  ignav::cli::add_convert_command(app, exit_code);
  ignav::cli::add_sim_command(app, exit_code);
  ignav::cli::add_calibrate_command(app, exit_code);
  ignav::cli::add_track_command(app, exit_code);
  ignav::cli::add_print_command(app, exit_code);
  ignav::cli::add_eval_command(app, exit_code);
  ignav::cli::add_register_command(app, exit_code);
  ignav::cli::add_detect_command(app, exit_code);
  ignav::cli::add_drr_command(app, exit_code);
  ignav::cli::add_laser_command(app, exit_code);
  ignav::cli::add_robot_command(app, exit_code);
  ignav::cli::add_bench_command(app, exit_code);
  ignav::cli::add_plan_command(app, exit_code);
  ignav::cli::add_navigate_command(app, exit_code);
  ignav::cli::refuse_non_finite_numbers(app);
  // A write past a file size limit (ulimit -f) fails with EFBIG, reported by the writer, instead of
  // the signal ending the process with a partial temporary file left behind.
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // Usage errors: one clear line and exit 2, whatever CLI11's own code would be.
    fmt::print(stderr, "ignav: {} (see ignav --help)\n", e.what());
    return ignav::cli::kBadInput;
  } catch (const ignav::ContractViolation& e) {
    fmt::print(stderr, "ignav: internal error: {}\n", e.what());
    return ignav::cli::kInternal;
  } catch (const std::exception& e) {
    fmt::print(stderr, "ignav: internal error: {}\n", e.what());
    return ignav::cli::kInternal;
  }
  return exit_code;
}
