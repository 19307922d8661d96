// SPDX-License-Identifier: BSD-3-Clause
// `ignav navigate`: live navigation in the browser. A tracker (simulated, a camera, a replayed
// recording, or an OpenIGTLink server such as PLUS) feeds one thread that records every frame and
// streams it out over OpenIGTLink; the view loop judges, with its own clock, whether the pointer can
// be shown as current and sends the page its tip in the image, with guidance to the plan.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <numbers>
#include <optional>
#include <thread>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/imaging/isosurface.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/navigation/guidance.hpp"
#include "ignav/navigation/keyboard.hpp"
#include "ignav/navigation/workflow.hpp"
#include "ignav/registration/go_icp.hpp"
#include "ignav/sim/motions.hpp"
#include "ignav/sim/optical_tools.hpp"
#include "ignav/sim/scene.hpp"
#include "ignav/sim/simulated_tracker.hpp"
#include "ignav/sim/simulated_tracker_source.hpp"
#include "ignav/streaming/igtl_server.hpp"
#include "ignav/streaming/igtl_tracker.hpp"
#include "ignav/streaming/tracking_messages.hpp"
#include "ignav/streaming/viewer_command.hpp"
#include "ignav/tracking/camera_tracker.hpp"
#include "ignav/tracking/replay_tracker.hpp"
#include "ignav/tracking/tracker_view.hpp"
#include "demo_session.hpp"
#include "plan.hpp"
#include "session_workflow.hpp"
#include "viewer.hpp"
#include "webcam_demo.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;
namespace nav = navigation;

struct NavigateArgs {
  std::filesystem::path ct;
  std::filesystem::path plan;
  std::string tracker = "sim";
  std::filesystem::path replay;
  std::filesystem::path tools;
  std::filesystem::path intrinsics;
  std::string pointer = "Stylus";
  std::string reference = "Reference";
  std::filesystem::path tip;
  std::filesystem::path registration;
  std::filesystem::path keyboard;
  int validity_ms = 250;
  double state_hz = 60;
  int igtl_port = 18944;  // -1: none
  std::string igtl_bind = "127.0.0.1";
  int igtl_version = 2;
  std::filesystem::path record;
  double sim_dropout = 0.0;
  double sim_rate_hz = 120.0;
  double surface_threshold = -300.0;
  double max_pivot_rms_mm = 0;  // 0: the tracker's default
  double demo_wait_s = 20;       // the demo's session waits this long for a page
  bool demo = false;
  bool tracker_given = false;  ///< --tracker on the command line (the demo's default is the webcam)
  ViewerOptions viewer;
  Common common;
};

/// What the tracker is, with what the navigation needs from it.
struct Source {
  std::unique_ptr<tracking::Tracker> tracker;
  tracking::CameraTracker* camera = nullptr;  ///< the same tracker when it is a camera's: the page's tracker view
  std::optional<sim::WorkingVolume> working_volume;  ///< sim: where the simulated tracker sees, for the page's view of it
  nav::PointerSetup setup;
  std::string description;
  std::string registration_source;  ///< where T_image_reference came from
  bool simulated = false;
  bool tip_known = false;   ///< from --tip, a recording, or the simulation
  bool registered = false;  ///< from --registration, a recording, or the simulation
  std::optional<DemoTimeline> demo;  ///< --demo: the scripted session calibrates and registers
  std::shared_ptr<sim::HeldMotion> demo_gate;
  std::shared_ptr<sim::TouchableMotion> pointer_motion;  ///< sim: the page can send the tip to a hot spot
  Rigid3 T_tracker_keyboard = Rigid3::Identity();   ///< sim: where the virtual keyboard lies
  Eigen::Vector3d truth_tip = sim::kStylusTip;           ///< sim: the pointer's true tip
  json camera_calibration;                          ///< the webcam demo's calibration step
  navigation::WorkflowOptions workflow;             ///< the guided workflows' acceptance, for this tracker
  Rigid3 truth_T_image_reference = Rigid3::Identity();
};

