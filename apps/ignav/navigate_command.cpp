// SPDX-License-Identifier: BSD-3-Clause
// `ignav navigate`: live navigation in the browser. The wiring of a navigation::Session: a tracker
// (simulated, a camera, a replayed recording, or an OpenIGTLink server such as PLUS) feeds one
// thread that hands each frame to the session, records what it returns and streams it out over
// OpenIGTLink; the view loop sends the page the session's state with its own clock; the page's
// commands go to the session (or, in the simulated world, to the world).
#include <atomic>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/demo/demo_script.hpp"
#include "ignav/demo/worlds.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/io/plan_io.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/navigation/session.hpp"
#include "ignav/streaming/igtl_server.hpp"
#include "ignav/streaming/igtl_tracker.hpp"
#include "ignav/streaming/tracking_messages.hpp"
#include "ignav/streaming/viewer_command.hpp"
#include "ignav/tracking/camera_tracker.hpp"
#include "ignav/tracking/replay_tracker.hpp"
#include "ignav/tracking/tracker_view.hpp"
#include "ignav/viewer/content.hpp"
#include "ignav/viewer/protocol.hpp"
#include "viewer.hpp"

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

/// What the tracker is, with what the session needs from it.
struct Source {
  std::unique_ptr<tracking::Tracker> tracker;
  tracking::CameraTracker* camera = nullptr;  ///< the same tracker when it is a camera's: the page's tracker view
  std::optional<sim::WorkingVolume> working_volume;  ///< sim: where the simulated tracker sees, for the page's view of it
  nav::SessionOptions session;
  std::string description;
  std::string registration_source;  ///< where T_image_reference came from
  std::optional<demo::ScriptSetup> script;              ///< --demo: the scripted session calibrates and registers
  std::unique_ptr<demo::WorldControls> controls;        ///< the simulated world: the page's sim.* commands
};

/// The keyboard's tool (the first in the file with hot spots) and its keys.
struct Keyboard {
  io::ToolDefinition tool;
  nav::VirtualKeyboard keys;
};

Result<Keyboard> read_keyboard(const std::filesystem::path& path) {
  auto defs = io::read_tool_definitions(path);
  if (!defs) return std::unexpected(defs.error());
  const auto tool = std::find_if(defs->begin(), defs->end(), [](const io::ToolDefinition& d) { return !d.hotspots.empty(); });
  if (tool == defs->end()) return fail(Errc::invalid_argument, fmt::format("--keyboard {}: no tool in it has hotspots", path.string()));
  std::vector<nav::Hotspot> keys;
  for (const auto& h : tool->hotspots) keys.push_back({h.name, h.action, h.p_tool_mm, h.radius_mm});
  auto kb = nav::VirtualKeyboard::create(std::move(keys));
  if (!kb) return fail(kb.error().code, fmt::format("--keyboard {}: {}", path.string(), kb.error().message));
  return Keyboard{*tool, std::move(*kb)};
}

Source from_world(demo::World w, const std::optional<io::ToolDefinition>& keyboard) {
  Source s;
  s.controls = std::make_unique<demo::WorldControls>(w, keyboard);
  s.tracker = std::move(w.tracker);
  s.camera = w.camera;
  s.working_volume = w.working_volume;
  s.session.pointer = w.setup;
  s.session.tip_known = w.tip_known;
  s.session.registered = w.registered;
  s.session.workflow = w.workflow;
  s.description = std::move(w.description);
  s.registration_source = std::move(w.registration_source);
  s.script = std::move(w.script);
  return s;
}

