// SPDX-License-Identifier: BSD-3-Clause
// ignav calibrate camera: Zhang's calibration from images of a checkerboard.
#include <glob.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <opencv2/imgcodecs.hpp>

#include "cli.hpp"
#include "ignav/calibration/camera_calibration.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/tracking/calibration_check.hpp"
#include "ignav/tracking/detection.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct CameraCommand {
  std::string images;
  std::string board;
  double square_mm = 0.0;
  std::filesystem::path out;
  Common common;
};

Result<std::vector<std::string>> expand(const std::string& pattern) {
  glob_t g{};
  const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
  std::vector<std::string> files;
  if (rc == 0) {
    for (std::size_t i = 0; i < g.gl_pathc; ++i) files.emplace_back(g.gl_pathv[i]);
  }
  globfree(&g);
  if (files.empty()) return fail(Errc::not_found, fmt::format("--images '{}' matches no file", pattern));
  std::sort(files.begin(), files.end());
  return files;
}

Result<json> run_camera(const CameraCommand& c) {
  auto board = parse_board(c.board);
  if (!board) return std::unexpected(board.error());
  if (board->check) return fail(Errc::invalid_argument, "--board check is the check pattern: use ignav calibrate camera-check");
  if (board->charuco && !(board->marker_mm < c.square_mm)) {
    return fail(Errc::invalid_argument, fmt::format("--board {}: the marker ({} mm) must be smaller than the square (--square-mm {})",
                                                    c.board, board->marker_mm, c.square_mm));
  }
  if (!(c.square_mm > 0) || !std::isfinite(c.square_mm)) {
    return fail(Errc::invalid_argument, fmt::format("--square-mm {} must be a positive length", c.square_mm));
  }
  auto files = expand(c.images);
  if (!files) return std::unexpected(files.error());

  std::vector<Eigen::Vector3d> p_board;
  for (int r = 0; r < board->rows; ++r) {
    for (int k = 0; k < board->cols; ++k) p_board.emplace_back(k * c.square_mm, r * c.square_mm, 0.0);
  }
  std::vector<calibration::CalibrationView> views;
  json rejected = json::array();
  int width = 0, height = 0;
  ProgressBar bar("detecting corners", c.common);
  for (std::size_t i = 0; i < files->size(); ++i) {
    bar.update(static_cast<double>(i) / static_cast<double>(files->size()));
    const std::string& file = (*files)[i];
    const cv::Mat image = cv::imread(file, cv::IMREAD_GRAYSCALE);
    if (image.empty()) {
      rejected.push_back({{"image", file}, {"reason", "not a readable image"}});
      continue;
    }
    if (width == 0) {
      width = image.cols;
      height = image.rows;
    } else if (image.cols != width || image.rows != height) {
      rejected.push_back({{"image", file}, {"reason", fmt::format("{}x{} px, but the first image is {}x{}", image.cols, image.rows, width, height)}});
      continue;
    }
    if (board->charuco) {
      // A ChArUco view may show part of the board: every corner seen counts.
      auto seen = tracking::detect_charuco(image, tracking::CharucoBoardSpec{board->cols, board->rows, c.square_mm,
                                                                              board->marker_mm, board->dictionary});
      if (!seen) {
        rejected.push_back({{"image", file}, {"reason", seen.error().message}});
        continue;
      }
      if (seen->ids.size() < 6) {
        rejected.push_back({{"image", file}, {"reason", fmt::format("only {} ChArUco corners placed; at least 6 are needed", seen->ids.size())}});
        continue;
      }
      views.push_back(calibration::CalibrationView{file, seen->p_board_mm, seen->pixels});
      continue;
    }
    auto corners = tracking::detect_checkerboard(image, board->cols, board->rows);
    if (!corners) {
      rejected.push_back({{"image", file}, {"reason", corners.error().message}});
      continue;
    }
    views.push_back(calibration::CalibrationView{file, p_board, std::move(*corners)});
  }
  bar.update(1.0);
  auto result = calibration::calibrate_camera(views, width, height);
  if (!result) {
    std::string why;
    for (const auto& r : rejected) why += fmt::format("; {}: {}", r["image"].get<std::string>(), r["reason"].get<std::string>());
    return fail(result.error(), fmt::format("{} of {} images usable{}: ", views.size(), files->size(), why));
  }
  if (!c.out.empty()) {
    io::CameraIntrinsics intrinsics;
    intrinsics.image_width = width;
    intrinsics.image_height = height;
    intrinsics.K = result->K;
    intrinsics.distortion = result->distortion;
    intrinsics.rms_px = result->rms_px;
    if (auto ok = io::write_camera_intrinsics(c.out, intrinsics); !ok) return std::unexpected(ok.error());
  }
  json used = json::array();
  for (std::size_t v = 0; v < views.size(); ++v) used.push_back({{"image", views[v].name}, {"rms_px", result->view_rms_px[v]}});
  return json{{"fx", result->K(0, 0)},
              {"fy", result->K(1, 1)},
              {"cx", result->K(0, 2)},
              {"cy", result->K(1, 2)},
              {"distortion", result->distortion},
              {"rms_px", result->rms_px},
              {"image_size", {width, height}},
              {"views_used", used},
              {"views_rejected", rejected},
              {"sigma_fx_fy_cx_cy_px", {result->sigma_fx_fy_cx_cy_px(0), result->sigma_fx_fy_cx_cy_px(1),
                                        result->sigma_fx_fy_cx_cy_px(2), result->sigma_fx_fy_cx_cy_px(3)}}};
}

