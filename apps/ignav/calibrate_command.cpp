// SPDX-License-Identifier: BSD-3-Clause
// ignav calibrate camera: Zhang's calibration from images of a checkerboard.
#include <glob.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <opencv2/imgcodecs.hpp>

#include "cli.hpp"
#include "ignav/calibration/camera_calibration.hpp"
#include "ignav/calibration/hand_eye.hpp"
#include "ignav/calibration/pivot.hpp"
#include "ignav/core/frame_graph.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/sim/simulated_camera.hpp"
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
  tracking::CheckPattern pattern;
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

// ------------------------------------------------------------------------------------------------
// calibrate pivot | axis
// ------------------------------------------------------------------------------------------------

struct PosesCommand {
  std::filesystem::path poses;
  std::string transform;
  std::string method = "lsq";
  double min_span_deg = 0;  // 0: the estimator's default
  std::filesystem::path out;
  Common common;
};

Result<json> run_pivot(const PosesCommand& c) {
  calibration::PivotOptions options;
  if (c.method == "lsq") {
    options.method = calibration::PivotMethod::least_squares;
  } else if (c.method == "sphere") {
    options.method = calibration::PivotMethod::sphere;
  } else if (c.method == "ransac") {
    options.method = calibration::PivotMethod::ransac;
  } else {
    return fail(Errc::invalid_argument, fmt::format("--method '{}' must be lsq, sphere or ransac", c.method));
  }
  if (c.min_span_deg > 0) options.min_rotation_span_deg = c.min_span_deg;
  auto loaded = io::load_poses(c.poses, c.transform, "--transform");
  if (!loaded) return std::unexpected(loaded.error());
  auto r = calibration::calibrate_pivot(loaded->poses, options);
  if (!r) return std::unexpected(r.error());
  const std::string tool = loaded->transform.empty() ? "Stylus" : std::string(parse_wire_name(loaded->transform)->from.name);
  Eigen::Matrix4d T_tool_tip = Eigen::Matrix4d::Identity();
  T_tool_tip.block<3, 1>(0, 3) = r->p_tool_tip;
  json result{{"p_tool_tip_mm", {r->p_tool_tip.x(), r->p_tool_tip.y(), r->p_tool_tip.z()}},
              {"p_tracker_pivot_mm", {r->p_tracker_pivot.x(), r->p_tracker_pivot.y(), r->p_tracker_pivot.z()}},
              {"rms_mm", r->rms_mm},
              {"poses_used", r->poses_used},
              {"poses_read", loaded->poses.size()},
              {"frames_skipped", loaded->skipped},
              {"rotation_span_deg", r->rotation_span_deg},
              {"condition", r->condition},
              {"method", c.method},
              {"transform", loaded->transform},
              {"tip_transform", {{"name", wire_name(FrameId{tool}, tip_frame(FrameId{tool}))}, {"matrix", to_json_row_major(T_tool_tip)}}}};
  if (!c.out.empty()) {
    if (c.out.extension() == ".json") {
      if (auto ok = write_json_file(c.out, result); !ok) return std::unexpected(ok.error());
    } else if (auto ok = io::write_matrices(c.out, {T_tool_tip}); !ok) {
      return std::unexpected(ok.error());
    }
  }
  return result;
}

Result<json> run_axis(const PosesCommand& c) {
  calibration::AxisOptions options;
  if (c.min_span_deg > 0) options.min_rotation_span_deg = c.min_span_deg;
  auto loaded = io::load_poses(c.poses, c.transform, "--transform");
  if (!loaded) return std::unexpected(loaded.error());
  auto r = calibration::calibrate_axis(loaded->poses, options);
  if (!r) return std::unexpected(r.error());
  json result{{"direction_tool", {r->direction_tool.x(), r->direction_tool.y(), r->direction_tool.z()}},
              {"point_tool_mm", {r->point_tool.x(), r->point_tool.y(), r->point_tool.z()}},
              {"rms_mm", r->rms_mm},
              {"rms_axis_deg", r->rms_axis_deg},
              {"rotation_span_deg", r->rotation_span_deg},
              {"poses_used", r->poses_used},
              {"frames_skipped", loaded->skipped}};
  if (!c.out.empty()) {
    if (auto ok = write_json_file(c.out, result); !ok) return std::unexpected(ok.error());
  }
  return result;
}

// ------------------------------------------------------------------------------------------------
// calibrate hand-eye
// ------------------------------------------------------------------------------------------------