Result<Source> replay_source(const std::filesystem::path& path, const NavigateArgs& args) {
  auto recording = io::read_sequence(path);
  if (!recording) return std::unexpected(recording.error());
  Source s;
  auto& setup = s.session.pointer;
  // What a navigate recording carries besides the tools: the tip and the registration, as they
  // were last valid (a session learns them as it goes).
  const auto tip_name = wire_name(FrameId{args.pointer}, tip_frame(FrameId{args.pointer}));
  const auto registration_name = wire_name(FrameId{"Image"}, FrameId{args.reference});
  for (auto frame = recording->frames.rbegin(); frame != recording->frames.rend() && !(s.session.tip_known && s.session.registered); ++frame) {
    const auto tip = frame->transforms.find(tip_name);
    const auto reg = frame->transforms.find(registration_name);
    if (!s.session.tip_known && tip != frame->transforms.end() && tip->second.status == ToolStatus::ok) {
      setup.p_pointer_tip = tip->second.T.block<3, 1>(0, 3);
      s.session.tip_known = true;
    }
    if (!s.session.registered && reg != frame->transforms.end() && reg->second.status == ToolStatus::ok) {
      setup.T_image_reference.matrix() = reg->second.T;
      s.registration_source = fmt::format("{} (recorded)", path.filename().string());
      s.session.registered = true;
    }
  }
  // Tools against the tracker (the reference among them), or already relative to the reference.
  const auto names = recording->transform_names();
  const auto has = [&](const std::string& name) { return std::find(names.begin(), names.end(), name) != names.end(); };
  const bool relative = !has(wire_name(FrameId{"Tracker"}, FrameId{args.reference})) && has(wire_name(FrameId{args.reference}, FrameId{args.pointer}));
  tracking::ReplayOptions o;
  o.realtime = true;
  if (relative) {
    o.tracker = FrameId{args.reference};
    setup.reference = FrameId{""};
  }
  auto replay = tracking::ReplayTracker::create(std::move(*recording), o);
  if (!replay) return std::unexpected(replay.error());
  s.tracker = std::move(*replay);
  s.description = fmt::format("replay of {}", path.string());
  return s;
}

Result<Source> igtl_source(const std::string& t, const NavigateArgs& args) {
  const auto colon = t.rfind(':');
  const std::string host = colon > 5 ? t.substr(5, colon - 5) : "127.0.0.1";
  int port = -1;
  try {
    port = std::stoi(t.substr(colon + 1));
  } catch (...) {
  }
  if (colon <= 4 || port <= 0 || port > 65535) return fail(Errc::invalid_argument, fmt::format("--tracker '{}': give igtl:HOST:PORT, e.g. igtl:127.0.0.1:18944", t));
  streaming::igtl::IgtlTrackerOptions o;
  o.host = host;
  o.port = static_cast<std::uint16_t>(port);
  o.frame = FrameId{args.reference};  // PLUS sends StylusToReference
  o.tools = {FrameId{args.pointer}};
  o.validity = std::chrono::milliseconds(args.validity_ms);
  Source s;
  s.tracker = std::make_unique<streaming::igtl::IgtlTracker>(o);
  s.session.pointer.reference = FrameId{""};
  s.description = fmt::format("OpenIGTLink from {}:{} ({})", host, port, wire_name(o.frame, FrameId{args.pointer}));
  return s;
}

Result<Source> camera_source(const std::string& t, const NavigateArgs& args, const std::optional<io::ToolDefinition>& keyboard) {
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
  Source s;
  s.camera = camera->get();
  s.tracker = std::move(*camera);
  s.session.pointer.reference = FrameId{""};  // the camera tracker reports poses relative to the reference
  s.description = fmt::format("camera {}", device);
  return s;
}

