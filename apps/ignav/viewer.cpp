// SPDX-License-Identifier: BSD-3-Clause
#include "viewer.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstring>
#include <cstdlib>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/imaging/isosurface.hpp"
#include "ignav/io/volume_io.hpp"

namespace ignav::cli {
namespace {

volatile std::sig_atomic_t g_stop_viewer = 0;

std::filesystem::path executable_dir() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

}  // namespace

void add_viewer_options(CLI::App& command, ViewerOptions& options) {
  command.add_option("--port", options.port, "the viewer's HTTP port (0: any free port)")->capture_default_str();
  command.add_option("--bind", options.bind_address,
                     "the address to serve on; 0.0.0.0 serves other machines too, and anyone who reaches the port may read the CT and "
                     "drive the session (docs/security.md)")
      ->capture_default_str();
  command.add_option("--allow-host", options.allowed_hosts,
                     "a host name the page may be reached by, besides IP addresses and localhost (repeat for more)");
  command.add_option("--allow-origin", options.allowed_origins,
                     "another site whose pages may use this server, as http://name:port (repeat for more); refused by default");
  command.add_option("--web-dir", options.web_dir, "the bundled page's folder (default: $IGNAV_WEB_DIR, then share/ignav/web)");
  command.add_option("--exit-after", options.exit_after_s, "stop after this many seconds (for tests; 0: at Ctrl-C)")->check(CLI::NonNegativeNumber);
  command.add_option("--max-view-voxels", options.max_view_voxels, "the most voxels the page gets; a larger CT is halved in-plane for it (the full CT stays with ignav)")->check(finite_range(1, 1e12))->capture_default_str();
}

streaming::web::WebServerOptions web_server_options(const ViewerOptions& options, const std::filesystem::path& web_dir) {
  streaming::web::WebServerOptions out;
  out.bind_address = options.bind_address;
  out.port = options.port;
  out.static_root = web_dir;
  out.allowed_hosts = options.allowed_hosts;
  out.allowed_origins = options.allowed_origins;
  return out;
}

Result<std::filesystem::path> find_web_dir(const std::filesystem::path& option) {
  std::vector<std::filesystem::path> candidates;
  if (!option.empty()) {
    candidates.push_back(option);
  } else {
    if (const char* env = std::getenv("IGNAV_WEB_DIR"); env && *env) candidates.emplace_back(env);
    if (const auto dir = executable_dir(); !dir.empty()) candidates.push_back(dir.parent_path() / "share" / "ignav" / "web");
  }
  std::string tried;
  for (const auto& c : candidates) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(c / "index.html", ec)) return c;
    tried += (tried.empty() ? "" : ", ") + c.string();
  }
  return fail(Errc::not_found, fmt::format("the viewer's page is not built (no index.html in {}): build it with `make build`, which "
                                           "needs node and npm (scripts/install-deps.sh installs them), or pass --web-dir",
                                           tried.empty() ? std::string("any folder") : tried));
}

Volume viewer_volume(const Volume& volume, std::size_t max_voxels) {
  if (volume.voxel_count() <= max_voxels || volume.dimensions[0] < 4 || volume.dimensions[1] < 4) return volume;
  // Halve the in-plane size (2 x 2 means) until it fits: slices keep their positions, voxel
  // centres move to the middle of each pair.
  Volume out = volume;
  while (out.voxel_count() > max_voxels && out.dimensions[0] >= 4 && out.dimensions[1] >= 4) {
    Volume half;
    half.dimensions = {out.dimensions[0] / 2, out.dimensions[1] / 2, out.dimensions[2]};
    half.spacing_mm = {out.spacing_mm.x() * 2, out.spacing_mm.y() * 2, out.spacing_mm.z()};
    half.direction = out.direction;
    half.origin_lps_mm = out.origin_lps_mm + out.direction * Eigen::Vector3d(0.5 * out.spacing_mm.x(), 0.5 * out.spacing_mm.y(), 0);
    half.stored_type = out.stored_type;
    half.voxels.resize(half.voxel_count());
    for (std::size_t k = 0; k < half.dimensions[2]; ++k)
      for (std::size_t j = 0; j < half.dimensions[1]; ++j)
        for (std::size_t i = 0; i < half.dimensions[0]; ++i)
          half.voxels[half.index(i, j, k)] = 0.25f * (out.at(2 * i, 2 * j, k) + out.at(2 * i + 1, 2 * j, k) + out.at(2 * i, 2 * j + 1, k) +
                                                      out.at(2 * i + 1, 2 * j + 1, k));
    out = std::move(half);
  }
  return out;
}

