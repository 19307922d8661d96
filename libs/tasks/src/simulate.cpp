// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/simulate.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <cmath>
#include <fstream>
#include <numbers>
#include <thread>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "ignav/io/json_values.hpp"
#include "ignav/tasks/options.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/sim/lego_phantom.hpp"
#include "ignav/sim/optical_tools.hpp"
#include "ignav/sim/simulated_camera.hpp"
#include "ignav/sim/simulated_camera_source.hpp"
#include "ignav/sim/simulated_tracker.hpp"
#include "ignav/streaming/robot_client.hpp"
#include "ignav/tracking/camera_tracker.hpp"

namespace ignav::tasks {

using nlohmann::json;
using io::json_xyz;
using io::to_json_row_major;
using io::write_json_file;

namespace {

json truth_json(const sim::LegoPhantomCt& phantom, const sim::LegoPhantomOptions& o, const std::filesystem::path& ct) {
  const auto points = [](const std::vector<sim::TruthPoint>& list) {
    json out = json::array();
    for (const auto& p : list) out.push_back({{"label", p.label}, {"p_lps_mm", json_xyz(p.p_lps_mm)}, {"description", p.description}});
    return out;
  };
  return json{{"generator", "ignav sim phantom (LEGO phantom, real LEGO dimensions)"},
              {"ct", ct.filename().string()},
              {"scan", sim::to_string(o.scan)},
              {"coordinate_system", "LPS"},
              {"units", "mm"},
              {"T_lps_phantom", to_json_row_major(phantom.truth.T_lps_phantom.matrix())},
              {"spacing_mm", json_xyz(o.spacing_mm)},
              {"seed", o.seed},
              {"hu", {{"abs", o.abs_hu}, {"air", o.air_hu}, {"rice", o.rice_hu}, {"container", o.container_hu},
                      {"noise_sigma", o.noise_hu}}},
              {"fiducials", points(phantom.truth.fiducials)},
              {"targets", points(phantom.truth.targets)}};
}

}  // namespace

Result<json> simulate_phantom(PhantomOptions c) {
  if (c.scan == "aligned") c.options.scan = sim::PhantomScan::aligned;
  else if (c.scan == "angled") c.options.scan = sim::PhantomScan::angled;
  else if (c.scan == "rice") c.options.scan = sim::PhantomScan::rice;
  else return fail(Errc::invalid_argument, fmt::format("--scan '{}' must be aligned, angled or rice", c.scan));
  if (!c.spacing.empty()) {
    auto s = parse_triplet(c.spacing, "--spacing");
    if (!s) return std::unexpected(s.error());
    c.options.spacing_mm = Eigen::Vector3d((*s)[0], (*s)[1], (*s)[2]);
  }
  if (!io::is_volume_file(c.out)) {
    return fail(Errc::invalid_argument, fmt::format("-o {}: write the CT as .nrrd, .nii, .nii.gz or .mha", c.out.string()));
  }
  c.options.progress = c.progress;
  const auto start = std::chrono::steady_clock::now();
  auto phantom = sim::make_lego_phantom_ct(c.options);
  if (!phantom) return std::unexpected(phantom.error());
  if (auto ok = io::write_volume(c.out, phantom->ct); !ok) return std::unexpected(ok.error());
  if (!c.truth.empty()) {
    if (auto ok = write_json_file(c.truth, truth_json(*phantom, c.options, c.out)); !ok) return std::unexpected(ok.error());
  }
  if (!c.fiducials.empty()) {
    io::Markup fiducials{"Fiducial", "Fiducials", {}};
    for (const auto& f : phantom->truth.fiducials) fiducials.points.push_back({f.label, f.p_lps_mm, true, f.description});
    io::Markup targets{"Fiducial", "Targets", {}};
    for (const auto& t : phantom->truth.targets) targets.points.push_back({t.label, t.p_lps_mm, true, t.description});
    if (auto ok = io::write_markups(c.fiducials, {fiducials, targets}); !ok) return std::unexpected(ok.error());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto& v = phantom->ct;
  return json{{"ct", c.out.string()},
              {"truth", c.truth.string()},
              {"scan", c.scan},
              {"dimensions", {v.dimensions[0], v.dimensions[1], v.dimensions[2]}},
              {"spacing_mm", json_xyz(v.spacing_mm)},
              {"fiducials", phantom->truth.fiducials.size()},
              {"targets", phantom->truth.targets.size()},
              {"seconds", seconds}};
}

Result<json> simulate_needle_holder(const NeedleHolderCtTaskOptions& c) {
  if (!io::is_volume_file(c.out)) return fail(Errc::invalid_argument, fmt::format("-o {}: write the CT as .nrrd, .nii, .nii.gz or .mha", c.out.string()));
  const auto start = std::chrono::steady_clock::now();
  sim::NeedleHolderCtOptions scene = c.scene;
  std::optional<robot::Joints> joints = c.joints;
  if (c.robot) {
    auto client = streaming::igtl::RobotClient::connect(c.robot->host, c.robot->port);
    if (!client) return fail(client.error(), fmt::format("the robot at {}:{}: ", c.robot->host, c.robot->port));
    auto s = (*client)->status();
    if (!s) return fail(s.error(), fmt::format("the robot at {}:{}: ", c.robot->host, c.robot->port));
    if (s->state == robot::RobotState::moving) return fail(Errc::device, "the robot is moving: scan it at rest");
    joints = s->joints;
  }
  const Rigid3 T_lps_robot = c.T_lps_robot ? *c.T_lps_robot : sim::robot_on_table(scene);
  if (joints) {
    const robot::NeedleRobotGeometry g;
    if (const auto limits = robot::check_limits(g, *joints); !limits.within)
      return fail(Errc::invalid_argument, fmt::format("the robot cannot stand there: {}", limits.reason));
    scene.T_lps_holder = T_lps_robot * robot::holder_pose(g, *joints);
  }
  auto scan = sim::needle_holder_ct(scene);
  if (!scan) return std::unexpected(scan.error());
  if (auto ok = io::write_volume(c.out, scan->ct); !ok) return std::unexpected(ok.error());
  if (!c.model.empty())
    if (auto ok = io::write_xyz(c.model, c.scene.beads_holder_mm); !ok) return std::unexpected(ok.error());
  json beads = json::array(), distractors = json::array();
  for (const auto& p : scan->beads_lps_mm) beads.push_back(json_xyz(p));
  for (const auto& p : scan->distractors_lps_mm) distractors.push_back(json_xyz(p));
  if (!c.truth.empty()) {
    json truth{{"generator", "ignav sim needle-holder-ct"},
                     {"T_lps_holder", to_json_row_major(scan->T_lps_holder.matrix())},
                     {"beads_lps_mm", beads},
                     {"distractors_lps_mm", distractors},
                     {"bead_diameter_mm", c.scene.bead_diameter_mm}};
    if (joints) {
      truth["T_lps_robot"] = to_json_row_major(T_lps_robot.matrix());
      truth["joints_mm"] = *joints;
    }
    if (auto ok = write_json_file(c.truth, truth); !ok) return std::unexpected(ok.error());
  }
  const auto& v = scan->ct;
  return json{{"ct", c.out.string()},
              {"model", c.model.string()},
              {"truth", c.truth.string()},
              {"dimensions", {v.dimensions[0], v.dimensions[1], v.dimensions[2]}},
              {"spacing_mm", json_xyz(v.spacing_mm)},
              {"beads", beads.size()},
              {"distractors", distractors.size()},
              {"joints_mm", joints ? json(*joints) : json(nullptr)},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
}

Result<json> simulate_tracker_recording(const TrackerRecordingOptions& c) {
  sim::SimulatedTrackerOptions o;
  o.rate_hz = c.rate_hz;
  if (c.fle_mm.find(',') != std::string::npos) {
    auto s = parse_triplet(c.fle_mm, "--fle-mm");
    if (!s) return std::unexpected(s.error());
    o.fle.sigma_mm = Eigen::Vector3d((*s)[0], (*s)[1], (*s)[2]);
  } else {
    auto s = parse_triplet(c.fle_mm + "," + c.fle_mm + "," + c.fle_mm, "--fle-mm");
    if (!s) return std::unexpected(s.error());
    o.fle.sigma_mm = Eigen::Vector3d::Constant((*s)[0]);
  }
  o.dropout_probability = c.dropout;
  o.latency = std::chrono::microseconds(static_cast<long long>(c.latency_ms * 1000));
  o.jitter = std::chrono::microseconds(static_cast<long long>(c.jitter_ms * 1000));
  o.seed = c.seed;
  if (!(c.duration_s > 0) || !std::isfinite(c.duration_s)) {
    return fail(Errc::invalid_argument, fmt::format("--duration {} s must be > 0", c.duration_s));
  }

  // The scene: the reference clamped 1 m in front of the tracker, the pointer working beside it.
  const Eigen::Vector3d p_tracker_work(40, 20, 1000);
  const Eigen::Vector3d towards_tracker(0, 0, -1);
  Rigid3 T_tracker_reference = Rigid3::Identity();
  T_tracker_reference.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0));  // facing the tracker
  T_tracker_reference.translation() = Eigen::Vector3d(-120, 0, 1050);
  json truth{{"motion", c.motion}, {"p_stylus_tip_mm", json_xyz(sim::kStylusTip)},
             {"T_tracker_reference", to_json_row_major(T_tracker_reference.matrix())}};
  std::unique_ptr<sim::Motion> motion;
  if (c.motion == "pivot") {
    sim::PivotMotionOptions p;
    p.p_tracker_pivot = p_tracker_work;
    p.p_tool_tip = sim::kStylusTip;
    p.axis_tracker = towards_tracker;
    p.duration_s = c.duration_s;
    motion = sim::pivot_motion(p);
    truth["p_tracker_pivot_mm"] = json_xyz(p.p_tracker_pivot);
  } else if (c.motion == "dwell") {
    sim::DwellMotionOptions d;
    d.points_tracker = {p_tracker_work, p_tracker_work + Eigen::Vector3d(60, 0, 10), p_tracker_work + Eigen::Vector3d(0, 50, 5),
                        p_tracker_work + Eigen::Vector3d(45, 45, 20)};
    d.p_tool_tip = sim::kStylusTip;
    d.axis_tracker = towards_tracker;
    d.dwell_s = std::max(0.5, (c.duration_s + d.transit_s) / d.points_tracker.size() - d.transit_s);
    d.seed = c.seed;
    auto m = sim::dwell_motion(d);
    if (!m) return std::unexpected(m.error());
    motion = std::move(*m);
    json points = json::array();
    for (const auto& p : d.points_tracker) points.push_back(json_xyz(p));
    truth["dwell_points_tracker_mm"] = points;
  } else if (c.motion == "trace") {
    sim::TraceMotionOptions t;
    for (int i = 0; i <= 72; ++i) {  // a wavy loop, as when tracing round a surface
      const double a = 2 * std::numbers::pi * i / 72;
      t.path_tracker.push_back(p_tracker_work + Eigen::Vector3d(40 * std::cos(a), 40 * std::sin(a), 5 * std::sin(3 * a)));
    }
    t.normals_tracker.assign(t.path_tracker.size(), towards_tracker);
    t.p_tool_tip = sim::kStylusTip;
    t.speed_mm_s = 2 * std::numbers::pi * 40 / c.duration_s;
    auto m = sim::trace_motion(t);
    if (!m) return std::unexpected(m.error());
    motion = std::move(*m);
  } else if (c.motion == "free") {
    sim::FreeMotionOptions f;
    f.centre.translation() = p_tracker_work;
    f.duration_s = c.duration_s;
    f.seed = c.seed;
    motion = sim::free_motion(f);
  } else {
    return fail(Errc::invalid_argument, fmt::format("--motion '{}' must be pivot, dwell, trace or free", c.motion));
  }
  std::shared_ptr<const sim::Motion> stylus_motion = std::move(motion);
  auto tracker = sim::SimulatedTracker::create(
      {sim::SimulatedTool{FrameId{"Stylus"}, sim::kStylusMarkers, stylus_motion},
       sim::SimulatedTool{FrameId{"Reference"}, sim::kReferenceMarkers, sim::static_motion(T_tracker_reference, c.duration_s)}},
      o);
  if (!tracker) return std::unexpected(tracker.error());
  auto writer = io::SequenceWriter::open(c.out);
  if (!writer) return std::unexpected(writer.error());

  const auto wall_start = std::chrono::steady_clock::now();
  std::size_t frames = 0;
  for (;;) {
    const sim::SimulatedFrame f = tracker->next();
    if (f.t_measured_s > c.duration_s) break;
    if (c.realtime) std::this_thread::sleep_until(wall_start + std::chrono::duration<double>(f.t_emitted_s));
    if (auto ok = writer->append(io::to_sequence_frame(f.measured, f.t_measured_s)); !ok) return std::unexpected(ok.error());
    ++frames;
    if (c.progress) c.progress(f.t_measured_s / c.duration_s);
  }
  if (auto ok = writer->close(); !ok) return std::unexpected(ok.error());
  if (!c.truth.empty()) {
    if (auto ok = write_json_file(c.truth, truth); !ok) return std::unexpected(ok.error());
  }
  return json{{"recording", c.out.string()}, {"frames", frames}, {"duration_s", c.duration_s},
              {"rate_hz", c.rate_hz}, {"motion", c.motion}, {"transforms", {wire_name(FrameId{"Tracker"}, FrameId{"Stylus"}), wire_name(FrameId{"Tracker"}, FrameId{"Reference"})}}};
}


namespace {

/// Tracking frames of the tools (the scene of `ignav track --camera sim`), each with its truth.
Result<json> camera_tool_frames(const CameraImagesOptions& c, const sim::PinholeCamera& camera) {
  auto tools = io::read_tool_definitions(c.tools);
  if (!tools) return std::unexpected(tools.error());
  sim::SimulatedSceneOptions scene;
  if (!c.reference.empty()) scene.reference = c.reference;
  scene.rate_hz = c.rate_hz;
  scene.seed = c.seed;
  scene.render = sim::RenderOptions{.defocus_sigma_px = c.blur_px, .noise_sigma = c.noise, .seed = c.seed};
  auto source = sim::SimulatedCameraSource::create(camera, *tools, scene);
  if (!source) return std::unexpected(source.error());
  if (auto ok = (*source)->open(); !ok) return std::unexpected(ok.error());
  json frames = json::array();
  for (int f = 0; f < c.views; ++f) {
    auto shot = (*source)->grab(std::chrono::milliseconds(0));
    if (!shot) return std::unexpected(shot.error());
    const std::string name = fmt::format("frame_{:04d}.png", f);
    if (!cv::imwrite((c.out / name).string(), shot->value)) return fail(Errc::io, fmt::format("{}: cannot write", (c.out / name).string()));
    json per_tool = json::array();
    for (std::size_t t = 0; t < tools->size(); ++t) {
      const Rigid3& T = (*source)->truth()[t];
      json markers = json::array();
      for (const auto& m : (*tools)[t].markers) {
        // The marker's corners in OpenCV's order (top-left, top-right, bottom-right, bottom-left).
        const double h = m.size_mm / 2;
        json corners = json::array();
        bool visible = true;
        for (const Eigen::Vector3d& p : {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)}) {
          const Eigen::Vector3d q = T * m.T_tool_marker * p;
          const Eigen::Vector2d px = camera.project(q);
          visible = visible && q.z() > 0 && px.x() >= 0 && px.y() >= 0 && px.x() <= camera.width - 1 && px.y() <= camera.height - 1;
          corners.push_back({px.x(), px.y()});
        }
        const Eigen::Vector3d normal = (T * m.T_tool_marker).linear().col(2);
        const Eigen::Vector3d centre = (T * m.T_tool_marker).translation();
        markers.push_back({{"id", m.id}, {"corners_px", corners}, {"in_image", visible}, {"facing_camera", normal.dot(centre) < 0}});
      }
      per_tool.push_back({{"name", (*tools)[t].name}, {"T_camera_tool", to_json_row_major(T.matrix())}, {"markers", markers}});
    }
    frames.push_back({{"image", name}, {"timestamp_s", f / c.rate_hz}, {"tools", per_tool}});
    if (c.progress) c.progress(static_cast<double>(f + 1) / c.views);
  }
  if (auto ok = io::write_camera_intrinsics(c.out / "camera_true.yml", camera.intrinsics()); !ok) return std::unexpected(ok.error());
  const json truth{{"generator", "ignav sim camera --tools"},
                   {"image_size", {camera.width, camera.height}},
                   {"frame", "Camera (OpenCV: x right, y down, z forward), mm"},
                   {"frames", frames}};
  if (auto ok = write_json_file(c.out / "truth.json", truth); !ok) return std::unexpected(ok.error());
  return json{{"folder", c.out.string()}, {"views", frames.size()}, {"truth", (c.out / "truth.json").string()}};
}

}  // namespace