Result<Source> make_source(const Volume& ct, const Plan& plan, const NavigateArgs& args, const std::optional<io::ToolDefinition>& keyboard) {
  const std::string& t = args.tracker;
  Result<Source> s = fail(Errc::invalid_argument, fmt::format("--tracker '{}' must be sim, camera[:DEVICE], replay:FILE or igtl:HOST:PORT", t));
  const demo::WorldOptions world{args.pointer, args.reference, keyboard, args.demo, args.sim_rate_hz, args.sim_dropout};
  if (!args.replay.empty() || t.starts_with("replay:")) {
    s = replay_source(args.replay.empty() ? std::filesystem::path(t.substr(7)) : args.replay, args);
  } else if (t == "sim") {
    auto w = demo::optical_world(ct, plan, world);
    if (!w) return std::unexpected(w.error());
    s = from_world(std::move(*w), keyboard);
  } else if (t.starts_with("igtl:")) {
    s = igtl_source(t, args);
  } else if (args.demo && t == "camera:sim") {
    auto w = demo::webcam_world(ct, plan, IGNAV_DEMO_WEBCAM_TOOLS, world);
    if (!w) return std::unexpected(w.error());
    s = from_world(std::move(*w), keyboard);
  } else if (t == "camera" || t.starts_with("camera:")) {
    s = camera_source(t, args, keyboard);
  }
  if (!s) return s;
  auto& setup = s->session.pointer;
  setup.pointer = FrameId{args.pointer};
  if (!setup.reference.name.empty()) setup.reference = FrameId{args.reference};  // empty: poses arrive relative to it
  setup.validity = std::chrono::milliseconds(args.validity_ms);
  if (!args.tip.empty()) {
    auto tip = io::read_tip(args.tip);
    if (!tip) return std::unexpected(tip.error());
    setup.p_pointer_tip = *tip;
    s->session.tip_known = true;
  }
  if (!args.registration.empty()) {
    auto T = io::read_rigid_file(args.registration, "--registration");
    if (!T) return std::unexpected(T.error());
    setup.T_image_reference = *T;
    s->registration_source = args.registration.string();
    s->session.registered = true;
  }
  if (args.max_pivot_rms_mm > 0) s->session.workflow.max_pivot_rms_mm = args.max_pivot_rms_mm;
  if (s->registration_source.empty()) s->registration_source = "none yet: register in the page, or pass --registration";
  return s;
}

/// --demo's defaults, then the checks every run needs.
Result<void> prepare(NavigateArgs& args) {
  if (args.demo) {
    if (args.ct.empty()) args.ct = IGNAV_DEMO_CT;
    if (args.plan.empty()) args.plan = IGNAV_DEMO_PLAN;
    if (args.keyboard.empty()) args.keyboard = IGNAV_DEMO_KEYBOARD;
    if (!args.tracker_given) args.tracker = "camera:sim";
    if ((args.tracker != "sim" && args.tracker != "camera:sim") || !args.replay.empty())
      return fail(Errc::invalid_argument, "--demo runs on the simulated optical tracker (the default) or the simulated webcam (--tracker camera:sim); "
                                          "leave out --replay");
    if (!std::filesystem::exists(args.ct))
      return fail(Errc::not_found, fmt::format("the demo's CT {} is not there: build with tests on (make build extracts it)", args.ct.string()));
  }
  if (args.ct.empty()) return fail(Errc::invalid_argument, "--ct is required (a DICOM folder, NRRD, NIfTI or MHA)");
  if (!(args.state_hz >= 1 && args.state_hz <= 240)) return fail(Errc::invalid_argument, fmt::format("--state-hz {} must be 1 to 240", args.state_hz));
  if (args.igtl_version != 1 && args.igtl_version != 2)
    return fail(Errc::invalid_argument, fmt::format("--igtl-version {} must be 1 or 2", args.igtl_version));
  if (args.igtl_port > 65535) return fail(Errc::invalid_argument, fmt::format("--igtl-port {} must be -1 to 65535", args.igtl_port));
  if (args.validity_ms < 1) return fail(Errc::invalid_argument, fmt::format("--validity-ms {} must be positive", args.validity_ms));
  if (!args.plan.empty() && !std::filesystem::exists(args.plan))
    return fail(Errc::not_found, fmt::format("--plan {}: no such file", args.plan.string()));
  return {};
}

Result<std::unique_ptr<streaming::igtl::Server>> start_igtl(const NavigateArgs& args) {
  if (args.igtl_port < 0) return nullptr;
  streaming::igtl::ServerOptions so;
  so.port = static_cast<std::uint16_t>(args.igtl_port);
  so.bind_address = args.igtl_bind;
  return streaming::igtl::Server::start(so, [quiet = args.common.quiet](const streaming::igtl::ConnectionEvent& e) {
    if (quiet) return;
    if (e.kind == streaming::igtl::ConnectionEvent::Kind::connected) fmt::print(stderr, "OpenIGTLink: {} connected\n", e.peer);
    if (e.kind == streaming::igtl::ConnectionEvent::Kind::closed) fmt::print(stderr, "OpenIGTLink: {} closed: {}\n", e.peer, e.reason);
  });
}

