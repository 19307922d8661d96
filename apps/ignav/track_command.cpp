// SPDX-License-Identifier: BSD-3-Clause
// ignav track: tool poses from a camera (live, video, images) or the simulated webcam.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/sim/simulated_camera_source.hpp"
#include "ignav/streaming/igtl_server.hpp"
#include "ignav/streaming/tracking_messages.hpp"
#include "ignav/tracking/camera_tracker.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

struct TrackCommand {
  std::string camera;
  std::filesystem::path intrinsics;
  std::filesystem::path tools;
  std::string reference;
  std::filesystem::path record;
  long long frames = 0;  // 0: until the stream ends
  bool json_lines = false;
  bool realtime = false;
  std::string size;  // live camera: WIDTHxHEIGHT to ask for (default: the intrinsics' size)
  double fps = 0;    // live camera: frame rate to ask for (0: the camera's default)
  bool filter = false;
  int igtl_port = -1;  // -1: no OpenIGTLink server
  std::string igtl_bind = "127.0.0.1";
  int igtl_version = 2;
  Common common;
};

volatile std::sig_atomic_t g_stop = 0;

}  // namespace

Result<std::unique_ptr<tracking::CameraTracker>> make_camera_tracker(const CameraTrackerArgs& c) {
  auto tools = io::read_tool_definitions(c.tools);
  if (!tools) return std::unexpected(tools.error());
  io::CameraIntrinsics intrinsics;
  if (!c.intrinsics.empty()) {
    auto read = io::read_camera_intrinsics(c.intrinsics);
    if (!read) return std::unexpected(read.error());
    intrinsics = *read;
  } else if (c.camera == "sim") {
    intrinsics = sim::PinholeCamera::webcam().intrinsics();
  } else {
    return fail(Errc::invalid_argument, "--intrinsics is required for a real camera (run ignav calibrate camera first)");
  }
  tracking::MarkerTrackerOptions options;
  if (!c.reference.empty()) options.reference = c.reference;
  if (c.filter) options.filter = tracking::OneEuroOptions{};
  auto marker_tracker = tracking::MarkerTracker::create(*tools, intrinsics, options);
  if (!marker_tracker) return std::unexpected(marker_tracker.error());

  std::unique_ptr<tracking::CameraSource> source;
  if (c.camera == "sim") {
    sim::PinholeCamera camera;
    camera.width = intrinsics.image_width;
    camera.height = intrinsics.image_height;
    camera.fx = intrinsics.K(0, 0);
    camera.fy = intrinsics.K(1, 1);
    camera.cx = intrinsics.K(0, 2);
    camera.cy = intrinsics.K(1, 2);
    for (std::size_t i = 0; i < std::min<std::size_t>(5, intrinsics.distortion.size()); ++i) camera.distortion[i] = intrinsics.distortion[i];
    sim::SimulatedSceneOptions scene;
    if (!c.reference.empty()) scene.reference = c.reference;
    scene.realtime = c.realtime;
    auto s = sim::SimulatedCameraSource::create(camera, *tools, scene);
    if (!s) return std::unexpected(s.error());
    source = std::move(*s);
  } else if (c.camera.find_first_of("*?[") != std::string::npos || std::filesystem::is_directory(c.camera)) {
    source = tracking::image_source(c.camera);
  } else {
    tracking::LiveCameraOptions live{intrinsics.image_width, intrinsics.image_height, c.fps};
    if (!c.size.empty()) {
      auto size = parse_size(c.size);
      if (!size) return std::unexpected(size.error());
      std::tie(live.width, live.height) = *size;
    }
    if (!(c.fps >= 0) || c.fps > 1000) return fail(Errc::invalid_argument, fmt::format("--fps {} must be 0 (default) to 1000", c.fps));
    source = tracking::video_source(c.camera, live);
  }
  return std::make_unique<tracking::CameraTracker>(std::move(source), std::move(*marker_tracker));
}

