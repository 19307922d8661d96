// SPDX-License-Identifier: BSD-3-Clause
// ignav sim phantom | tracker | camera: the command line of tasks/simulate.hpp, the simulated twins
// written to files with their ground truth.
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/tasks/simulate.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct PhantomCommand : tasks::PhantomOptions {
  Common common;
};
struct TrackerCommand : tasks::TrackerRecordingOptions {
  Common common;
};
struct CameraCommand : tasks::CameraImagesOptions {
  Common common;
};
struct HolderCommand : tasks::NeedleHolderCtTaskOptions {
  std::string size = "192x192";
  int slices = 72;
  std::string joints_text, robot_text;
  Common common;
};

/// --joints or --robot into the task's options.
Result<void> place_on_robot(HolderCommand& h) {
  if (!h.joints_text.empty()) {
    auto q = tasks::parse_numbers(h.joints_text, 4, "--joints", "x1,y1,x2,y2");
    if (!q) return std::unexpected(q.error());
    h.joints = robot::Joints{(*q)[0], (*q)[1], (*q)[2], (*q)[3]};
  }
  if (!h.robot_text.empty()) {
    auto at = tasks::parse_endpoint(h.robot_text, "--robot");
    if (!at) return std::unexpected(at.error());
    h.robot = *at;
  }
  return {};
}

/// Progress on stderr while the task runs, then its report concluded.
template <class Command, class Task, class Human>
void run_with_progress(const char* name, const std::string& label, Command& c, Task task, int& exit_code, Human human) {
  ProgressBar bar(label, c.common);
  c.progress = [&bar](double f) { bar.update(f); };
  conclude(name, task(c), c.common, exit_code, human);
}

void add_phantom(CLI::App& sim_cmd, int& exit_code) {
  auto* phantom = sim_cmd.add_subcommand("phantom", "generate a CT of the LEGO phantom and its ground truth");
  auto p = std::make_shared<PhantomCommand>();
  phantom->add_option("--scan", p->scan, "aligned | angled | rice")->capture_default_str();
  phantom->add_option("--spacing", p->spacing, "voxel size X,Y,Z in mm (default 0.390625,0.390625,1.25)");
  phantom->add_option("-o,--output", p->out, "CT file (.nrrd, .nii, .nii.gz, .mha)")->required();
  phantom->add_option("--truth", p->truth, "ground truth JSON (fiducials, targets, T_lps_phantom; LPS mm)");
  phantom->add_option("--fiducials", p->fiducials, "also write fiducials and targets as Slicer markups (.mrk.json)");
  phantom->add_option("--seed", p->options.seed, "noise seed")->capture_default_str();
  phantom->add_option("--noise-hu", p->options.noise_hu, "CT noise sigma (HU)")->check(finite_range(0, 10000))->capture_default_str();
  phantom->add_option("--supersampling", p->options.supersampling, "samples per axis at surfaces (partial volume)")->check(finite_range(1, 16))
      ->capture_default_str();
  phantom->add_option("--tilt-deg", p->options.tilt_deg, "angled scan: tilt about two axes")->check(finite_range(-90, 90))->capture_default_str();
  add_common(*phantom, p->common);
  phantom->footer("Example:\n  ignav sim phantom --scan angled -o angled.nrrd --truth angled.json");
  phantom->callback([p, &exit_code] {
    run_with_progress("sim phantom", fmt::format("phantom ({})", p->scan), *p, tasks::simulate_phantom, exit_code, [&](const json& r) {
      fmt::print("wrote {} ({} x {} x {} voxels) in {:.1f} s{}\n", p->out.string(), r["dimensions"][0].get<int>(),
                 r["dimensions"][1].get<int>(), r["dimensions"][2].get<int>(), r["seconds"].get<double>(),
                 p->truth.empty() ? "" : fmt::format(", truth in {}", p->truth.string()));
    });
  });

}