struct HandEyeCommand {
  std::filesystem::path robot;
  std::string robot_transform;
  std::filesystem::path camera;
  std::string camera_transform;
  std::string method = "all";
  bool leave_one_out = false;
  std::filesystem::path out;
  Common common;
};

/// The solver's full name, or its first author's alone (tsai, park, horaud, chou, shiu).
bool names_method(std::string_view wanted, calibration::HandEyeMethod m) {
  const std::string_view full = calibration::to_string(m);
  return wanted == full || (full.starts_with(wanted) && full.size() > wanted.size() && full[wanted.size()] == '_');
}

Result<json> run_hand_eye(const HandEyeCommand& c) {
  auto robot = io::load_poses(c.robot, c.robot_transform, "--hand-transform");
  if (!robot) return std::unexpected(robot.error());
  auto camera = io::load_poses(c.camera, c.camera_transform, "--eye-transform");
  if (!camera) return std::unexpected(camera.error());
  if (robot->poses.size() != camera->poses.size()) {
    return fail(Errc::invalid_argument, fmt::format("{} robot poses but {} camera poses; station i of one pairs with station i of "
                                                    "the other",
                                                    robot->poses.size(), camera->poses.size()));
  }
  if (c.leave_one_out && robot->poses.size() < 4) {
    return fail(Errc::invalid_argument, fmt::format("--leave-one-out needs at least 4 stations, got {}", robot->poses.size()));
  }
  std::vector<calibration::HandEyeMethod> methods;
  for (auto m : calibration::all_hand_eye_methods()) {
    if (c.method == "all" || names_method(c.method, m)) methods.push_back(m);
  }
  if (methods.empty()) {
    std::vector<std::string> names;
    for (auto m : calibration::all_hand_eye_methods()) names.emplace_back(calibration::to_string(m));
    return fail(Errc::invalid_argument, fmt::format("--method '{}' must be all or one of {}", c.method, fmt::join(names, ", ")));
  }
  json solvers = json::array();
  std::optional<Rigid3> first;
  for (auto m : methods) {
    auto r = calibration::calibrate_hand_eye(robot->poses, camera->poses, m);
    if (!r) return std::unexpected(r.error());
    if (!first) first = r->T_gripper_camera;
    json entry{{"method", calibration::to_string(m)},
               {"X", to_json_row_major(r->T_gripper_camera.matrix())},
               {"T_gripper_camera", to_json_row_major(r->T_gripper_camera.matrix())},
               {"rotation_residual_rad", r->rotation_rms_deg * std::numbers::pi / 180},
               {"rotation_rms_deg", r->rotation_rms_deg},
               {"translation_residual_mm", r->translation_rms_mm},
               {"translation_rms_mm", r->translation_rms_mm},
               {"motions", r->motions}};
    if (c.leave_one_out) {
      auto loo = calibration::hand_eye_leave_one_out_mm(robot->poses, camera->poses, m);
      if (!loo) return std::unexpected(loo.error());
      entry["leave_one_out_mm"] = {
          {"per_station", *loo}, {"median", percentile(*loo, 0.5)}, {"p95", percentile(*loo, 0.95)}, {"max", percentile(*loo, 1.0)}};
    }
    solvers.push_back(std::move(entry));
  }
  // Robot-world and hand-eye together (AX = ZB): X again, and where the target stands in the base frame.
  auto rw = calibration::calibrate_robot_world_hand_eye(robot->poses, camera->poses);
  if (!rw) return std::unexpected(rw.error());
  const json robot_world{{"T_gripper_camera", to_json_row_major(rw->T_gripper_camera.matrix())},
                         {"T_base_target", to_json_row_major(rw->T_base_target.matrix())},
                         {"rotation_rms_deg", rw->rotation_rms_deg},
                         {"translation_rms_mm", rw->translation_rms_mm}};
  if (!c.out.empty()) {
    if (auto ok = io::write_matrices(c.out, {first->matrix()}); !ok) return std::unexpected(ok.error());
  }
  return json{{"stations", robot->poses.size()},
              {"solvers", solvers},
              {"robot_world", robot_world},
              {"written", c.out.empty() ? "" : calibration::to_string(methods.front())}};
}

}  // namespace