/// A running navigation: what the tracking thread, the view loop and the page's commands share.
struct Live {
  Live(const NavigateArgs& a, Source& s, nav::Session& n) : args(a), source(s), session(n) {}
  const NavigateArgs& args;
  Source& source;
  nav::Session& session;
  std::optional<io::SequenceWriter> writer;
  std::unique_ptr<streaming::igtl::Server> igtl;
  std::optional<tracking::TrackerViewFeed> tracker_view;  ///< the camera's view for the page, a few times a second
  std::shared_ptr<demo::DemoScript> script;
  std::atomic<bool> stop{false};
  std::mutex mutex;  ///< guards the two below
  std::string tracker_error;
  std::size_t recorded = 0;
};

/// The tracking thread: every frame to the session, then to the recording and to OpenIGTLink.
void track(Live& live) {
  tracking::Tracker& tracker = *live.source.tracker;
  while (!live.stop) {
    if (live.source.controls && live.source.controls->frozen()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    auto frame = tracker.next_frame(std::chrono::milliseconds(100));
    if (!frame) {
      if (frame.error().code == Errc::timeout) continue;
      std::lock_guard lock(live.mutex);
      live.tracker_error = frame.error().message;
      return;  // end of stream or a device failure: the view shows it; what was recorded stays
    }
    if (live.source.controls) live.source.controls->apply(*frame);
    const auto out = live.session.on_frame(*frame);
    if (live.writer) {
      const auto ok = live.writer->append(io::to_sequence_frame(out.record, out.t_s));
      std::lock_guard lock(live.mutex);
      if (ok) {
        ++live.recorded;
      } else {
        live.tracker_error = fmt::format("recording stopped: {}", ok.error().message);
        live.writer.reset();
      }
    }
    if (live.igtl) {
      const double wall = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() -
                          std::chrono::duration<double>(Clock::now() - frame->stamp).count();
      const streaming::igtl::TrackingMessageOptions options{.header_version = static_cast<std::uint16_t>(live.args.igtl_version), .wall_time_s = wall};
      if (auto messages = streaming::igtl::tracking_messages(out.stream, options))
        for (auto& m : *messages) live.igtl->broadcast(std::make_shared<const streaming::igtl::Bytes>(std::move(m)));
    }
  }
}

/// The page's command, checked whole before anything acts on it; a refusal goes back to that page.
void on_page_message(Live& live, streaming::web::WebServer* server, const streaming::web::WebEvent& e) {
  namespace web = streaming::web;
  const auto reply_error = [&](std::string_view action, const std::string& text) {
    if (server) server->send(e.client, std::make_shared<const std::string>(viewer::error_message(action, text)));
  };
  const auto command = web::parse_viewer_command(e.text);
  if (!command) {
    if (!live.args.common.quiet) fmt::print(stderr, "viewer: page {} sent a command that was refused: {}\n", e.client, command.error().message);
    return reply_error("", command.error().message);
  }
  if (const auto* w = std::get_if<web::WorkflowCommand>(&*command)) {
    if (auto ok = live.session.command(w->action, w->label); !ok) reply_error(w->action, ok.error().message);
    return;
  }
  auto* world = live.source.controls.get();
  if (!world) return reply_error(web::command_name(*command), "only the simulated world takes this command");
  if (const auto* c = std::get_if<web::SimOccludeCommand>(&*command)) world->occlude(c->duration);
  if (const auto* f = std::get_if<web::SimFreezeCommand>(&*command)) world->freeze(f->duration);
  if (const auto* t = std::get_if<web::SimTouchCommand>(&*command))
    if (auto ok = world->touch(t->hotspot, t->duration); !ok) reply_error("sim.touch", ok.error().message);
}

/// What the page reads once (/api/session).
json session_description(const Live& live, const viewer::ServedVolume& served, const std::optional<Keyboard>& keyboard) {
  const auto& args = live.args;
  const auto& setup = live.source.session.pointer;
  json session = {{"mode", "navigate"},
                  {"ct", served.description},
                  {"plan", viewer::plan_to_json(live.session.plan())},
                  {"tracker", live.source.description},
                  {"simulated", live.source.controls != nullptr},
                  {"pointer", args.pointer},
                  {"reference", setup.reference.name.empty() ? args.reference : setup.reference.name},
                  {"p_pointer_tip_mm", io::json_xyz(setup.p_pointer_tip)},
                  {"demo", live.source.script.has_value()},
                  {"registration", live.source.registration_source},
                  {"validity_ms", args.validity_ms},
                  {"igtl_port", live.igtl ? live.igtl->port() : 0},
                  {"recording", args.record.string()},
                  {"tracker_view", live.source.camera != nullptr}};
  if (const auto& v = live.source.working_volume)
    session["working_volume"] = {{"near_mm", v->near_mm}, {"far_mm", v->far_mm}, {"half_angle_rad", v->half_angle_rad}, {"frame", "Tracker"}};
  if (keyboard) {
    json keys = json::array();
    for (const auto& h : keyboard->tool.hotspots) keys.push_back({{"name", h.name}, {"action", h.action}});
    session["keyboard"] = {{"tool", keyboard->tool.name}, {"hotspots", keys}};
  }
  return session;
}

void print_banner(const Live& live, const std::string& url, std::uint16_t port) {
  const auto& args = live.args;
  const auto igtl_port = live.igtl ? live.igtl->port() : 0;
  if (args.common.json) {
    print_json({{"url", url}, {"port", port}, {"igtl_port", igtl_port}, {"tracker", live.source.description}});
  } else {
    fmt::print("navigation: {}\n  tracker: {}\n  registration: {}\n", url, live.source.description, live.source.registration_source);
    if (live.igtl) {
      const FrameId pointer{args.pointer};
      fmt::print("  OpenIGTLink: {}:{} ({}, {}, ...)\n", args.igtl_bind, igtl_port, wire_name(FrameId{args.reference}, pointer),
                 wire_name(FrameId{"Ras"}, tip_frame(pointer)));
    }
    if (!args.record.empty()) fmt::print("  recording: {}\n", args.record.string());
    fmt::print("Press Ctrl-C to stop.\n");
  }
  std::fflush(stdout);
}

/// Serves the page until Ctrl-C or --exit-after, sending it the session's state at --state-hz.
Result<void> serve(Live& live, const Volume& volume, const viewer::ServedVolume& served, const std::filesystem::path& web_dir,
                   const std::optional<Keyboard>& keyboard) {
  const auto& args = live.args;
  using streaming::web::Request;
  using streaming::web::Response;
  const json session = session_description(live, served, keyboard);
  viewer::SurfaceServer surfaces(volume);
  std::vector<streaming::web::Route> routes;
  routes.push_back({"GET", "/api/session", [&](const Request&) { return Response::json(session.dump()); }});
  routes.push_back({"GET", "/api/volume.nii", [&](const Request&) { return Response::bytes(served.nifti, "application/octet-stream"); }});
  routes.push_back({"GET", "/api/isosurface", [&](const Request& r) { return surfaces.get(r.query); }});
  if (live.tracker_view)
    routes.push_back({"GET", "/api/tracker-view.jpg", [&](const Request&) { return Response::bytes(live.tracker_view->jpeg(), "image/jpeg"); }});
  std::atomic<streaming::web::WebServer*> server_ptr{nullptr};  // set once the server runs
  auto on_event = [&](const streaming::web::WebEvent& e) {
    // A bug in a command's handling must not end the session: it is logged, and the command dropped.
    try {
      log_web_event(e, args.common.quiet);
      if (e.kind == streaming::web::WebEvent::Kind::connected) live.session.begin_script();  // the first page sees it from the start
      if (e.kind == streaming::web::WebEvent::Kind::message) on_page_message(live, server_ptr.load(), e);
    } catch (const std::exception& ex) {
      fmt::print(stderr, "viewer: internal error handling page {}'s message: {}\n", e.client, ex.what());
    }
  };
  auto server = streaming::web::WebServer::start(web_server_options(args.viewer, web_dir), std::move(routes), on_event);
  if (!server) return std::unexpected(server.error());
  server_ptr = server->get();
  const std::string host = args.viewer.bind_address == "0.0.0.0" ? "127.0.0.1" : args.viewer.bind_address;
  print_banner(live, fmt::format("http://{}:{}/", host, (*server)->port()), (*server)->port());

  const auto served_since = Clock::now();
  const auto period = std::chrono::milliseconds(static_cast<int>(std::lround(1000.0 / args.state_hz)));
  run_until_stopped(args.viewer.exit_after_s, period, [&] {
    std::string error;
    {
      std::lock_guard lock(live.mutex);
      error = live.tracker_error;
    }
    const auto now = Clock::now();
    if (now - served_since > std::chrono::duration<double>(args.demo_wait_s)) live.session.begin_script();  // nobody came: start anyway
    const auto state = viewer::state_message(live.session.state(now), tracking::to_string(live.source.tracker->state()), error);
    (*server)->broadcast(std::make_shared<const std::string>(state.dump()));
  });
  (*server)->stop();
  return {};
}

int run_navigate(const NavigateArgs& args_in) {
  NavigateArgs args = args_in;
  const auto fail_with = [](const Error& e) { return report("navigate", e); };
  const auto web_dir = find_web_dir(args.viewer.web_dir);
  if (!web_dir) return fail_with(web_dir.error());
  if (auto ok = prepare(args); !ok) return fail_with(ok.error());
  auto volume = io::read_volume(args.ct);
  if (!volume) return fail_with(volume.error());
  auto plan = args.plan.empty() ? Result<Plan>(Plan{}) : io::read_plan(args.plan);
  if (!plan) return fail_with(plan.error());
  std::optional<Keyboard> keyboard;
  if (!args.keyboard.empty()) {
    auto kb = read_keyboard(args.keyboard);
    if (!kb) return fail_with(kb.error());
    keyboard.emplace(std::move(*kb));
  }
  auto source = make_source(*volume, *plan, args, keyboard ? std::optional(keyboard->tool) : std::nullopt);
  if (!source) return fail_with(source.error());
  auto served_volume = viewer::serve_volume(*volume, args.ct.filename().string(), args.viewer.max_view_voxels);
  if (!served_volume) return fail_with(served_volume.error());
  if (keyboard) source->session.keyboard = nav::KeyboardSetup{FrameId{keyboard->tool.name}, keyboard->keys};
  nav::Session session(*plan, source->session);
  Live live(args, *source, session);
  if (!args.record.empty()) {
    auto w = io::SequenceWriter::open(args.record);
    if (!w) return fail_with(w.error());
    live.writer.emplace(std::move(*w));
  }
  auto igtl = start_igtl(args);
  if (!igtl) return fail_with(igtl.error());
  live.igtl = std::move(*igtl);
  if (source->script) {
    live.script = std::make_shared<demo::DemoScript>(*plan, *source->script, session.workflow());
    session.set_script(live.script);
  }
  if (auto ok = source->tracker->connect(); !ok) return fail_with(ok.error());
  if (auto ok = source->tracker->start_tracking(); !ok) return fail_with(ok.error());
  if (source->camera) {
    live.tracker_view.emplace(source->camera->marker_tracker().tools(), source->camera->marker_tracker().camera());
    source->camera->set_observer([&live](const cv::Mat& image, const tracking::MarkerFrame& frame) { live.tracker_view->observe(image, frame); });
  }
  // The CT's surface, for surface registration: built once in the background.
  std::jthread surface_builder([&volume, workflow = session.workflow(), threshold = args.surface_threshold] {
    auto surface = nav::build_surface_target(*volume, threshold);
    if (surface) workflow->set_surface(std::move(*surface));
    else workflow->set_surface_error(surface.error().message);
  });
  std::thread tracking_thread([&live] { track(live); });
  const auto served = serve(live, *volume, *served_volume, *web_dir, keyboard);
  live.stop = true;
  tracking_thread.join();
  if (!served) return fail_with(served.error());
  if (live.igtl) live.igtl->stop();
  if (live.writer)
    if (auto ok = live.writer->close(); !ok) return fail_with(ok.error());
  if (!args.common.quiet && !args.record.empty()) fmt::print(stderr, "navigate: recorded {} frames to {}\n", live.recorded, args.record.string());
  if (live.script && !args.common.quiet) fmt::print(stderr, "{}\n", live.script->summary());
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
