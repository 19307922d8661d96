// SPDX-License-Identifier: BSD-3-Clause
// What `ignav plan` and `ignav navigate` share: where the bundled page lives, the options of the
// viewer's server, and waiting for Ctrl-C or --exit-after.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/streaming/web_server.hpp"

namespace ignav::cli {

struct ViewerOptions {
  std::uint16_t port = 8090;
  std::string bind_address = "127.0.0.1";
  std::filesystem::path web_dir;  ///< empty: IGNAV_WEB_DIR, then <exe>/../share/ignav/web
  double exit_after_s = 0;        ///< 0: serve until Ctrl-C
  std::size_t max_view_voxels = 32u << 20;  ///< the page gets a volume halved in-plane beyond this
  std::vector<std::string> allowed_hosts;    ///< names besides IP addresses and localhost that may reach the page
  std::vector<std::string> allowed_origins;  ///< other sites whose pages may use the server
};

void add_viewer_options(CLI::App& command, ViewerOptions& options);

/// The web server's options from the viewer's: address, port, the page's folder, who may use it.
[[nodiscard]] streaming::web::WebServerOptions web_server_options(const ViewerOptions& options, const std::filesystem::path& web_dir);

/// The folder of the bundled page: the option, else $IGNAV_WEB_DIR, else share/ignav/web beside the
/// executable's bin/ (the build tree and an install both). not_found says how to build it.
[[nodiscard]] Result<std::filesystem::path> find_web_dir(const std::filesystem::path& option);

/// Blocks until Ctrl-C (SIGINT or SIGTERM) or until exit_after_s have passed (when > 0), calling
/// `tick` about every `period` meanwhile.
void run_until_stopped(double exit_after_s, std::chrono::milliseconds period = std::chrono::milliseconds(50),
                       const std::function<void()>& tick = {});

struct Common;

/// Serves a page: the web server started with `routes`, its address printed (with --json one
/// object: url, port and the keys of `extra`; else "<what>: URL" and `detail`), until Ctrl-C or
/// --exit-after; `tick` as run_until_stopped calls it. The exit code.
int serve_page(std::string_view command, const ViewerOptions& options, std::vector<streaming::web::Route> routes, const Common& common,
               const nlohmann::json& extra, std::string_view what, std::string_view detail, const std::function<void()>& tick = {});

/// Logs the server's events that a user should see (a page came or went, a bad request) on stderr.
void log_web_event(const streaming::web::WebEvent& event, bool quiet);

}  // namespace ignav::cli
