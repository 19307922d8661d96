// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <opencv2/imgcodecs.hpp>

#include "ignav/calibration/camera_calibration.hpp"
#include "ignav/calibration/hand_eye.hpp"
#include "ignav/calibration/pivot.hpp"
#include "ignav/core/frame_graph.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/core/statistics.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/file_list.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/sim/simulated_camera.hpp"
#include "ignav/tracking/detection.hpp"

namespace ignav::tasks {

using nlohmann::json;
using io::to_json_row_major;
using io::write_json_file;



Result<json> calibrate_camera_images(const CameraCalibrationOptions& c) {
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
  auto files = io::list_files(c.images);
  if (!files) return std::unexpected(files.error());

  std::vector<calibration::CalibrationView> views;
  json rejected = json::array();
  int width = 0, height = 0;
  for (std::size_t i = 0; i < files->size(); ++i) {
    if (c.progress) c.progress(static_cast<double>(i) / static_cast<double>(files->size()));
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
    auto seen = detect_board_view(image, *board, c.square_mm, file);
    if (!seen) {
      rejected.push_back({{"image", file}, {"reason", seen.error().message}});
      continue;
    }
    views.push_back(std::move(*seen));
  }
  if (c.progress) c.progress(1.0);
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


Result<json> check_camera(const CameraCheckOptions& c) {
  auto intrinsics = io::read_camera_intrinsics(c.intrinsics);
  if (!intrinsics) return std::unexpected(intrinsics.error());
  if (!(c.thresholds.max_distance_error_mm > 0) || !(c.thresholds.max_angle_error_deg > 0)) {
    return fail(Errc::invalid_argument, fmt::format("thresholds {} mm and {} deg must be positive", c.thresholds.max_distance_error_mm,
                                                    c.thresholds.max_angle_error_deg));
  }
  if (auto sheet = sim::check_pattern_sheet(c.pattern, Rigid3::Identity()); !sheet) return std::unexpected(sheet.error());
  auto files = io::list_files(c.images);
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


Result<json> calibrate_pivot_recording(const PoseCalibrationOptions& c) {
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

Result<json> calibrate_axis_recording(const PoseCalibrationOptions& c) {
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


/// The solver's full name, or its first author's alone (tsai, park, horaud, chou, shiu).
namespace {

bool names_method(std::string_view wanted, calibration::HandEyeMethod m) {
  const std::string_view full = calibration::to_string(m);
  return wanted == full || (full.starts_with(wanted) && full.size() > wanted.size() && full[wanted.size()] == '_');
}

}  // namespace

Result<json> calibrate_hand_eye_files(const HandEyeOptions& c) {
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

Result<calibration::CalibrationView> detect_board_view(const cv::Mat& image, const BoardSpec& board, double square_mm, const std::string& name) {
  if (board.charuco) {
    // A ChArUco view may show part of the board: every corner seen counts.
    auto seen = tracking::detect_charuco(image, tracking::CharucoBoardSpec{board.cols, board.rows, square_mm, board.marker_mm, board.dictionary});
    if (!seen) return std::unexpected(seen.error());
    if (seen->ids.size() < 6) return fail(Errc::not_found, fmt::format("only {} ChArUco corners placed; at least 6 are needed", seen->ids.size()));
    return calibration::CalibrationView{name, seen->p_board_mm, seen->pixels};
  }
  std::vector<Eigen::Vector3d> p_board;
  if (board.circles) {
    p_board = tracking::circle_grid_points(board.cols, board.rows, square_mm, board.asymmetric);
  } else {
    for (int r = 0; r < board.rows; ++r)
      for (int k = 0; k < board.cols; ++k) p_board.emplace_back(k * square_mm, r * square_mm, 0.0);
  }
  auto found = board.circles ? tracking::detect_circle_grid(image, board.cols, board.rows, board.asymmetric)
                             : tracking::detect_checkerboard(image, board.cols, board.rows);
  if (!found) return std::unexpected(found.error());
  return calibration::CalibrationView{name, std::move(p_board), std::move(*found)};
}

}  // namespace ignav::tasks