/// The simulated world: the CT's centre 1 m in front of the tracker, its superior side facing it,
/// the reference clamped beside the region of interest, and the pointer touring the targets and
/// fiducials of the plan (or the CT's centre) with hand tremor.
Result<Source> simulated_source(const Volume& ct, const Plan& plan, const NavigateArgs& args, const std::optional<io::ToolDefinition>& keyboard) {
  const Eigen::Vector3d centre = ct.centre_lps_mm();
  const Rigid3 T_tracker_image = sim::volume_facing_device(ct, 1000.0);
  Rigid3 T_image_reference = Rigid3::Identity();
  T_image_reference.translation() = centre + Eigen::Vector3d(-70, -60, 40);
  const Rigid3 T_tracker_reference = T_tracker_image * T_image_reference;

  std::vector<Eigen::Vector3d> stops;
  for (const auto& t : plan.targets) stops.push_back(t.p_lps_mm);
  for (const auto& t : plan.trajectories) stops.push_back(t.target_lps_mm);
  for (const auto& f : plan.fiducials) stops.push_back(f.p_lps_mm);
  if (stops.empty()) stops = {centre, centre + Eigen::Vector3d(20, 0, 0), centre + Eigen::Vector3d(0, 20, 10)};
  sim::DwellMotionOptions d;
  for (const auto& p : stops) d.points_tracker.push_back(T_tracker_image * p);
  d.p_tool_tip = sim::kStylusTip;
  d.axis_tracker = Eigen::Vector3d(0.25, 0.1, -1).normalized();  // leaning a little, handle towards the tracker
  d.dwell_s = 3.0;
  d.transit_s = 2.0;
  auto tour = sim::dwell_motion(d);
  if (!tour) return std::unexpected(tour.error());
  std::shared_ptr<const sim::Motion> pointer_motion = sim::looped(std::shared_ptr<const sim::Motion>(std::move(*tour)));
  std::optional<DemoTimeline> timeline;
  std::shared_ptr<sim::HeldMotion> gate;
  if (args.demo) {
    auto session = demo_motion(plan, T_tracker_image, sim::kStylusTip);
    if (!session) return std::unexpected(session.error());
    pointer_motion = session->motion;
    timeline = session->timeline;
    gate = session->gate;
  }

  auto touchable = std::make_shared<sim::TouchableMotion>(pointer_motion, sim::kStylusTip);
  // The virtual keyboard lies flat beside the phantom, on the side away from the reference.
  Rigid3 T_image_keyboard = Rigid3::Identity();
  T_image_keyboard.translation() = centre + Eigen::Vector3d(90, -60, 40);
  const Rigid3 T_tracker_keyboard = T_tracker_image * T_image_keyboard;
  std::vector<sim::SimulatedTool> tools{{FrameId{args.pointer}, sim::kStylusMarkers, touchable},
                                        {FrameId{args.reference}, sim::kReferenceMarkers, sim::static_motion(T_tracker_reference, 1e9)}};
  if (keyboard) tools.push_back({FrameId{keyboard->name}, sim::kKeyboardMarkers, sim::static_motion(T_tracker_keyboard, 1e9)});

  sim::SimulatedTrackerOptions o;
  o.rate_hz = args.sim_rate_hz;
  o.fle = sim::FleModel{Eigen::Vector3d(0.1, 0.1, 0.25)};
  o.dropout_probability = args.sim_dropout;
  o.working_volume = sim::WorkingVolume{};  // a Polaris-like cone: the page shows it with the tools in it
  Source s;
  s.working_volume = o.working_volume;
  s.tracker = std::make_unique<sim::SimulatedTrackerSource>(std::move(tools), o,
                                                                 sim::SimulatedSourceOptions{.realtime = true, .end_after_s = std::nullopt});
  s.pointer_motion = touchable;
  s.T_tracker_keyboard = T_tracker_keyboard;
  s.setup.p_pointer_tip = sim::kStylusTip;
  s.setup.T_image_reference = T_image_reference;
  s.description = fmt::format("simulated optical tracker ({:g} Hz, FLE 0.1/0.1/0.25 mm)", args.sim_rate_hz);
  s.registration_source = "simulation truth";
  s.simulated = true;
  s.tip_known = true;
  s.registered = true;
  s.truth_T_image_reference = T_image_reference;
  if (timeline) {
    // The scripted session learns the tip and the registration itself; until then, nothing is shown.
    s.setup.p_pointer_tip = Eigen::Vector3d::Zero();
    s.setup.T_image_reference = Rigid3::Identity();
    s.registration_source = "pivot calibration, then paired-point registration on the planned fiducials (scripted session)";
    s.demo = timeline;
    s.demo_gate = gate;
    s.tip_known = false;
    s.registered = false;
  }
  return s;
}

Result<Source> replay_source(const std::filesystem::path& path, const NavigateArgs& args) {
  auto recording = io::read_sequence(path);
  if (!recording) return std::unexpected(recording.error());
  Source s;
  // What a navigate recording carries besides the tools: the tip and the registration, as they
  // were last valid (a session learns them as it goes).
  for (auto frame = recording->frames.rbegin(); frame != recording->frames.rend() && !(s.tip_known && s.registered); ++frame) {
    const auto tip = frame->transforms.find(wire_name(FrameId{args.pointer}, tip_frame(FrameId{args.pointer})));
    const auto reg = frame->transforms.find(wire_name(FrameId{"Image"}, FrameId{args.reference}));
    if (!s.tip_known && tip != frame->transforms.end() && tip->second.status == ToolStatus::ok) {
      s.setup.p_pointer_tip = tip->second.T.block<3, 1>(0, 3);
      s.tip_known = true;
    }
    if (!s.registered && reg != frame->transforms.end() && reg->second.status == ToolStatus::ok) {
      s.setup.T_image_reference.matrix() = reg->second.T;
      s.registration_source = fmt::format("{} (recorded)", path.filename().string());
      s.registered = true;
    }
  }
  // Tools against the tracker (the reference among them), or already relative to the reference.
  const auto names = recording->transform_names();
  const bool relative = std::find(names.begin(), names.end(), wire_name(FrameId{"Tracker"}, FrameId{args.reference})) == names.end() &&
                        std::find(names.begin(), names.end(), wire_name(FrameId{args.reference}, FrameId{args.pointer})) != names.end();
  tracking::ReplayOptions o;
  o.realtime = true;
  if (relative) {
    o.tracker = FrameId{args.reference};
    s.setup.reference = FrameId{""};
  }
  auto replay = tracking::ReplayTracker::create(std::move(*recording), o);
  if (!replay) return std::unexpected(replay.error());
  s.tracker = std::move(*replay);
  s.description = fmt::format("replay of {}", path.string());
  return s;
}