void add_tracker(CLI::App& sim_cmd, int& exit_code) {
  auto* tracker = sim_cmd.add_subcommand("tracker", "record a simulated optical tracker (a pointer and a reference)");
  auto t = std::make_shared<TrackerCommand>();
  tracker->add_option("--motion", t->motion, "pivot | dwell | trace | free")->capture_default_str();
  tracker->add_option("--duration", t->duration_s, "seconds")->check(finite_range(0, 86400, true))->capture_default_str();
  tracker->add_option("--rate", t->rate_hz, "frames per second")->check(finite_range(0, 1000, true))->capture_default_str();
  tracker->add_option("--fle-mm", t->fle_mm, "marker localization error sigma: S or X,Y,Z (tracker axes)")->capture_default_str();
  tracker->add_option("--dropout", t->dropout, "chance per frame that a tool drops out (bursts of ~5 frames)")->check(finite_range(0, 1))
      ->capture_default_str();
  tracker->add_option("--latency-ms", t->latency_ms, "measurement to output delay")->check(finite_range(0, 10000))->capture_default_str();
  tracker->add_option("--jitter-ms", t->jitter_ms, "frame time jitter sigma")->check(finite_range(0, 10000))->capture_default_str();
  tracker->add_option("--seed", t->seed, "noise seed")->capture_default_str();
  tracker->add_flag("--realtime", t->realtime, "emit frames at the tracker's pace (wall clock)");
  tracker->add_option("-o,--output", t->out, "PLUS sequence file (.igs.mha), written frame by frame")->required();
  tracker->add_option("--truth", t->truth, "ground truth JSON (pivot point, tip, reference pose)");
  add_common(*tracker, t->common);
  tracker->footer("Example:\n  ignav sim tracker --motion pivot --duration 20 -o pivot.igs.mha --truth pivot.json");
  tracker->callback([t, &exit_code] {
    run_with_progress("sim tracker", fmt::format("tracker ({})", t->motion), *t, tasks::simulate_tracker_recording, exit_code, [&](const json& r) {
      fmt::print("wrote {} frames to {}\n", r["frames"].get<std::size_t>(), t->out.string());
    });
  });
}

void add_camera(CLI::App& sim_cmd, int& exit_code) {
  auto* camera = sim_cmd.add_subcommand("camera", "render calibration images with the simulated webcam, with ground truth");
  auto cam = std::make_shared<CameraCommand>();
  camera->add_option("--board", cam->board,
                     "chessboard:COLSxROWS (inner corners) | charuco:SQUARESXxSQUARESY:MARKER_MM[:DICT] | circles:COLSxROWS | acircles:COLSxROWS | check (the calibration "
                     "check pattern, ignav print check-pattern)")
      ->capture_default_str();
  camera->add_option("--square-mm,--spacing-mm", cam->square_mm, "square edge, or the circles' spacing")->check(finite_range(0, 1000, true))->capture_default_str();
  camera->add_option("--views", cam->views, "number of images")->check(finite_range(1, 10000))->capture_default_str();
  camera->add_option("--size", cam->size, "WIDTHxHEIGHT (640x480, 1280x720)")->capture_default_str();
  camera->add_option("--fov-deg", cam->fov_deg, "horizontal field of view")->check(finite_range(0, 179, true))->capture_default_str();
  camera->add_option("--noise", cam->noise, "sensor noise sigma, grey levels")->check(finite_range(0, 255))->capture_default_str();
  camera->add_option("--blur-px", cam->blur_px, "defocus sigma")->check(finite_range(0, 100))->capture_default_str();
  camera->add_option("--seed", cam->seed, "pose and noise seed")->capture_default_str();
  camera->add_option("--tools", cam->tools, "render tracking frames of these tools (tool JSON) instead of a board: frame_NNNN.png");
  camera->add_option("--reference", cam->reference, "with --tools: this tool stays still");
  camera->add_option("--rate", cam->rate_hz, "with --tools: frames per second of the scene")->check(finite_range(0, 1000, true))->capture_default_str();
  camera->add_option("-o,--output", cam->out, "folder for the images, truth.json and camera_true.yml")->required();
  add_common(*camera, cam->common);
  camera->footer("Examples:\n  ignav sim camera --board chessboard:9x6 --square-mm 25 --views 15 -o calib/\n"
                 "  ignav sim camera --tools tools.json --reference Reference --views 100 -o frames/   # then ignav track --camera 'frames/*.png'\n"
                 "  ignav calibrate camera --images 'calib/*.png' --board chessboard:9x6 --square-mm 25");
  camera->callback([cam, &exit_code] {
    run_with_progress("sim camera", "rendering", *cam, tasks::simulate_camera_images, exit_code, [&](const json& r) {
      fmt::print("wrote {} views and their truth to {}\n", r["views"].get<std::size_t>(), cam->out.string());
    });
  });

}