namespace {

Result<std::unique_ptr<streaming::igtl::Server>> start_igtl(const TrackCommand& c) {
  if (c.igtl_port < 0) return nullptr;
  if (c.igtl_port > 65535 || (c.igtl_version != 1 && c.igtl_version != 2))
    return fail(Errc::invalid_argument, fmt::format("--igtl-port {} must be 0..65535 and --igtl-version 1 or 2", c.igtl_port));
  streaming::igtl::ServerOptions so;
  so.port = static_cast<std::uint16_t>(c.igtl_port);
  so.bind_address = c.igtl_bind;
  auto started = streaming::igtl::Server::start(so, [](const streaming::igtl::ConnectionEvent& e) {
    if (e.kind == streaming::igtl::ConnectionEvent::Kind::connected) fmt::print(stderr, "OpenIGTLink: {} connected\n", e.peer);
    if (e.kind == streaming::igtl::ConnectionEvent::Kind::closed) fmt::print(stderr, "OpenIGTLink: {} closed: {}\n", e.peer, e.reason);
  });
  if (!started) return std::unexpected(started.error());
  fmt::print(stderr, "OpenIGTLink server on {}:{}\n", c.igtl_bind, (*started)->port());
  return std::move(*started);
}

/// One frame as a JSON line: every tool's status, quality and pose, and why a tool seen clearly
/// has no pose (the reference was not seen). Counts the frames each tool was ok or hidden by it.
json frame_line(const TrackCommand& c, tracking::CameraTracker& tracker, const TrackingFrame& f, double t, std::vector<std::size_t>& ok_frames,
                std::vector<std::size_t>& hidden_by_reference) {
  json line{{"timestamp_s", t}, {"tools", json::array()}};
  // The reference's own state this frame: a tool it hides is said to be hidden by it.
  std::optional<ToolStatus> reference_status;
  for (const auto& e : tracker.last()->tools)
    if (!c.reference.empty() && e.tool.name == c.reference) reference_status = e.status;
  if (reference_status) line["reference"] = {{"name", c.reference}, {"status", std::string(to_string(*reference_status))}};
  for (std::size_t i = 0; i < f.tools.size(); ++i) {
    const ToolPose& pose = f.tools[i];
    if (pose.status == ToolStatus::ok && i < ok_frames.size()) ++ok_frames[i];
    // Quality from the per-tool estimate (the reference is not among the reported tools).
    double rms = 0, rival = 0;
    int markers = 0;
    ToolStatus own = pose.status;
    for (const auto& e : tracker.last()->tools) {
      if (e.tool == pose.tool) {
        rms = e.rms_px;
        rival = e.second_rms_px;
        markers = e.markers;
        own = e.status;
      }
    }
    json tool{{"name", pose.tool.name}, {"status", std::string(to_string(pose.status))}, {"rms_px", rms},
              {"rival_rms_px", rival}, {"markers", markers}};
    if (pose.status == ToolStatus::ok) tool["T"] = to_json_row_major(pose.T_tracker_tool.matrix());
    if (pose.status != ToolStatus::ok && own == ToolStatus::ok && reference_status && *reference_status != ToolStatus::ok) {
      // Seen clearly itself; no pose relative to a reference that is not.
      tool["own_status"] = std::string(to_string(own));
      tool["reason"] = fmt::format("the reference {} is {}", c.reference, to_string(*reference_status));
      if (i < hidden_by_reference.size()) ++hidden_by_reference[i];
    }
    line["tools"].push_back(std::move(tool));
  }
  return line;
}

json summary_json(const TrackCommand& c, tracking::CameraTracker& tracker, std::size_t frames, double seconds, const std::string& ended,
                  const std::vector<std::size_t>& ok_frames, const std::vector<std::size_t>& hidden_by_reference) {
  json summary{{"frames", frames}, {"seconds", seconds}, {"rate_hz", seconds > 0 ? frames / seconds : 0.0},
               {"frame", frames ? std::string(tracker.last()->tracking.tracker.name) : std::string()}, {"ended", ended}};
  json per_tool = json::array();
  const auto names = tracker.tools();
  std::size_t k = 0;
  for (const auto& name : names) {
    if (!c.reference.empty() && name.name == c.reference) continue;
    per_tool.push_back({{"name", name.name},
                        {"frames_ok", k < ok_frames.size() ? ok_frames[k] : 0},
                        {"frames_reference_not_ok", k < hidden_by_reference.size() ? hidden_by_reference[k] : 0}});
    ++k;
  }
  summary["tools"] = per_tool;
  return summary;
}

Result<json> run_track(const TrackCommand& c) {
  auto made = make_camera_tracker({c.camera, c.intrinsics, c.tools, c.reference, c.realtime, c.size, c.fps, c.filter});
  if (!made) return std::unexpected(made.error());
  tracking::CameraTracker& tracker = **made;
  if (auto ok = tracker.connect(); !ok) return std::unexpected(ok.error());
  if (auto ok = tracker.start_tracking(); !ok) return std::unexpected(ok.error());

  std::optional<io::SequenceWriter> writer;
  if (!c.record.empty()) {
    auto w = io::SequenceWriter::open(c.record);
    if (!w) return std::unexpected(w.error());
    writer.emplace(std::move(*w));
  }
  // Stream every frame out over OpenIGTLink (PLUS names: StylusToReference, ...).
  auto server = start_igtl(c);
  if (!server) return std::unexpected(server.error());
  std::signal(SIGINT, [](int) { g_stop = 1; });
  std::vector<std::size_t> ok_frames(tracker.tools().size(), 0);
  std::vector<std::size_t> hidden_by_reference(tracker.tools().size(), 0);  // seen, but the reference was not
  std::size_t frames = 0;
  std::optional<Clock::time_point> first;
  std::string ended;
  const auto wall_start = Clock::now();
  while (!g_stop && (c.frames == 0 || static_cast<long long>(frames) < c.frames)) {
    auto frame = tracker.next_frame(std::chrono::milliseconds(1000));
    if (!frame) {
      if (frame.error().code == Errc::timeout) continue;
      ended = frame.error().message;
      break;
    }
    if (!first) first = frame->stamp;
    if (*server) {
      const double wall = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() -
                          std::chrono::duration<double>(Clock::now() - frame->stamp).count();
      auto messages = streaming::igtl::tracking_messages(*frame, {.header_version = static_cast<std::uint16_t>(c.igtl_version), .wall_time_s = wall});
      if (!messages) return std::unexpected(messages.error());
      for (auto& m : *messages) (*server)->broadcast(std::make_shared<const streaming::igtl::Bytes>(std::move(m)));
    }
    const double t = std::chrono::duration<double>(frame->stamp - *first).count();
    if (writer) {
      if (auto ok = writer->append(io::to_sequence_frame(*frame, t)); !ok) return std::unexpected(ok.error());
    }
    const json line = frame_line(c, tracker, *frame, t, ok_frames, hidden_by_reference);
    if (c.json_lines) fmt::print("{}\n", line.dump());
    ++frames;
  }
  if (writer) {
    if (auto ok = writer->close(); !ok) return std::unexpected(ok.error());
  }
  return summary_json(c, tracker, frames, std::chrono::duration<double>(Clock::now() - wall_start).count(), ended, ok_frames, hidden_by_reference);
}

}  // namespace

