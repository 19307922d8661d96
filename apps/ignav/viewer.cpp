// SPDX-License-Identifier: BSD-3-Clause
#include "viewer.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"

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

int serve_page(std::string_view command, const ViewerOptions& options, std::vector<streaming::web::Route> routes, const Common& common,
               const nlohmann::json& extra, std::string_view what, std::string_view detail, const std::function<void()>& tick) {
  const auto web_dir = find_web_dir(options.web_dir);
  if (!web_dir) return report(command, web_dir.error());
  const bool quiet = common.quiet;
  auto server = streaming::web::WebServer::start(web_server_options(options, *web_dir), std::move(routes),
                                                 [quiet](const auto& e) { log_web_event(e, quiet); });
  if (!server) return report(command, server.error());
  const std::string url = fmt::format("http://{}:{}/", options.bind_address == "0.0.0.0" ? "127.0.0.1" : options.bind_address, (*server)->port());
  if (common.json) {
    nlohmann::json out{{"url", url}, {"port", (*server)->port()}};
    if (extra.is_object()) out.update(extra);
    print_json(out);
  } else {
    fmt::print("{}: {}  {}\nPress Ctrl-C to stop.\n", what, url, detail);
  }
  std::fflush(stdout);
  run_until_stopped(options.exit_after_s, std::chrono::milliseconds(50), tick);
  (*server)->stop();
  return kOk;
}

}  // namespace ignav::cli