Result<Source> make_source(const Volume& ct, const Plan& plan, const NavigateArgs& args, const std::optional<io::ToolDefinition>& keyboard) {
  const std::string& t = args.tracker;
  Result<Source> s = fail(Errc::invalid_argument, fmt::format("--tracker '{}' must be sim, camera[:DEVICE], replay:FILE or igtl:HOST:PORT", t));
  if (!args.replay.empty() || t.starts_with("replay:")) {
    s = replay_source(args.replay.empty() ? std::filesystem::path(t.substr(7)) : args.replay, args);
  } else if (t == "sim") {
    s = simulated_source(ct, plan, args, keyboard);
  } else if (t.starts_with("igtl:")) {
    const auto colon = t.rfind(':');
    const std::string host = colon > 5 ? t.substr(5, colon - 5) : "127.0.0.1";
    int port = 0;
    try {
      port = std::stoi(t.substr(colon + 1));
    } catch (...) {
      port = -1;
    }
    if (colon <= 4 || port <= 0 || port > 65535) return fail(Errc::invalid_argument, fmt::format("--tracker '{}': give igtl:HOST:PORT, e.g. igtl:127.0.0.1:18944", t));
    streaming::igtl::IgtlTrackerOptions o;
    o.host = host;
    o.port = static_cast<std::uint16_t>(port);
    o.frame = FrameId{args.reference};  // PLUS sends StylusToReference
    o.tools = {FrameId{args.pointer}};
    o.validity = std::chrono::milliseconds(args.validity_ms);
    Source src;
    src.tracker = std::make_unique<streaming::igtl::IgtlTracker>(o);
    src.setup.reference = FrameId{""};
    src.description = fmt::format("OpenIGTLink from {}:{} ({}To{})", host, port, args.pointer, args.reference);
    s = std::move(src);
  } else if (args.demo && t == "camera:sim") {
    auto webcam = make_webcam_demo(ct, plan, IGNAV_DEMO_WEBCAM_TOOLS, keyboard, args.pointer, args.reference);
    if (!webcam) return std::unexpected(webcam.error());
    Source src;
    src.camera = webcam->camera_tracker;
    src.tracker = std::move(webcam->tracker);
    src.setup.reference = FrameId{""};  // poses arrive relative to the reference
    src.description = webcam->description;
    src.registration_source = "pivot calibration, then paired-point registration on the planned fiducials (scripted session)";
    src.simulated = true;
    src.demo = webcam->timeline;
    src.demo_gate = webcam->gate;
    src.pointer_motion = webcam->pointer_motion;
    src.T_tracker_keyboard = webcam->T_camera_keyboard;
    src.truth_T_image_reference = webcam->truth_T_image_reference;
    src.truth_tip = webcam->truth_tip;
    src.camera_calibration = webcam->camera;
    // A webcam's poses are a few times noisier than an optical tracker's: its pivot fit and the
    // touches' spread are judged accordingly.
    src.workflow.max_pivot_rms_mm = 3.0;
    src.workflow.dwell.radius_mm = 3.0;
    src.workflow.max_touch_mismatch_mm = 6.0;
    src.workflow.min_fle_mm = 0.5;  // the webcam demo's FRE of 0.43 mm on 7 touches implies an FLE of about 0.5 mm
    s = std::move(src);
  } else if (t == "camera" || t.starts_with("camera:")) {
    if (args.tools.empty()) return fail(Errc::invalid_argument, "--tracker camera needs --tools (the marker tool definitions)");
    const std::string device = t == "camera" ? "0" : t.substr(7);
    auto camera = make_camera_tracker({device, args.intrinsics, args.tools, args.reference, device == "sim", "", 0, false});
    if (!camera) return std::unexpected(camera.error());
    if (keyboard) {
      const auto tracked = (*camera)->tools();
      if (std::find(tracked.begin(), tracked.end(), FrameId{keyboard->name}) == tracked.end())
        return fail(Errc::invalid_argument, fmt::format("--keyboard's tool '{}' is not in --tools {}: the camera must track it too", keyboard->name,
                                                        args.tools.string()));
    }
    Source src;
    src.camera = camera->get();
    src.tracker = std::move(*camera);
    src.setup.reference = FrameId{""};  // the camera tracker reports poses relative to the reference
    src.description = fmt::format("camera {}", device);
    s = std::move(src);
  }
  if (!s) return s;
  s->setup.pointer = FrameId{args.pointer};
  if (!s->setup.reference.name.empty()) s->setup.reference = FrameId{args.reference};  // empty: poses arrive relative to it
  s->setup.validity = std::chrono::milliseconds(args.validity_ms);
  if (!args.tip.empty()) {
    auto tip = io::read_tip(args.tip);
    if (!tip) return std::unexpected(tip.error());
    s->setup.p_pointer_tip = *tip;
    s->tip_known = true;
  }
  if (!args.registration.empty()) {
    auto T = io::read_rigid_file(args.registration, "--registration");
    if (!T) return std::unexpected(T.error());
    s->setup.T_image_reference = *T;
    s->registration_source = args.registration.string();
    s->registered = true;
  }
  if (args.max_pivot_rms_mm > 0) s->workflow.max_pivot_rms_mm = args.max_pivot_rms_mm;
  if (s->registration_source.empty()) s->registration_source = "none yet: register in the page, or pass --registration";
  return s;
}