void add_needle_holder(CLI::App& sim_cmd, int& exit_code) {
  auto* holder = sim_cmd.add_subcommand("needle-holder-ct", "a CT of a needle robot's holder and its beads, with the needle, the robot's "
                                                           "parts, specks and a stray bead, and the truth");
  auto h = std::make_shared<HolderCommand>();
  holder->add_option("-o,--output", h->out, "the CT (.nrrd, .nii, .nii.gz, .mha)")->required();
  holder->add_option("--model", h->model, "write the holder's bead model (x y z text, holder frame, mm)");
  holder->add_option("--truth", h->truth, "write the truth (JSON: T_lps_holder, beads and distractors in LPS)");
  holder->add_option("--size", h->size, "in-plane voxels, COLUMNSxROWS")->capture_default_str();
  holder->add_option("--slices", h->slices, "slices")->check(finite_range(1, 2048))->capture_default_str();
  holder->add_option("--tilt-deg", h->scene.tilt_deg, "the holder's tilt")->check(finite_range(-90, 90))->capture_default_str();
  holder->add_option("--noise-hu", h->scene.noise_hu, "CT noise sigma")->check(finite_range(0, 10000))->capture_default_str();
  holder->add_option("--seed", h->scene.seed, "noise and speck seed")->capture_default_str();
  holder->add_option("--bead-error-mm", h->scene.bead_build_error_mm, "each bead off its model position as built (sd per axis)")
      ->check(finite_range(0, 5))->capture_default_str();
  holder->add_option("--build-seed", h->scene.build_seed, "which holder: the same seed, the same build errors")->capture_default_str();
  holder->add_option("--joints", h->joints_text, "the holder where the simulated robot puts it at x1,y1,x2,y2 (mm; see docs/robot.md)");
  holder->add_option("--robot", h->robot_text, "the same, at the joints a robot server (HOST:PORT) reports now")->excludes("--joints");
  add_common(*holder, h->common);
  holder->footer("Example:\n  ignav sim needle-holder-ct -o holder.nrrd --model beads.txt --truth truth.json\n"
                 "  ignav sim needle-holder-ct -o moved.nrrd --joints 5,0,8,-2   # the holder where the robot's joints put it\n"
                 "  ignav detect fiducials --ct holder.nrrd --model beads.txt");
  holder->callback([h, &exit_code] {
    auto size = parse_size(h->size);
    if (!size) {
      exit_code = report("sim needle-holder-ct", size.error());
      return;
    }
    h->scene.dimensions = {static_cast<std::size_t>(size->first), static_cast<std::size_t>(size->second), static_cast<std::size_t>(h->slices)};
    if (auto placed = place_on_robot(*h); !placed) {
      exit_code = report("sim needle-holder-ct", placed.error());
      return;
    }
    conclude("sim needle-holder-ct", tasks::simulate_needle_holder(*h), h->common, exit_code, [&](const json& r) {
      fmt::print("wrote {} ({} beads, {} distractors) in {:.1f} s\n", h->out.string(), r["beads"].get<std::size_t>(),
                 r["distractors"].get<std::size_t>(), r["seconds"].get<double>());
    });
  });
}

}  // namespace

void add_sim_command(CLI::App& app, int& exit_code) {
  auto* sim_cmd = app.add_subcommand("sim", "simulated devices with ground truth: phantom CT, tracker, camera, C-arm");
  sim_cmd->require_subcommand(1);
  add_phantom(*sim_cmd, exit_code);
  add_tracker(*sim_cmd, exit_code);
  add_camera(*sim_cmd, exit_code);
  add_needle_holder(*sim_cmd, exit_code);
  add_spine_xray(*sim_cmd, exit_code);
}

}  // namespace ignav::cli