Result<json> simulate_camera_images(const CameraImagesOptions& c) {
  const auto spec = parse_board(c.board);
  if (!spec) return std::unexpected(spec.error());
  const int cols = spec->cols, rows = spec->rows;
  auto size = parse_size(c.size);
  if (!size) return std::unexpected(size.error());
  const auto [width, height] = *size;
  if (c.views < 1 || c.views > 100000) return fail(Errc::invalid_argument, fmt::format("--views {} must be 1..100000", c.views));
  const sim::PinholeCamera camera = sim::PinholeCamera::webcam(width, height, c.fov_deg);
  if (!c.tools.empty()) {
    std::error_code made;
    std::filesystem::create_directories(c.out, made);
    if (made) return fail(Errc::io, fmt::format("{}: cannot create the folder: {}", c.out.string(), made.message()));
    return camera_tool_frames(c, camera);
  }
  auto renderer = sim::CameraRenderer::create(
      camera, sim::RenderOptions{.defocus_sigma_px = c.blur_px, .noise_sigma = c.noise, .seed = c.seed});
  if (!renderer) return std::unexpected(renderer.error());
  auto board = spec->check     ? sim::check_pattern_sheet(tracking::CheckPattern{}, Rigid3::Identity())
               : spec->charuco ? sim::charuco_board_sheet(cols, rows, c.square_mm, spec->marker_mm, spec->dictionary, Rigid3::Identity())
               : spec->circles ? sim::circle_grid_sheet(cols, rows, c.square_mm, spec->asymmetric, Rigid3::Identity())
                               : sim::checkerboard_sheet(cols, rows, c.square_mm, Rigid3::Identity());
  if (!board) return std::unexpected(board.error());
  std::error_code ec;
  std::filesystem::create_directories(c.out, ec);
  if (ec) return fail(Errc::io, fmt::format("{}: cannot create the folder: {}", c.out.string(), ec.message()));

  // Views spread over the whole image at varied tilts, as a calibration protocol asks; a view whose
  // corners leave the image is drawn again.
  std::mt19937 rng(c.seed);
  json views = json::array();
  while (static_cast<int>(views.size()) < c.views) {
    auto view = sim::render_board_view(*renderer, camera, *board, sim::BoardPoseSpread{}, rng);
    if (!view) return std::unexpected(view.error());
    const Rigid3& T_camera_board = view->T_camera_board;
    const sim::RenderedImage& shot = view->shot;
    const std::string name = fmt::format("view_{:02d}.png", views.size());
    if (!cv::imwrite((c.out / name).string(), shot.image)) return fail(Errc::io, fmt::format("{}: cannot write", (c.out / name).string()));
    json corners = json::array();
    for (const auto& p : shot.points) corners.push_back({{"id", p.id}, {"px", {p.pixel.x(), p.pixel.y()}}});
    views.push_back({{"image", name}, {"T_camera_sheet", to_json_row_major(T_camera_board.matrix())}, {"corners", corners}});
    if (c.progress) c.progress(static_cast<double>(views.size()) / c.views);
  }
  if (auto ok = io::write_camera_intrinsics(c.out / "camera_true.yml", camera.intrinsics()); !ok) return std::unexpected(ok.error());
  const json truth{{"generator", "ignav sim camera"},
                   {"board", c.board},
                   {"square_mm", c.square_mm},
                   {"image_size", {width, height}},
                   {"fx", camera.fx},
                   {"fy", camera.fy},
                   {"cx", camera.cx},
                   {"cy", camera.cy},
                   {"distortion", std::vector<double>(camera.distortion.begin(), camera.distortion.end())},
                   {"sheet_frame", "origin at the centre of the printed sheet, x right, y up, z out of the paper"},
                   {"views", views}};
  if (auto ok = write_json_file(c.out / "truth.json", truth); !ok) return std::unexpected(ok.error());
  return json{{"folder", c.out.string()}, {"views", views.size()}, {"truth", (c.out / "truth.json").string()},
              {"fx", camera.fx}, {"fy", camera.fy}, {"cx", camera.cx}, {"cy", camera.cy},
              {"distortion", std::vector<double>(camera.distortion.begin(), camera.distortion.end())}};
}

}  // namespace ignav::tasks