/// The page's state: the pointer as it can be shown now, and guidance to every target and path.
json view_state(const nav::PointerView& view, const std::optional<TrackingFrame>& latest, const Plan& plan, std::uint64_t seq,
                tracking::TrackerState tracker_state, const std::string& tracker_error) {
  json s{{"type", "state"}, {"seq", seq}, {"visibility", std::string(nav::to_string(view.visibility))},
         {"age_ms", std::chrono::duration<double, std::milli>(view.age).count()}, {"tracker", std::string(tracking::to_string(tracker_state))}};
  if (!tracker_error.empty()) s["tracker_error"] = tracker_error;
  if (latest) {
    const auto wall = std::chrono::system_clock::now() - std::chrono::duration_cast<std::chrono::system_clock::duration>(Clock::now() - latest->stamp);
    s["frame_wall_ms"] = std::chrono::duration<double, std::milli>(wall.time_since_epoch()).count();
    json tools = json::array();
    for (const auto& t : latest->tools) {
      json tool{{"name", t.tool.name}, {"status", std::string(to_string(t.status))}};
      if (t.status == ToolStatus::ok) tool["p_mm"] = json_xyz(t.T_tracker_tool.translation());  // in frame tools_frame
      tools.push_back(std::move(tool));
    }
    s["tools"] = tools;
    s["tools_frame"] = latest->tracker.name;
  }
  if (view.visibility != nav::Visibility::ok) return s;  // nothing to show as current
  s["tip_lps_mm"] = json_xyz(view.tip_image);
  s["pointing_lps"] = json_xyz(view.pointing_image);
  json targets = json::array();
  for (const auto& t : plan.targets) {
    const auto g = nav::guide_to_point(view.tip_image, t.p_lps_mm);
    targets.push_back({{"label", t.label}, {"distance_mm", g.distance_mm}, {"tip_to_target_lps", json_xyz(g.tip_to_target)}});
  }
  s["targets"] = targets;
  json paths = json::array();
  for (const auto& t : plan.trajectories) {
    const auto g = nav::guide_along(view.tip_image, view.pointing_image, t.entry_lps_mm, t.target_lps_mm);
    paths.push_back({{"label", t.label}, {"distance_mm", g.distance_to_target_mm}, {"depth_mm", g.depth_to_target_mm}, {"lateral_mm", g.lateral_mm},
                     {"angle_deg", g.angle_rad * 180 / std::numbers::pi}, {"tip_to_line_lps", json_xyz(g.tip_to_line)}});
  }
  s["trajectories"] = paths;
  return s;
}

/// The frame as PLUS names it for Slicer: <Pointer>To<Reference>, <Reference>ToTracker,
/// <Pointer>TipTo<Reference>, and the tip in image space as <Pointer>TipToRas (RAS, as Slicer's
/// scene is). A tool that is not seen goes out as INVALID (header v2), never as its last pose.
/// Before the pointer is calibrated and registered only the first two go out.
/// What goes to OpenIGTLink for one frame: the pointer relative to the reference always; its tip
/// once the tip is calibrated (as PLUS streams StylusTipToReference after the pivot calibration);
/// the tip in image space (RAS) once the image is registered too; the reference in the tracker.
Result<std::vector<streaming::igtl::Bytes>> outgoing_messages(const TrackingFrame& frame, const nav::PointerView& view, const nav::PointerSetup& setup,
                                                             bool tip_known, bool registered, std::uint16_t header_version, double wall_time_s) {
  std::vector<streaming::igtl::Bytes> out;
  const streaming::igtl::TrackingMessageOptions options{.header_version = header_version, .wall_time_s = wall_time_s};
  const bool seen = view.visibility == nav::Visibility::ok || view.visibility == nav::Visibility::stale;
  Rigid3 tip_offset = Rigid3::Identity();
  tip_offset.translation() = setup.p_pointer_tip;
  const FrameId reference = setup.reference.name.empty() ? frame.tracker : setup.reference;
  TrackingFrame relative{frame.stamp, reference, {}};
  relative.tools.push_back({setup.pointer, view.T_reference_pointer, seen ? ToolStatus::ok : ToolStatus::missing, 0});
  relative.tools.push_back({tip_frame(setup.pointer), view.T_reference_pointer * tip_offset, seen ? ToolStatus::ok : ToolStatus::missing, 0});
  TrackingFrame image{frame.stamp, FrameId{"Ras"}, {}};
  image.tools.push_back({tip_frame(setup.pointer), T_ras_lps() * view.T_image_pointer * tip_offset, seen ? ToolStatus::ok : ToolStatus::missing, 0});
  TrackingFrame tracker{frame.stamp, frame.tracker, {}};
  for (const auto& t : frame.tools)
    if (t.tool == setup.reference) tracker.tools.push_back(t);
  if (!tip_known) relative.tools.resize(1);            // no tip yet: the pointer's markers alone
  if (!tip_known || !registered) image.tools.clear();  // no image space yet
  for (const TrackingFrame* f : {&relative, &image, &tracker}) {
    if (f->tools.empty()) continue;
    auto m = streaming::igtl::tracking_messages(*f, options);
    if (!m) return std::unexpected(m.error());
    for (auto& b : *m) out.push_back(std::move(b));
  }
  return out;
}