struct CheckCommand {
  std::filesystem::path intrinsics;
  std::string images;
  sim::CheckPattern pattern;
  tracking::CheckThresholds thresholds;
  Common common;
};

Result<json> run_check(const CheckCommand& c) {
  auto intrinsics = io::read_camera_intrinsics(c.intrinsics);
  if (!intrinsics) return std::unexpected(intrinsics.error());
  if (!(c.thresholds.max_distance_error_mm > 0) || !(c.thresholds.max_angle_error_deg > 0)) {
    return fail(Errc::invalid_argument, fmt::format("thresholds {} mm and {} deg must be positive", c.thresholds.max_distance_error_mm,
                                                    c.thresholds.max_angle_error_deg));
  }
  if (auto sheet = sim::check_pattern_sheet(c.pattern, Rigid3::Identity()); !sheet) return std::unexpected(sheet.error());
  auto files = expand(c.images);
  if (!files) return std::unexpected(files.error());
  std::vector<tracking::CheckView> views;
  json used = json::array(), rejected = json::array();
  for (const std::string& file : *files) {
    const cv::Mat image = cv::imread(file, cv::IMREAD_GRAYSCALE);
    if (image.empty()) {
      rejected.push_back({{"image", file}, {"reason", "not a readable image"}});
      continue;
    }
    auto v = tracking::check_view(image, *intrinsics, c.pattern);
    if (!v) {
      rejected.push_back({{"image", file}, {"reason", v.error().message}});
      continue;
    }
    v->name = file;
    used.push_back({{"image", file}, {"distance_mm", v->distance_mm}, {"distance_error_mm", v->distance_error_mm},
                    {"angle_error_deg", v->angle_error_deg}, {"rms_px", v->rms_px}});
    views.push_back(*v);
  }
  auto summary = tracking::summarize_check(views, c.thresholds);
  if (!summary) {
    std::string why;
    for (const auto& r : rejected) why += fmt::format("; {}: {}", r["image"].get<std::string>(), r["reason"].get<std::string>());
    return fail(summary.error(), fmt::format("none of {} images shows the check pattern{}: ", files->size(), why));
  }
  return json{{"pass", summary->pass},
              {"median_distance_error_mm", summary->median_distance_error_mm},
              {"max_distance_error_mm", summary->max_distance_error_mm},
              {"median_angle_error_deg", summary->median_angle_error_deg},
              {"max_angle_error_deg", summary->max_angle_error_deg},
              {"max_distance_error_allowed_mm", c.thresholds.max_distance_error_mm},
              {"max_angle_error_allowed_deg", c.thresholds.max_angle_error_deg},
              {"printed_distance_mm", c.pattern.distance_mm},
              {"advice", summary->advice},
              {"views_used", used},
              {"views_rejected", rejected}};
}

}  // namespace

