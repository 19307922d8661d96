// SPDX-License-Identifier: BSD-3-Clause
// ignav calibrate: the command line of the calibrations in tasks/calibrate.hpp (camera, camera-check,
// pivot, axis, hand-eye), with their summaries.
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/tasks/calibrate.hpp"
#include "ignav/tasks/laser.hpp"
#include "ignav/tasks/summaries.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct CameraCommand : tasks::CameraCalibrationOptions {
  Common common;
};
struct CheckCommand : tasks::CameraCheckOptions {
  Common common;
};
struct LaserPlaneCommand : tasks::LaserPlaneTaskOptions {
  Common common;
};
struct PosesCommand : tasks::PoseCalibrationOptions {
  Common common;
};
struct HandEyeCommand : tasks::HandEyeOptions {
  Common common;
};

void add_camera(CLI::App& calibrate, int& exit_code) {
  auto* camera = calibrate.add_subcommand("camera", "camera intrinsics and distortion from checkerboard or ChArUco images (Zhang)");
  auto c = std::make_shared<CameraCommand>();
  camera->add_option("--images", c->images, "image files, a glob in quotes: 'calib/*.png'")->required();
  camera->add_option("--board", c->board, "chessboard:COLSxROWS (inner corners) | charuco:SQUARESXxSQUARESY:MARKER_MM[:DICT] | circles:COLSxROWS | acircles:COLSxROWS")
      ->required();
  camera->add_option("--square-mm,--spacing-mm", c->square_mm, "edge of one square, or the circles' spacing (docs/calibration.md), measured on the print")->check(finite_range(0, 1000, true))->required();
  camera->add_option("-o,--output", c->out, "write the intrinsics (OpenCV YAML .yml or JSON .json)");
  add_common(*camera, c->common);
  camera->footer("Examples:\n  ignav calibrate camera --images 'calib/*.png' --board chessboard:9x6 --square-mm 25 -o camera.yml\n"
                 "  ignav calibrate camera --images 'calib/*.png' --board charuco:7x5:22:DICT_4X4_50 --square-mm 30 -o camera.yml");
  camera->callback([c, &exit_code] {
    ProgressBar bar("detecting corners", c->common);
    c->progress = [&bar](double f) { bar.update(f); };
    conclude("calibrate camera", tasks::calibrate_camera_images(*c), c->common, exit_code, [&](const json& r) { fmt::print("{}", tasks::calibrate_camera_summary(r, c->out)); });
  });
}

void add_laser_plane(CLI::App& calibrate, int& exit_code) {
  auto* cmd = calibrate.add_subcommand("laser-plane", "a line laser's light plane in the camera's frame, from board images with the laser off and on");
  auto l = std::make_shared<LaserPlaneCommand>();
  cmd->add_option("--images", l->images, "the board with the laser off: a glob in quotes, or a folder")->required();
  cmd->add_option("--laser-images", l->laser_images, "the same poses with the laser on, paired in natural order")->required();
  cmd->add_option("--board", l->board, "circles:COLSxROWS | acircles:COLSxROWS | chessboard:COLSxROWS | charuco:...")->required();
  cmd->add_option("--spacing-mm,--square-mm", l->spacing_mm, "the circles' spacing or the square's edge")->check(finite_range(0, 1000, true))->required();
  cmd->add_option("--intrinsics", l->intrinsics, "camera.yml (default: calibrated from --images first)");
  cmd->add_option("-o,--output", l->out, "the calibration, camera and plane (JSON)");
  cmd->add_option("--stripe-width-px", l->stripe.width_px, "the stripe's expected width")->check(finite_range(0.5, 100))->capture_default_str();
  add_common(*cmd, l->common);
  cmd->footer("Example:\n  ignav calibrate laser-plane --images 'cal/board_*.png' --laser-images 'cal/laser_*.png' --board circles:7x7 --spacing-mm 37.5 -o laser.json");
  cmd->callback([l, &exit_code] {
    ProgressBar bar("pairs", l->common);
    l->progress = [&bar](double f) { bar.update(f); };
    conclude("calibrate laser-plane", tasks::calibrate_laser_plane_images(*l), l->common, exit_code, [](const json& r) { fmt::print("{}", tasks::laser_plane_summary(r)); });
  });
}

void add_pivot(CLI::App& calibrate, int& exit_code) {
  auto* pivot = calibrate.add_subcommand("pivot", "a pointer's tip from poses pivoting about it");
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
    conclude("calibrate pivot", tasks::calibrate_pivot_recording(*p), p->common, exit_code, [&](const json& r) { fmt::print("{}", tasks::calibrate_pivot_summary(r, p->out)); });
  });
}

void add_axis(CLI::App& calibrate, int& exit_code) {
  auto* axis = calibrate.add_subcommand("axis", "a needle's or drill guide's shaft from poses spun about it");
  auto x = std::make_shared<PosesCommand>();
  axis->add_option("poses", x->poses, "4x4 matrices (text, or a folder of files) or a PLUS recording")->required();
  axis->add_option("--transform", x->transform, "recording: the pose to use");
  axis->add_option("--min-span-deg", x->min_span_deg, "least spin (default 30)")->check(finite_range(0, 360, true));
  axis->add_option("-o,--output", x->out, "write the result (.json)");
  add_common(*axis, x->common);
  axis->callback([x, &exit_code] {
    conclude("calibrate axis", tasks::calibrate_axis_recording(*x), x->common, exit_code, [&](const json& r) { fmt::print("{}", tasks::calibrate_axis_summary(r)); });
  });
}

void add_hand_eye(CLI::App& calibrate, int& exit_code) {
  auto* hand_eye = calibrate.add_subcommand("handeye", "AX = XB: a camera or marker on a robot's gripper, eight solvers compared, and AX = ZB");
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
    conclude("calibrate handeye", tasks::calibrate_hand_eye_files(*h), h->common, exit_code, [&](const json& r) { fmt::print("{}", tasks::calibrate_hand_eye_summary(r, h->out)); });
  });
}

void add_check(CLI::App& calibrate, int& exit_code) {
  auto* check = calibrate.add_subcommand("camera-check", "check a calibration with the printed check pattern: distance and angle errors");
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
    conclude("calibrate camera-check", tasks::check_camera(*k), k->common, exit_code, [&](const json& r) { fmt::print("{}", tasks::camera_check_summary(r)); });
  });
}

}  // namespace

void add_calibrate_command(CLI::App& app, int& exit_code) {
  auto* calibrate = app.add_subcommand("calibrate", "calibrate a camera, check it, pivot-calibrate a pointer, find a shaft's axis, hand-eye, a laser's light plane");
  calibrate->require_subcommand(1);
  add_camera(*calibrate, exit_code);
  add_pivot(*calibrate, exit_code);
  add_axis(*calibrate, exit_code);
  add_hand_eye(*calibrate, exit_code);
  add_check(*calibrate, exit_code);
  add_laser_plane(*calibrate, exit_code);
}

}  // namespace ignav::cli