void add_track_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("track", "track ArUco multi-marker tools with a camera or the simulated webcam");
  auto c = std::make_shared<TrackCommand>();
  cmd->add_option("--camera", c->camera, "INDEX | DEVICE | VIDEO | 'GLOB' | folder | sim")->required();
  cmd->add_option("--intrinsics", c->intrinsics, "camera.yml from ignav calibrate camera (optional with sim)");
  cmd->add_option("--tools", c->tools, "tool definitions (JSON)")->required();
  cmd->add_option("--reference", c->reference, "report poses relative to this tool (dynamic reference frame)");
  cmd->add_option("--record", c->record, "write a PLUS sequence file (.igs.mha) frame by frame");
  cmd->add_option("--frames", c->frames, "stop after N frames (default: until the stream ends or Ctrl-C)")
      ->check(CLI::Range(1LL, std::numeric_limits<long long>::max()));
  cmd->add_flag("--json-lines", c->json_lines, "one JSON object per frame on stdout");
  cmd->add_flag("--realtime", c->realtime, "sim: deliver frames at the camera's rate");
  cmd->add_option("--size", c->size, "live camera: WIDTHxHEIGHT to ask for (default: the size in --intrinsics)");
  cmd->add_option("--fps", c->fps, "live camera: frame rate to ask for (default: the camera's)")->check(finite_range(0, 1000, true));
  cmd->add_flag("--filter", c->filter, "smooth poses with the one-euro filter (adds lag; see docs/benchmarks.md)");
  cmd->add_option("--igtl-port", c->igtl_port, "serve the poses over OpenIGTLink on this port (18944 is the standard; 0: any)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--igtl-bind", c->igtl_bind, "address to serve on (default loopback; 0.0.0.0 for other machines)")->capture_default_str();
  cmd->add_option("--igtl-version", c->igtl_version, "OpenIGTLink header version: 2 (TransformStatus metadata) or 1")->capture_default_str();
  add_common(*cmd, c->common);
  cmd->footer("Examples:\n  ignav track --camera 0 --intrinsics camera.yml --tools tools.json --reference Reference --json-lines\n"
              "  ignav track --camera sim --tools tools.json --reference Reference --frames 100 --record session.igs.mha");
  cmd->callback([c, &exit_code] {
    auto r = run_track(*c);
    if (!r) {
      exit_code = report("track", r.error());
      return;
    }
    if (c->json_lines) return;  // stdout holds only the per-frame lines
    if (c->common.json) {
      print_json(*r);
      return;
    }
    fmt::print("{} frames in {:.2f} s ({:.1f} Hz){}\n", (*r)["frames"].get<std::size_t>(), (*r)["seconds"].get<double>(),
               (*r)["rate_hz"].get<double>(),
               (*r)["ended"].get<std::string>().empty() ? "" : "; " + (*r)["ended"].get<std::string>());
    for (const auto& t : (*r)["tools"]) {
      fmt::print("  {:<20} tracked in {} frames\n", t["name"].get<std::string>(), t["frames_ok"].get<std::size_t>());
    }
  });
}

}  // namespace ignav::cli
