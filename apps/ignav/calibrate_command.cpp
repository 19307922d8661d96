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
}

}  // namespace ignav::cli