void add_calibrate_command(CLI::App& app, int& exit_code) {
  auto* calibrate = app.add_subcommand("calibrate", "calibrate a camera (more calibrations follow)");
  calibrate->require_subcommand(1);
  auto* camera = calibrate->add_subcommand("camera", "camera intrinsics and distortion from checkerboard or ChArUco images (Zhang)");
  auto c = std::make_shared<CameraCommand>();
  camera->add_option("--images", c->images, "image files, a glob in quotes: 'calib/*.png'")->required();
  camera->add_option("--board", c->board, "chessboard:COLSxROWS (inner corners) | charuco:SQUARESXxSQUARESY:MARKER_MM[:DICT]")
      ->required();
  camera->add_option("--square-mm", c->square_mm, "edge of one square, measured on the print")->required();
  camera->add_option("-o,--output", c->out, "write the intrinsics (OpenCV YAML .yml or JSON .json)");
  add_common(*camera, c->common);
  camera->footer("Examples:\n  ignav calibrate camera --images 'calib/*.png' --board chessboard:9x6 --square-mm 25 -o camera.yml\n"
                 "  ignav calibrate camera --images 'calib/*.png' --board charuco:7x5:22:DICT_4X4_50 --square-mm 30 -o camera.yml");
  camera->callback([c, &exit_code] {
    conclude("calibrate camera", run_camera(*c), c->common, exit_code, [&](const json& r) {
      fmt::print("fx {:.3f}  fy {:.3f}  cx {:.3f}  cy {:.3f} px\n", r["fx"].get<double>(), r["fy"].get<double>(),
                 r["cx"].get<double>(), r["cy"].get<double>());
      fmt::print("distortion {}\n", fmt::join(r["distortion"].get<std::vector<double>>(), " "));
      fmt::print("RMS reprojection error {:.3f} px over {} views\n", r["rms_px"].get<double>(), r["views_used"].size());
      for (const auto& v : r["views_used"]) {
        fmt::print("  {:<40} {:.3f} px\n", v["image"].get<std::string>(), v["rms_px"].get<double>());
      }
      for (const auto& v : r["views_rejected"]) {
        fmt::print("  {:<40} not used: {}\n", v["image"].get<std::string>(), v["reason"].get<std::string>());
      }
      if (!c->out.empty()) fmt::print("wrote {}\n", c->out.string());
    });
  });

  auto* check = calibrate->add_subcommand("camera-check", "check a calibration with the printed check pattern: distance and angle errors");
  auto k = std::make_shared<CheckCommand>();
  check->add_option("--intrinsics", k->intrinsics, "camera.yml to check")->required();
  check->add_option("--images", k->images, "images of the check pattern, a glob in quotes")->required();
  check->add_option("--dictionary", k->pattern.dictionary, "the pattern's dictionary")->capture_default_str();
  check->add_option("--id-a", k->pattern.id_a, "left marker")->capture_default_str();
  check->add_option("--id-b", k->pattern.id_b, "right marker (turned 90 degrees)")->capture_default_str();
  check->add_option("--marker-mm", k->pattern.marker_mm, "marker edge, measured on the print")->capture_default_str();
  check->add_option("--distance-mm", k->pattern.distance_mm, "between the markers' centres, measured on the print")->capture_default_str();
  check->add_option("--max-distance-error-mm", k->thresholds.max_distance_error_mm, "pass limit on the median")->capture_default_str();
  check->add_option("--max-angle-error-deg", k->thresholds.max_angle_error_deg, "pass limit on the median")->capture_default_str();
  add_common(*check, k->common);
  check->footer("Example:\n  ignav print check-pattern -o check.png      # print at 100 %, measure it\n"
                "  ignav calibrate camera-check --intrinsics camera.yml --images 'check/*.png'");
  check->callback([k, &exit_code] {
    conclude("calibrate camera-check", run_check(*k), k->common, exit_code, [&](const json& r) {
      for (const auto& v : r["views_used"]) {
        fmt::print("  {:<40} distance {:8.2f} mm ({:+.2f}), angle error {:.2f} deg\n", v["image"].get<std::string>(),
                   v["distance_mm"].get<double>(), v["distance_error_mm"].get<double>(), v["angle_error_deg"].get<double>());
      }
      for (const auto& v : r["views_rejected"]) {
        fmt::print("  {:<40} not used: {}\n", v["image"].get<std::string>(), v["reason"].get<std::string>());
      }
      fmt::print("median distance error {:.2f} mm (limit {:.2f}), median angle error {:.2f} deg (limit {:.2f}): {}\n",
                 r["median_distance_error_mm"].get<double>(), r["max_distance_error_allowed_mm"].get<double>(),
                 r["median_angle_error_deg"].get<double>(), r["max_angle_error_allowed_deg"].get<double>(),
                 r["pass"].get<bool>() ? "PASS" : "FAIL");
      if (!r["pass"].get<bool>()) fmt::print("{}\n", r["advice"].get<std::string>());
    });
  });
}

}  // namespace ignav::cli
