// SPDX-License-Identifier: BSD-3-Clause
// ignav print marker | chessboard | charuco | check-pattern: printable PNGs at an exact physical size (print at 100 % scale).
#include <cmath>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli.hpp"
#include "ignav/sim/simulated_camera.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct PrintCommand {
  std::string dictionary = "DICT_4X4_50";
  std::vector<int> ids{0};
  double size_mm = 50.0;
  int cols = 9;
  int rows = 6;
  double square_mm = 20.0;  // 9x6 inner corners then fit A4 landscape with their margins
  double dpi = 300.0;
  int squares_x = 7;
  int squares_y = 5;
  double marker_mm = 22.0;
  double charuco_square_mm = 30.0;
  tracking::CheckPattern check;
  std::filesystem::path out;
  Common common;
};

/// The sheet texture resampled so that one pixel is 25.4 / dpi mm (nearest neighbour: crisp edges).
Result<json> write_sheet(const sim::PrintedSheet& sheet, const PrintCommand& c, std::string_view what) {
  if (!(c.dpi >= 72 && c.dpi <= 2400)) return fail(Errc::invalid_argument, fmt::format("--dpi {} must be 72..2400", c.dpi));
  const int w = static_cast<int>(std::lround(sheet.width_mm / 25.4 * c.dpi));
  const int h = static_cast<int>(std::lround(sheet.height_mm / 25.4 * c.dpi));
  cv::Mat image;
  cv::resize(sheet.texture, image, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
  // A 10 mm white margin round the sheet, so that printers that cannot print to the edge keep it.
  const int margin = static_cast<int>(std::lround(10.0 / 25.4 * c.dpi));
  cv::copyMakeBorder(image, image, margin, margin, margin, margin, cv::BORDER_CONSTANT, cv::Scalar(255));
  if (!cv::imwrite(c.out.string(), image)) return fail(Errc::io, fmt::format("{}: cannot write the image", c.out.string()));
  return json{{"image", c.out.string()}, {"what", what}, {"pixels", {image.cols, image.rows}}, {"dpi", c.dpi},
              {"printed_mm", {image.cols * 25.4 / c.dpi, image.rows * 25.4 / c.dpi}}};
}

void finish(const Result<json>& result, const PrintCommand& c, std::string_view command, int& exit_code) {
  conclude(command, result, c.common, exit_code, [&](const json& r) {
    fmt::print("wrote {} ({}): {} x {} px; print at 100 % scale ({:.0f} dpi) for {:.1f} x {:.1f} mm, then measure it\n",
               c.out.string(), r["what"].get<std::string>(), r["pixels"][0].get<int>(), r["pixels"][1].get<int>(), c.dpi,
               r["printed_mm"][0].get<double>(), r["printed_mm"][1].get<double>());
  });
}

}  // namespace