int run_navigate(const NavigateArgs& args_in) {
  NavigateArgs args = args_in;
  const auto web_dir = find_web_dir(args.viewer.web_dir);
  if (!web_dir) return report("navigate", web_dir.error());
  if (args_in.demo) {
    if (args.ct.empty()) args.ct = IGNAV_DEMO_CT;
    if (args.plan.empty()) args.plan = IGNAV_DEMO_PLAN;
    if (args.keyboard.empty()) args.keyboard = IGNAV_DEMO_KEYBOARD;
    if (!args.tracker_given) args.tracker = "camera:sim";
    if ((args.tracker != "sim" && args.tracker != "camera:sim") || !args.replay.empty())
      return report("navigate", {Errc::invalid_argument, "--demo runs on the simulated optical tracker (the default) or the simulated webcam (--tracker camera:sim); "
                                                         "leave out --replay"});
    if (!std::filesystem::exists(args.ct))
      return report("navigate", {Errc::not_found, fmt::format("the demo's CT {} is not there: build with tests on (make build extracts it)", args.ct.string())});
  }
  if (args.ct.empty()) return report("navigate", {Errc::invalid_argument, "--ct is required (a DICOM folder, NRRD, NIfTI or MHA)"});
  if (!(args.state_hz >= 1 && args.state_hz <= 240))
    return report("navigate", {Errc::invalid_argument, fmt::format("--state-hz {} must be 1 to 240", args.state_hz)});
  if (args.igtl_version != 1 && args.igtl_version != 2)
    return report("navigate", {Errc::invalid_argument, fmt::format("--igtl-version {} must be 1 or 2", args.igtl_version)});
  if (args.igtl_port > 65535) return report("navigate", {Errc::invalid_argument, fmt::format("--igtl-port {} must be -1 to 65535", args.igtl_port)});
  if (args.validity_ms < 1) return report("navigate", {Errc::invalid_argument, fmt::format("--validity-ms {} must be positive", args.validity_ms)});
  auto volume = io::read_volume(args.ct);
  if (!volume) return report("navigate", volume.error());
  Plan plan;
  if (!args.plan.empty()) {
    if (!std::filesystem::exists(args.plan)) return report("navigate", {Errc::not_found, fmt::format("--plan {}: no such file", args.plan.string())});
    auto read = read_plan(args.plan);
    if (!read) return report("navigate", read.error());
    plan = std::move(*read);
  }
  std::optional<io::ToolDefinition> keyboard_tool;
  std::optional<nav::VirtualKeyboard> keyboard;
  if (!args.keyboard.empty()) {
    auto defs = io::read_tool_definitions(args.keyboard);
    if (!defs) return report("navigate", defs.error());
    for (const auto& d : *defs)
      if (!d.hotspots.empty() && !keyboard_tool) keyboard_tool = d;
    if (!keyboard_tool) return report("navigate", {Errc::invalid_argument, fmt::format("--keyboard {}: no tool in it has hotspots", args.keyboard.string())});
    std::vector<nav::Hotspot> keys;
    for (const auto& h : keyboard_tool->hotspots) keys.push_back({h.name, h.action, h.p_tool_mm, h.radius_mm});
    auto kb = nav::VirtualKeyboard::create(std::move(keys));
    if (!kb) return report("navigate", {kb.error().code, fmt::format("--keyboard {}: {}", args.keyboard.string(), kb.error().message)});
    keyboard.emplace(std::move(*kb));
  }
  auto source = make_source(*volume, plan, args, keyboard_tool);
  if (!source) return report("navigate", source.error());
  auto served = serve_volume(*volume, args.ct.filename().string(), args.viewer.max_view_voxels);
  if (!served) return report("navigate", served.error());

  std::optional<io::SequenceWriter> writer;
  if (!args.record.empty()) {
    auto w = io::SequenceWriter::open(args.record);
    if (!w) return report("navigate", w.error());
    writer.emplace(std::move(*w));
  }
  std::unique_ptr<streaming::igtl::Server> igtl;
  if (args.igtl_port >= 0) {
    streaming::igtl::ServerOptions so;
    so.port = static_cast<std::uint16_t>(args.igtl_port);
    so.bind_address = args.igtl_bind;
    const bool quiet = args.common.quiet;
    auto started = streaming::igtl::Server::start(so, [quiet](const streaming::igtl::ConnectionEvent& e) {
      if (quiet) return;
      if (e.kind == streaming::igtl::ConnectionEvent::Kind::connected) fmt::print(stderr, "OpenIGTLink: {} connected\n", e.peer);
      if (e.kind == streaming::igtl::ConnectionEvent::Kind::closed) fmt::print(stderr, "OpenIGTLink: {} closed: {}\n", e.peer, e.reason);
    });
    if (!started) return report("navigate", started.error());
    igtl = std::move(*started);
  }

  tracking::Tracker& tracker = *source->tracker;
  if (auto ok = tracker.connect(); !ok) return report("navigate", ok.error());
  if (auto ok = tracker.start_tracking(); !ok) return report("navigate", ok.error());
  auto shared = std::make_shared<SharedSetup>(source->setup, source->tip_known, source->registered);
  navigation::WorkflowCallbacks callbacks;
  callbacks.on_tip = [shared](const Eigen::Vector3d& p) { shared->set_tip(p); };
  callbacks.on_registration = [shared](const std::optional<Rigid3>& T) { shared->set_registration(T); };
  auto workflow = std::make_shared<navigation::Workflow>(
      planned_fiducials(plan), planned_targets(plan), source->tip_known ? std::optional(source->setup.p_pointer_tip) : std::nullopt,
      source->registered ? std::optional(source->setup.T_image_reference) : std::nullopt, source->workflow, callbacks);
  std::shared_ptr<DemoScript> script;
  if (source->demo)
    script = std::make_shared<DemoScript>(plan, *source->demo, source->demo_gate, workflow, source->truth_T_image_reference, source->truth_tip);
  if (script && !source->camera_calibration.is_null()) script->set_camera_calibration(source->camera_calibration);
  // The CT's surface, for surface registration and for the page: built once in the background.
  std::jthread surface_builder([&volume, workflow, threshold = args.surface_threshold] {
    auto iso = imaging::isosurface(*volume, {.threshold = threshold, .max_voxels = 2'000'000});
    if (!iso) return workflow->set_surface_error(fmt::format("the CT's isosurface at {:g} HU: {}", threshold, iso.error().message));
    auto model = registration::SurfaceModel::from_mesh(iso->mesh, 1.0);
    if (!model) return workflow->set_surface_error(fmt::format("the CT's isosurface at {:g} HU: {}", threshold, model.error().message));
    auto field = registration::DistanceField::build(*model);
    if (!field) return workflow->set_surface_error(fmt::format("the distance field of the CT's surface: {}", field.error().message));
    workflow->set_surface({std::make_shared<registration::SurfaceModel>(std::move(*model)), std::make_shared<registration::DistanceField>(std::move(*field))});
  });


  // Shared between the tracking thread, the view loop and the page's commands.
  std::mutex mutex;
  std::optional<TrackingFrame> latest;
  std::string tracker_error;
  std::size_t recorded = 0;
  std::atomic<bool> stop{false};
  std::atomic<std::int64_t> occluded_until_ns{0};  // sim: the pointer's markers covered until then
  std::atomic<std::int64_t> frozen_until_ns{0};    // sim: the tracker stalls until then
  json keyboard_state = json::object();            // the virtual keyboard as the page shows it
  std::uint64_t keyboard_presses = 0;
  const auto first_stamp = std::make_shared<std::optional<Clock::time_point>>();

  // The camera's view for the page, a few times a second: the image with what was found on it.
  std::optional<tracking::TrackerViewFeed> tracker_view;
  if (source->camera) {
    tracker_view.emplace(source->camera->marker_tracker().tools(), source->camera->marker_tracker().camera());
    source->camera->set_observer([&tracker_view](const cv::Mat& image, const tracking::MarkerFrame& frame) { tracker_view->observe(image, frame); });
  }

  std::thread tracking_thread([&] {
    while (!stop) {
      const auto now_ns = Clock::now().time_since_epoch().count();
      if (now_ns < frozen_until_ns) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      auto frame = tracker.next_frame(std::chrono::milliseconds(100));
      if (!frame) {
        if (frame.error().code == Errc::timeout) continue;
        std::lock_guard lock(mutex);
        tracker_error = frame.error().message;
        break;  // end of stream or a device failure: the view shows it; what was recorded stays
      }
      if (Clock::now().time_since_epoch().count() < occluded_until_ns)
        for (auto& t : frame->tools)
          if (t.tool == source->setup.pointer) t.status = ToolStatus::missing;
      if (!*first_stamp) *first_stamp = frame->stamp;
      // The demo's script acts on a frame before the workflow takes it in: a step the script ends
      // at this frame's time (the pivot) must not take in the frame itself, which a loaded
      // machine's late camera may deliver from well into the next part of the motion.
      if (script) script->observe(std::chrono::duration<double>(frame->stamp - **first_stamp).count());
      auto [setup, ready] = shared->get();
      nav::PointerView view = nav::locate_pointer(*frame, frame->stamp, setup);
      workflow->observe(view.visibility == nav::Visibility::ok ? std::optional(view.T_reference_pointer) : std::nullopt, frame->stamp);
      if (keyboard) {
        const ToolPose* panel = nav::find_tool(*frame, FrameId{keyboard_tool->name});
        const ToolPose* pointer = nav::find_tool(*frame, setup.pointer);
        std::optional<Eigen::Vector3d> p;
        if (panel && pointer && panel->status == ToolStatus::ok && pointer->status == ToolStatus::ok && shared->tip_known())
          p = nav::tip_in_panel(panel->T_tracker_tool, pointer->T_tracker_tool, setup.p_pointer_tip);
        const auto fired = keyboard->observe(p, frame->stamp);
        const auto k = keyboard->state();
        std::lock_guard lock(mutex);
        keyboard_state["touching"] = k.touching ? json(keyboard->hotspots()[*k.touching].name) : json(nullptr);
        keyboard_state["progress"] = k.progress;
        if (fired) {
          const auto& key = keyboard->hotspots()[*fired];
          std::string result = "ok";
          if (!key.action.starts_with("view.")) {  // the page's own actions are the page's to do
            if (auto ok = apply_workflow_command(*workflow, key.action); !ok) result = ok.error().message;
          }
          keyboard_state["last"] = {{"name", key.name}, {"action", key.action}, {"seq", ++keyboard_presses}, {"result", result}};
        }
      }
      if (script) {
        std::tie(setup, ready) = shared->get();  // the workflow may have learned the registration just now
        view = nav::locate_pointer(*frame, frame->stamp, setup);
      }
      if (writer) {
        auto f = io::to_sequence_frame(*frame, std::chrono::duration<double>(frame->stamp - **first_stamp).count());
        Eigen::Matrix4d tip = Eigen::Matrix4d::Identity();
        tip.block<3, 1>(0, 3) = setup.p_pointer_tip;
        // INVALID until the session has calibrated the tip and registered (a replay takes the last valid ones).
        const auto status_of = [](bool known) { return known ? ToolStatus::ok : ToolStatus::invalid; };
        f.transforms[wire_name(setup.pointer, tip_frame(setup.pointer))] = {tip, status_of(shared->tip_known())};
        f.transforms[wire_name(FrameId{"Image"}, setup.reference.name.empty() ? frame->tracker : setup.reference)] = {setup.T_image_reference.matrix(),
                                                                                                                 status_of(shared->registered())};
        if (auto ok = writer->append(f); !ok) {
          std::lock_guard lock(mutex);
          tracker_error = fmt::format("recording stopped: {}", ok.error().message);
          writer.reset();
        } else {
          std::lock_guard lock(mutex);
          ++recorded;
        }
      }
      if (igtl) {
        const double wall = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() -
                            std::chrono::duration<double>(Clock::now() - frame->stamp).count();
        if (auto messages = outgoing_messages(*frame, view, setup, ready || shared->tip_known(), ready, static_cast<std::uint16_t>(args.igtl_version), wall))
          for (auto& m : *messages) igtl->broadcast(std::make_shared<const streaming::igtl::Bytes>(std::move(m)));
      }
      std::lock_guard lock(mutex);
      latest = std::move(*frame);
    }
  });

  using streaming::web::Request;
  using streaming::web::Response;
  const json plan_json = plan_to_json(plan);
  json session = {{"mode", "navigate"},
                  {"ct", served->description},
                  {"plan", plan_json},
                  {"tracker", source->description},
                  {"simulated", source->simulated},
                  {"pointer", args.pointer},
                  {"reference", source->setup.reference.name.empty() ? args.reference : source->setup.reference.name},
                  {"p_pointer_tip_mm", json_xyz(source->setup.p_pointer_tip)},
                  {"demo", source->demo.has_value()},
                  {"registration", source->registration_source},
                  {"validity_ms", args.validity_ms},
                  {"igtl_port", igtl ? igtl->port() : 0},
                  {"recording", args.record.string()},
                  {"tracker_view", source->camera != nullptr}};
  if (source->working_volume) {
    session["working_volume"] = {{"near_mm", source->working_volume->near_mm},
                                 {"far_mm", source->working_volume->far_mm},
                                 {"half_angle_rad", source->working_volume->half_angle_rad},
                                 {"frame", "Tracker"}};
  }
  if (keyboard_tool) {
    json keys = json::array();
    for (const auto& h : keyboard_tool->hotspots) keys.push_back({{"name", h.name}, {"action", h.action}});
    session["keyboard"] = {{"tool", keyboard_tool->name}, {"hotspots", keys}};
  }
  std::vector<streaming::web::Route> routes;
  routes.push_back({"GET", "/api/session", [&](const Request&) { return Response::json(session.dump()); }});
  routes.push_back({"GET", "/api/volume.nii", [&](const Request&) { return Response::bytes(served->nifti, "application/octet-stream"); }});
  SurfaceServer surfaces(*volume);
  routes.push_back({"GET", "/api/isosurface", [&](const Request& r) { return surfaces.get(r.query); }});
  if (source->camera)
    routes.push_back({"GET", "/api/tracker-view.jpg", [&](const Request&) { return Response::bytes(tracker_view->jpeg(), "image/jpeg"); }});
  const bool quiet = args.common.quiet;
  const bool simulated = source->simulated;
  std::atomic<streaming::web::WebServer*> server_ptr{nullptr};  // set once the server runs
  auto on_event = [&, quiet, simulated](const streaming::web::WebEvent& e) {
    log_web_event(e, quiet);
    if (script && e.kind == streaming::web::WebEvent::Kind::connected) script->begin();  // the first page sees it from the start
    if (e.kind != streaming::web::WebEvent::Kind::message) return;
    auto* server = server_ptr.load();
    const auto reply_error = [&](std::string_view action, const std::string& text) {
      if (!server) return;
      const json reply{{"type", "error"}, {"action", std::string(action)}, {"text", text}};
      server->send(e.client, std::make_shared<const std::string>(reply.dump(-1, ' ', false, json::error_handler_t::replace)));
    };
    // The page's text is untrusted: checked whole, in one place, before anything acts on it.
    const auto command = streaming::web::parse_viewer_command(e.text);
    if (!command) {
      if (!quiet) fmt::print(stderr, "viewer: page {} sent a command that was refused: {}\n", e.client, command.error().message);
      return reply_error("", command.error().message);
    }
    const auto until = [](std::chrono::duration<double> d) {
      return (Clock::now() + std::chrono::duration_cast<Clock::duration>(d)).time_since_epoch().count();
    };
    const auto only_simulated = [&]() {
      if (!simulated) reply_error(streaming::web::command_name(*command), "only the simulated world takes this command");
      return simulated;
    };
    if (const auto* c = std::get_if<streaming::web::SimOccludeCommand>(&*command)) {
      if (only_simulated()) occluded_until_ns = until(c->duration);
    } else if (const auto* f = std::get_if<streaming::web::SimFreezeCommand>(&*command)) {
      if (only_simulated()) frozen_until_ns = until(f->duration);
    } else if (const auto* t = std::get_if<streaming::web::SimTouchCommand>(&*command)) {
      if (!only_simulated()) return;
      if (!keyboard_tool || !source->pointer_motion) return reply_error("sim.touch", "this session has no virtual keyboard to touch");
      const auto h = std::find_if(keyboard_tool->hotspots.begin(), keyboard_tool->hotspots.end(), [&](const auto& k) { return k.name == t->hotspot; });
      if (h == keyboard_tool->hotspots.end()) return reply_error("sim.touch", fmt::format("the keyboard has no hotspot '{}'", t->hotspot));
      source->pointer_motion->touch(source->T_tracker_keyboard * h->p_tool_mm, t->duration.count());
    } else if (const auto* w = std::get_if<streaming::web::WorkflowCommand>(&*command)) {
      if (auto ok = apply_workflow_command(*workflow, w->action, w->label); !ok) reply_error(w->action, ok.error().message);
    }
  };
  // A bug in a command's handling must not end the session: it is logged, and the command dropped.
  auto on_event_guarded = [&](const streaming::web::WebEvent& e) {
    try {
      on_event(e);
    } catch (const std::exception& ex) {
      fmt::print(stderr, "viewer: internal error handling page {}'s message: {}\n", e.client, ex.what());
    }
  };
  auto server = streaming::web::WebServer::start(web_server_options(args.viewer, *web_dir), std::move(routes), on_event_guarded);
  if (!server) {
    stop = true;
    tracking_thread.join();
    return report("navigate", server.error());
  }
  server_ptr = server->get();
  const std::string host = args.viewer.bind_address == "0.0.0.0" ? "127.0.0.1" : args.viewer.bind_address;
  const std::string url = fmt::format("http://{}:{}/", host, (*server)->port());
  if (args.common.json) {
    print_json({{"url", url}, {"port", (*server)->port()}, {"igtl_port", igtl ? igtl->port() : 0}, {"tracker", source->description}});
  } else {
    fmt::print("navigation: {}\n  tracker: {}\n  registration: {}\n", url, source->description, source->registration_source);
    if (igtl) fmt::print("  OpenIGTLink: {}:{} ({}To{}, {}TipToRas, ...)\n", args.igtl_bind, igtl->port(), args.pointer, args.reference, args.pointer);
    if (!args.record.empty()) fmt::print("  recording: {}\n", args.record.string());
    fmt::print("Press Ctrl-C to stop.\n");
  }
  std::fflush(stdout);

  std::uint64_t seq = 0;
  const auto served_since = Clock::now();
  const auto period = std::chrono::milliseconds(static_cast<int>(std::lround(1000.0 / args.state_hz)));
  run_until_stopped(args.viewer.exit_after_s, period, [&] {
    std::optional<TrackingFrame> frame;
    std::string error;
    {
      std::lock_guard lock(mutex);
      frame = latest;
      error = tracker_error;
    }
    const auto [setup, ready] = shared->get();
    const auto view = nav::locate_pointer(frame, Clock::now(), setup);
    json state = view_state(view, frame, plan, ++seq, tracker.state(), error);
    if (!ready && view.visibility == nav::Visibility::ok) {
      state["visibility"] = "unregistered";  // seen, but not yet calibrated and registered: nothing to show
      for (const char* key : {"tip_lps_mm", "pointing_lps", "targets", "trajectories"}) state.erase(key);
    }
    state["workflow"] = workflow_json(workflow->status());
    if (keyboard) {
      std::lock_guard lock(mutex);
      state["keyboard"] = keyboard_state;
    }
    if (script) {
      if (Clock::now() - served_since > std::chrono::duration<double>(args.demo_wait_s)) script->begin();  // nobody came: start anyway
      state["session"] = script->status();
    }
    (*server)->broadcast(std::make_shared<const std::string>(state.dump()));
  });
  stop = true;
  tracking_thread.join();
  (*server)->stop();
  if (igtl) igtl->stop();
  if (writer) {
    if (auto ok = writer->close(); !ok) return report("navigate", ok.error());
  }
  if (!args.common.quiet && !args.record.empty()) fmt::print(stderr, "navigate: recorded {} frames to {}\n", recorded, args.record.string());
  if (script && !args.common.quiet) fmt::print(stderr, "{}\n", script->summary());
  return kOk;
}

}  // namespace

