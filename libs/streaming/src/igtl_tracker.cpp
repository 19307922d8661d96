// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/streaming/igtl_tracker.hpp"

#include <condition_variable>
#include <mutex>
#include <optional>

#include <fmt/format.h>

#include "ignav/streaming/tracking_messages.hpp"

namespace ignav::streaming::igtl {

struct IgtlTracker::State {
  std::mutex mutex;
  std::condition_variable cv;
  struct Latest {
    Rigid3 T = Rigid3::Identity();
    ToolStatus status = ToolStatus::missing;
    Clock::time_point received{};
  };
  std::vector<Latest> latest;       ///< per configured tool
  std::uint64_t updates = 0;        ///< poses received so far
  std::uint64_t reported = 0;       ///< updates already returned in a frame
  std::optional<std::string> closed;  ///< why the connection ended
};

IgtlTracker::IgtlTracker(IgtlTrackerOptions options) : options_(std::move(options)) {}
IgtlTracker::~IgtlTracker() { do_disconnect(); }

Result<void> IgtlTracker::do_connect() {
  do_disconnect();
  if (options_.tools.empty()) return fail(Errc::invalid_argument, "an OpenIGTLink tracker needs at least one tool to report");
  auto state = std::make_shared<State>();
  state->latest.resize(options_.tools.size());
  const IgtlTrackerOptions o = options_;
  auto client = Client::connect(o.host, o.port, [state, o](const ConnectionEvent& e) {
    std::lock_guard lock(state->mutex);
    if (e.kind == ConnectionEvent::Kind::closed) {
      state->closed = e.reason;
      state->cv.notify_all();
      return;
    }
    if (e.kind != ConnectionEvent::Kind::message || e.message.header.type != "TRANSFORM") return;
    const auto pose = received_pose(e.message);
    if (!pose || pose->to != o.frame) return;  // another frame's pose, or not a pose name
    for (std::size_t i = 0; i < o.tools.size(); ++i) {
      if (o.tools[i] != pose->from) continue;
      state->latest[i] = {pose->T_to_from, pose->status, Clock::now()};
      ++state->updates;
      state->cv.notify_all();
    }
  }, o.connect_timeout);
  if (!client) return std::unexpected(client.error());
  state_ = std::move(state);
  client_ = std::move(*client);
  return {};
}

Result<TrackingFrame> IgtlTracker::do_next(std::chrono::milliseconds timeout) {
  std::unique_lock lock(state_->mutex);
  const bool fresh = state_->cv.wait_for(lock, timeout, [&] { return state_->updates > state_->reported || state_->closed.has_value(); });
  if (state_->closed && state_->updates == state_->reported) {
    return fail(Errc::device, fmt::format("OpenIGTLink connection to {}:{} ended: {}", options_.host, options_.port, *state_->closed));
  }
  if (!fresh) return fail(Errc::timeout, fmt::format("no pose from {}:{} within {} ms", options_.host, options_.port, timeout.count()));
  state_->reported = state_->updates;
  TrackingFrame frame;
  frame.stamp = Clock::now();
  frame.tracker = options_.frame;
  for (std::size_t i = 0; i < options_.tools.size(); ++i) {
    const auto& l = state_->latest[i];
    ToolPose p;
    p.tool = options_.tools[i];
    const bool current = l.status == ToolStatus::ok && frame.stamp - l.received <= options_.validity;
    p.status = current ? ToolStatus::ok : (l.status == ToolStatus::ok ? ToolStatus::missing : l.status);
    if (current) p.T_tracker_tool = l.T;
    frame.tools.push_back(p);
  }
  return frame;
}

void IgtlTracker::do_disconnect() noexcept {
  if (client_) client_->close();
  client_.reset();
  state_.reset();
}

}  // namespace ignav::streaming::igtl