Result<ServedVolume> serve_volume(const Volume& full, const std::string& name, std::size_t max_voxels) {
  const Volume volume = viewer_volume(full, max_voxels);
  auto bytes = io::encode_nifti1(volume);
  if (!bytes) return std::unexpected(bytes.error());
  // A window from the voxels' spread (2nd to 99.8th percentile of a sample), so bone and plastic
  // both show at first sight; the page lets the user change it.
  // Voxels at the very minimum are padding (CT marks outside its field of view so) and are left out.
  const float floor = *std::min_element(volume.voxels.begin(), volume.voxels.end());
  const float ceiling = *std::max_element(volume.voxels.begin(), volume.voxels.end());
  std::vector<float> sample;
  const std::size_t step = std::max<std::size_t>(1, volume.voxels.size() / 200000);
  for (std::size_t i = 0; i < volume.voxels.size(); i += step)
    if (volume.voxels[i] > floor) sample.push_back(volume.voxels[i]);
  if (sample.empty()) sample.push_back(floor);
  std::sort(sample.begin(), sample.end());
  const double low = sample[static_cast<std::size_t>(0.01 * static_cast<double>(sample.size() - 1))];
  double high = sample[static_cast<std::size_t>(0.998 * static_cast<double>(sample.size() - 1))];
  if (high <= low) high = low + 1.0;
  ServedVolume served;
  served.nifti = std::make_shared<const std::string>(std::move(*bytes));
  served.description = {{"name", name},
                        {"url", "/api/volume.nii"},
                        {"dimensions", {volume.dimensions[0], volume.dimensions[1], volume.dimensions[2]}},
                        {"spacing_mm", {volume.spacing_mm.x(), volume.spacing_mm.y(), volume.spacing_mm.z()}},
                        {"origin_lps_mm", {volume.origin_lps_mm.x(), volume.origin_lps_mm.y(), volume.origin_lps_mm.z()}},
                        {"direction", {volume.direction(0, 0), volume.direction(0, 1), volume.direction(0, 2), volume.direction(1, 0),
                                       volume.direction(1, 1), volume.direction(1, 2), volume.direction(2, 0), volume.direction(2, 1),
                                       volume.direction(2, 2)}},
                        {"window", {{"min", low}, {"max", high}}},
                        {"range", {{"min", floor}, {"max", ceiling}}}};
  return served;
}

void run_until_stopped(double exit_after_s, std::chrono::milliseconds period, const std::function<void()>& tick) {
  g_stop_viewer = 0;
  std::signal(SIGINT, [](int) { g_stop_viewer = 1; });
  std::signal(SIGTERM, [](int) { g_stop_viewer = 1; });
  const auto start = std::chrono::steady_clock::now();
  const auto limit = std::chrono::duration<double>(exit_after_s);
  while (!g_stop_viewer) {
    if (exit_after_s > 0 && std::chrono::steady_clock::now() - start >= limit) break;
    std::this_thread::sleep_for(period);
    if (tick) tick();
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

void log_web_event(const streaming::web::WebEvent& event, bool quiet) {
  using Kind = streaming::web::WebEvent::Kind;
  if (quiet && event.kind != Kind::http_error) return;
  switch (event.kind) {
    case Kind::connected: fmt::print(stderr, "viewer: page {} connected from {}\n", event.client, event.peer); break;
    case Kind::closed: fmt::print(stderr, "viewer: page {} left ({})\n", event.client, event.text); break;
    case Kind::http_error: fmt::print(stderr, "viewer: {} from {}\n", event.text, event.peer); break;
    case Kind::message: break;
  }
}

streaming::web::Response SurfaceServer::get(const std::string& query) {
  double threshold = -300;
  const auto at = query.find("threshold=");
  if (at != std::string::npos) {
    const std::string text = query.substr(at + 10, query.find('&', at) == std::string::npos ? std::string::npos : query.find('&', at) - at - 10);
    char* end = nullptr;
    threshold = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(threshold))
      return streaming::web::Response::error(400, fmt::format("threshold '{}' must be a number (HU)", text));
  }
  std::lock_guard lock(mutex_);
  if (!body_ || threshold != threshold_) {
    auto iso = imaging::isosurface(volume_, {.threshold = threshold, .max_voxels = 2'000'000});
    if (!iso) return streaming::web::Response::error(iso.error().code == Errc::not_found ? 404 : 400, iso.error().message);
    const auto& m = iso->mesh;
    std::string body;
    body.resize(8 + 12 * m.points.size() + 12 * m.triangles.size());
    char* out = body.data();
    const auto put = [&out](const auto value) {
      std::memcpy(out, &value, sizeof value);  // x86 and ARM are little-endian, as the page reads it
      out += sizeof value;
    };
    put(static_cast<std::uint32_t>(m.points.size()));
    put(static_cast<std::uint32_t>(m.triangles.size()));
    for (const auto& p : m.points)
      for (int a = 0; a < 3; ++a) put(static_cast<float>(p[a]));
    for (const auto& t : m.triangles)
      for (const auto i : t) put(static_cast<std::uint32_t>(i));
    body_ = std::make_shared<const std::string>(std::move(body));
    threshold_ = threshold;
  }
  return streaming::web::Response::bytes(body_, "application/octet-stream");
}

}  // namespace ignav::cli