void add_calibrate_command(CLI::App& app, int& exit_code) {
  auto* calibrate = app.add_subcommand("calibrate", "calibrate a camera, check it, pivot-calibrate a pointer, find a shaft's axis, hand-eye");
  calibrate->require_subcommand(1);
  auto* camera = calibrate->add_subcommand("camera", "camera intrinsics and distortion from checkerboard or ChArUco images (Zhang)");
  auto c = std::make_shared<CameraCommand>();
  camera->add_option("--images", c->images, "image files, a glob in quotes: 'calib/*.png'")->required();
  camera->add_option("--board", c->board, "chessboard:COLSxROWS (inner corners) | charuco:SQUARESXxSQUARESY:MARKER_MM[:DICT]")
      ->required();
  camera->add_option("--square-mm", c->square_mm, "edge of one square, measured on the print")->check(finite_range(0, 1000, true))->required();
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

  auto* pivot = calibrate->add_subcommand("pivot", "a pointer's tip from poses pivoting about it");
  auto p = std::make_shared<PosesCommand>();
  pivot->add_option("poses", p->poses, "4x4 matrices (text, or a folder of files) or a PLUS recording")->required();
  pivot->add_option("--transform", p->transform, "recording: the pose to use, e.g. StylusToReference (may follow through others)");
  pivot->add_option("--method", p->method, "lsq | sphere | ransac")->capture_default_str();
  pivot->add_option("--min-span-deg", p->min_span_deg, "least rotation about two axes (default 20)")->check(finite_range(0, 180, true));
  pivot->add_option("-o,--output", p->out, "write the tip: .json (this result) or a 4x4 StylusTipToStylus text matrix");
  add_common(*pivot, p->common);
  pivot->footer("Example:\n  ignav sim tracker --motion pivot -o pivot.igs.mha\n"
                "  ignav calibrate pivot pivot.igs.mha --transform StylusToReference -o tip.json");
  pivot->callback([p, &exit_code] {
    conclude("calibrate pivot", run_pivot(*p), p->common, exit_code, [&](const json& r) {
      const auto v = [](const json& a) { return fmt::format("({:.3f}, {:.3f}, {:.3f})", a[0].get<double>(), a[1].get<double>(), a[2].get<double>()); };
      fmt::print("tip in the tool frame {} mm\npivot in the tracker frame {} mm\n", v(r["p_tool_tip_mm"]), v(r["p_tracker_pivot_mm"]));
      fmt::print("RMS {:.3f} mm over {} of {} poses ({}), rotation span {:.1f} deg about the second axis{}\n", r["rms_mm"].get<double>(),
                 r["poses_used"].get<std::size_t>(), r["poses_read"].get<std::size_t>(), r["method"].get<std::string>(),
                 r["rotation_span_deg"].get<double>(),
                 r["frames_skipped"].get<std::size_t>() ? fmt::format("; {} frames without the transform", r["frames_skipped"].get<std::size_t>()) : "");
      if (!p->out.empty()) fmt::print("wrote {}\n", p->out.string());
    });
  });

  auto* axis = calibrate->add_subcommand("axis", "a needle's or drill guide's shaft from poses spun about it");
  auto x = std::make_shared<PosesCommand>();
  axis->add_option("poses", x->poses, "4x4 matrices (text, or a folder of files) or a PLUS recording")->required();
  axis->add_option("--transform", x->transform, "recording: the pose to use");
  axis->add_option("--min-span-deg", x->min_span_deg, "least spin (default 30)")->check(finite_range(0, 360, true));
  axis->add_option("-o,--output", x->out, "write the result (.json)");
  add_common(*axis, x->common);
  axis->callback([x, &exit_code] {
    conclude("calibrate axis", run_axis(*x), x->common, exit_code, [&](const json& r) {
      fmt::print("axis direction (tool) ({:.4f}, {:.4f}, {:.4f}) through ({:.3f}, {:.3f}, {:.3f}) mm; RMS {:.3f} mm, {:.2f} deg; spin {:.0f} deg over {} poses\n",
                 r["direction_tool"][0].get<double>(), r["direction_tool"][1].get<double>(), r["direction_tool"][2].get<double>(),
                 r["point_tool_mm"][0].get<double>(), r["point_tool_mm"][1].get<double>(), r["point_tool_mm"][2].get<double>(),
                 r["rms_mm"].get<double>(), r["rms_axis_deg"].get<double>(), r["rotation_span_deg"].get<double>(),
                 r["poses_used"].get<std::size_t>());
    });
  });

  auto* hand_eye = calibrate->add_subcommand("handeye", "AX = XB: a camera or marker on a robot's gripper, eight solvers compared, and AX = ZB");
  hand_eye->alias("hand-eye");
  auto h = std::make_shared<HandEyeCommand>();
  hand_eye->add_option("--hand,--robot", h->robot, "T_base_gripper per station: 4x4 text, a folder, or a recording")->required();
  hand_eye->add_option("--hand-transform,--robot-transform", h->robot_transform, "recording: e.g. GripperToBase");
  hand_eye->add_option("--eye,--camera", h->camera, "T_camera_target per station, in the same order")->required();
  hand_eye->add_option("--eye-transform,--camera-transform", h->camera_transform, "recording: e.g. TargetToCamera");
  hand_eye->add_option("--method", h->method,
                       "all | tsai | park | horaud | chou | andreff | daniilidis | shiu | wang (or the full names tsai_lenz, ...)")
      ->capture_default_str();
  hand_eye->add_flag("--leave-one-out", h->leave_one_out, "per solver, X without each station and how far that station then puts the target");
  hand_eye->add_option("-o,--output", h->out, "write X = T_gripper_camera of the (first) method as 4x4 text");
  add_common(*hand_eye, h->common);
  hand_eye->callback([h, &exit_code] {
    conclude("calibrate handeye", run_hand_eye(*h), h->common, exit_code, [&](const json& r) {
      fmt::print("{} stations\n", r["stations"].get<std::size_t>());
      for (const auto& s : r["solvers"]) {
        const auto& T = s["T_gripper_camera"];
        fmt::print("  {:<16} t = ({:8.3f}, {:8.3f}, {:8.3f}) mm  residual {:.3f} deg, {:.3f} mm", s["method"].get<std::string>(),
                   T[3].get<double>(), T[7].get<double>(), T[11].get<double>(), s["rotation_rms_deg"].get<double>(),
                   s["translation_rms_mm"].get<double>());
        if (s.contains("leave_one_out_mm")) {
          fmt::print("  leave-one-out median {:.3f}, p95 {:.3f}, max {:.3f} mm", s["leave_one_out_mm"]["median"].get<double>(),
                     s["leave_one_out_mm"]["p95"].get<double>(), s["leave_one_out_mm"]["max"].get<double>());
        }
        fmt::print("\n");
      }
      const auto& rw = r["robot_world"];
      fmt::print("  AX = ZB: X t = ({:.3f}, {:.3f}, {:.3f}) mm, target in the base at ({:.3f}, {:.3f}, {:.3f}) mm; residual {:.3f} deg, {:.3f} mm\n",
                 rw["T_gripper_camera"][3].get<double>(), rw["T_gripper_camera"][7].get<double>(), rw["T_gripper_camera"][11].get<double>(),
                 rw["T_base_target"][3].get<double>(), rw["T_base_target"][7].get<double>(), rw["T_base_target"][11].get<double>(),
                 rw["rotation_rms_deg"].get<double>(), rw["translation_rms_mm"].get<double>());
      if (!h->out.empty()) fmt::print("wrote {} ({})\n", h->out.string(), r["written"].get<std::string>());
    });
  });

  auto* check = calibrate->add_subcommand("camera-check", "check a calibration with the printed check pattern: distance and angle errors");
  auto k = std::make_shared<CheckCommand>();
  check->add_option("--intrinsics", k->intrinsics, "camera.yml to check")->required();
  check->add_option("--images", k->images, "images of the check pattern, a glob in quotes")->required();
  check->add_option("--dictionary", k->pattern.dictionary, "the pattern's dictionary")->capture_default_str();
  check->add_option("--id-a", k->pattern.id_a, "left marker")->capture_default_str();
  check->add_option("--id-b", k->pattern.id_b, "right marker (turned 90 degrees)")->capture_default_str();
  check->add_option("--marker-mm", k->pattern.marker_mm, "marker edge, measured on the print")->check(finite_range(0, 2000, true))->capture_default_str();
  check->add_option("--distance-mm", k->pattern.distance_mm, "between the markers' centres, measured on the print")->check(finite_range(0, 10000, true))->capture_default_str();
  check->add_option("--max-distance-error-mm", k->thresholds.max_distance_error_mm, "pass limit on the median")->check(finite_range(0, 1000, true))->capture_default_str();
  check->add_option("--max-angle-error-deg", k->thresholds.max_angle_error_deg, "pass limit on the median")->check(finite_range(0, 180, true))->capture_default_str();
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