void add_print_command(CLI::App& app, int& exit_code) {
  auto* print = app.add_subcommand("print", "printable markers and calibration boards at an exact size");
  print->require_subcommand(1);
  auto c = std::make_shared<PrintCommand>();

  auto* marker = print->add_subcommand("marker", "one ArUco marker (the black square is --size-mm wide)");
  marker->add_option("--dictionary", c->dictionary, "OpenCV dictionary")->capture_default_str();
  marker->add_option("--id", c->ids, "marker id")->expected(1);
  marker->add_option("--size-mm", c->size_mm, "edge of the black square")->check(finite_range(0, 2000, true))->capture_default_str();
  marker->add_option("--dpi", c->dpi, "printer resolution")->check(finite_range(0, 4800, true))->capture_default_str();
  marker->add_option("-o,--output", c->out, "PNG file")->required();
  add_common(*marker, c->common);
  marker->callback([c, &exit_code] {
    auto sheet = sim::aruco_marker_sheet(c->dictionary, c->ids.front(), c->size_mm, Rigid3::Identity());
    if (!sheet) {
      exit_code = report("print marker", sheet.error());
      return;
    }
    finish(write_sheet(*sheet, *c, fmt::format("{} id {}, {} mm", c->dictionary, c->ids.front(), c->size_mm)), *c,
           "print marker", exit_code);
  });

  auto* board = print->add_subcommand("chessboard", "a checkerboard for ignav calibrate camera");
  board->add_option("--cols", c->cols, "inner corners across")->check(finite_range(2, 1000))->capture_default_str();
  board->add_option("--rows", c->rows, "inner corners down")->check(finite_range(2, 1000))->capture_default_str();
  board->add_option("--square-mm", c->square_mm, "edge of one square")->check(finite_range(0, 1000, true))->capture_default_str();
  board->add_option("--dpi", c->dpi, "printer resolution")->check(finite_range(0, 4800, true))->capture_default_str();
  board->add_option("-o,--output", c->out, "PNG file")->required();
  add_common(*board, c->common);
  board->callback([c, &exit_code] {
    auto sheet = sim::checkerboard_sheet(c->cols, c->rows, c->square_mm, Rigid3::Identity());
    if (!sheet) {
      exit_code = report("print chessboard", sheet.error());
      return;
    }
    finish(write_sheet(*sheet, *c, fmt::format("chessboard:{}x{}, {} mm squares", c->cols, c->rows, c->square_mm)), *c,
           "print chessboard", exit_code);
  });

  auto* charuco = print->add_subcommand("charuco", "a ChArUco board for ignav calibrate camera (OpenCV 4.6 layout)");
  charuco->add_option("--squares-x", c->squares_x, "squares across")->check(finite_range(2, 1000))->capture_default_str();
  charuco->add_option("--squares-y", c->squares_y, "squares down")->check(finite_range(2, 1000))->capture_default_str();
  charuco->add_option("--square-mm", c->charuco_square_mm, "edge of one square")->check(finite_range(0, 1000, true))->capture_default_str();
  charuco->add_option("--marker-mm", c->marker_mm, "edge of each marker")->check(finite_range(0, 2000, true))->capture_default_str();
  charuco->add_option("--dictionary", c->dictionary, "OpenCV dictionary")->capture_default_str();
  charuco->add_option("--dpi", c->dpi, "printer resolution")->check(finite_range(0, 4800, true))->capture_default_str();
  charuco->add_option("-o,--output", c->out, "PNG file")->required();
  add_common(*charuco, c->common);
  charuco->footer("Then: ignav calibrate camera --board charuco:7x5:22:DICT_4X4_50 --square-mm 30 ...");
  charuco->callback([c, &exit_code] {
    auto sheet = sim::charuco_board_sheet(c->squares_x, c->squares_y, c->charuco_square_mm, c->marker_mm, c->dictionary, Rigid3::Identity());
    if (!sheet) {
      exit_code = report("print charuco", sheet.error());
      return;
    }
    finish(write_sheet(*sheet, *c, fmt::format("charuco:{}x{}:{}:{}, {} mm squares", c->squares_x, c->squares_y, c->marker_mm,
                                               c->dictionary, c->charuco_square_mm)),
           *c, "print charuco", exit_code);
  });

  auto* check = print->add_subcommand("check-pattern", "the calibration check pattern for ignav calibrate camera-check");
  check->add_option("--dictionary", c->check.dictionary, "OpenCV dictionary")->capture_default_str();
  check->add_option("--id-a", c->check.id_a, "left marker")->capture_default_str();
  check->add_option("--id-b", c->check.id_b, "right marker (turned 90 degrees)")->capture_default_str();
  check->add_option("--marker-mm", c->check.marker_mm, "marker edge")->check(finite_range(0, 2000, true))->capture_default_str();
  check->add_option("--distance-mm", c->check.distance_mm, "between the markers' centres")->check(finite_range(0, 10000, true))->capture_default_str();
  check->add_option("--dpi", c->dpi, "printer resolution")->check(finite_range(0, 4800, true))->capture_default_str();
  check->add_option("-o,--output", c->out, "PNG file")->required();
  add_common(*check, c->common);
  check->callback([c, &exit_code] {
    auto sheet = sim::check_pattern_sheet(c->check, Rigid3::Identity());
    if (!sheet) {
      exit_code = report("print check-pattern", sheet.error());
      return;
    }
    finish(write_sheet(*sheet, *c, fmt::format("check pattern: ids {} and {}, {} mm markers {} mm apart", c->check.id_a,
                                               c->check.id_b, c->check.marker_mm, c->check.distance_mm)),
           *c, "print check-pattern", exit_code);
  });
}

}  // namespace ignav::cli