void add_navigate_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<NavigateArgs>();
  auto* cmd = app.add_subcommand("navigate", "navigate in the browser: the pointer's tip on three planes and in 3D, with guidance to the plan");
  cmd->add_option("--ct", a->ct, "the CT: a DICOM folder, NRRD, NIfTI or MHA");
  cmd->add_option("--plan", a->plan, "the plan (.mrk.json from ignav plan): fiducials, targets, trajectories");
  cmd->add_option("--tracker", a->tracker, "sim | camera[:DEVICE|:sim] | replay:FILE | igtl:HOST:PORT (PLUS, another ignav)")->capture_default_str();
  cmd->add_option("--replay", a->replay, "watch a recorded session again (same as --tracker replay:FILE)");
  cmd->add_option("--tools", a->tools, "marker tool definitions (JSON), for --tracker camera");
  cmd->add_option("--intrinsics", a->intrinsics, "camera.yml from ignav calibrate camera, for --tracker camera");
  cmd->add_option("--pointer", a->pointer, "the pointer tool's name")->capture_default_str();
  cmd->add_option("--reference", a->reference, "the reference tool's name (the dynamic reference frame)")->capture_default_str();
  cmd->add_option("--tip", a->tip, "the pointer's tip: a 4x4 StylusTipToStylus file, or the JSON of ignav calibrate pivot");
  cmd->add_option("--registration", a->registration, "T_image_reference (ReferenceToImage, LPS), a 4x4 file from ignav register");
  cmd->add_option("--keyboard", a->keyboard, "a virtual keyboard: a tool file whose tool has hotspots (rest the tip on one to press it); "
                                             "data/demo/keyboard.json is a printable one");
  cmd->add_option("--validity-ms", a->validity_ms, "poses older than this are shown as stale, never as current")->check(finite_range(0, 60000, true))->capture_default_str();
  cmd->add_option("--state-hz", a->state_hz, "how often the page gets the pointer's state")->check(finite_range(0, 1000, true))->capture_default_str();
  cmd->add_option("--igtl-port", a->igtl_port, "stream to 3D Slicer over OpenIGTLink on this port (-1: off, 0: any)")
      ->check(CLI::Range(-1, 65535))
      ->capture_default_str();
  cmd->add_option("--igtl-bind", a->igtl_bind, "the address to stream on (0.0.0.0 for other machines)")->capture_default_str();
  cmd->add_option("--igtl-version", a->igtl_version, "OpenIGTLink header version: 2 (TransformStatus metadata) or 1")->capture_default_str();
  cmd->add_option("--record", a->record, "record the session as a PLUS sequence file (.igs.mha), frame by frame");
  cmd->add_option("--sim-dropout", a->sim_dropout, "sim: the chance per frame that a tool's markers drop out")->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--demo", a->demo, "the demo: the LEGO phantom's CT and plan, a simulated webcam watching a printed-marker pointer and "
                                   "reference (--tracker sim: a simulated optical tracker instead), and a scripted session that calibrates "
                                   "the camera, pivot-calibrates the pointer, registers on the fiducials, checks the accuracy and tours the targets");
  cmd->add_option("--max-pivot-rms-mm", a->max_pivot_rms_mm, "refuse a pivot calibration whose RMS is above this (default: 2 mm, 3 mm for a webcam)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--surface-threshold", a->surface_threshold, "the CT value (HU) of the surface that surface registration traces")
      ->capture_default_str();
  cmd->add_option("--demo-wait-s", a->demo_wait_s, "the demo's session starts when the first page opens, or after this many seconds")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--sim-rate-hz", a->sim_rate_hz, "sim: the tracker's frame rate")->check(CLI::Range(1.0, 1000.0))->capture_default_str();
  add_viewer_options(*cmd, a->viewer);
  add_common(*cmd, a->common);
  cmd->callback([a, cmd, &exit_code] {
    a->tracker_given = cmd->get_option("--tracker")->count() > 0;
    exit_code = run_navigate(*a);
  });
}

}  // namespace ignav::cli
