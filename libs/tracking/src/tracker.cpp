// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/tracker.hpp"

#include <fmt/format.h>

namespace ignav::tracking {

std::string_view to_string(TrackerState state) noexcept {
  switch (state) {
    case TrackerState::disconnected: return "disconnected";
    case TrackerState::connected: return "connected";
    case TrackerState::tracking: return "tracking";
    case TrackerState::fault: return "in fault";
  }
  return "unknown";
}

std::unexpected<Error> Tracker::wrong_state(std::string_view call, std::string_view needs) const {
  std::string message = fmt::format("{}() needs the tracker {}, but it is {}", call, needs, to_string(state_));
  if (state_ == TrackerState::fault && fault_) message += fmt::format(" ({}); connect() again to recover", fault_->message);
  if (state_ == TrackerState::disconnected) message += "; call connect() first";
  if (state_ == TrackerState::connected && call == "next_frame") message += "; call start_tracking() first";
  return fail(Errc::device, std::move(message));
}

Result<void> Tracker::connect() {
  if (state_ == TrackerState::connected || state_ == TrackerState::tracking) {
    return wrong_state("connect", "disconnected or in fault");
  }
  fault_.reset();
  if (auto ok = do_connect(); !ok) {
    state_ = TrackerState::disconnected;
    return ok;
  }
  state_ = TrackerState::connected;
  return {};
}

Result<void> Tracker::start_tracking() {
  if (state_ != TrackerState::connected) return wrong_state("start_tracking", "connected");
  if (auto ok = do_start(); !ok) {
    fault_ = ok.error();
    state_ = TrackerState::fault;
    return ok;
  }
  state_ = TrackerState::tracking;
  return {};
}

Result<TrackingFrame> Tracker::next_frame(std::chrono::milliseconds timeout) {
  if (state_ == TrackerState::fault && fault_) return std::unexpected(*fault_);
  if (state_ != TrackerState::tracking) return wrong_state("next_frame", "tracking");
  auto frame = do_next(timeout);
  if (!frame && frame.error().code != Errc::timeout) {
    fault_ = frame.error();
    state_ = TrackerState::fault;
  }
  return frame;
}

Result<void> Tracker::stop_tracking() {
  if (state_ != TrackerState::tracking) return wrong_state("stop_tracking", "tracking");
  do_stop();
  state_ = TrackerState::connected;
  return {};
}

void Tracker::disconnect() noexcept {
  if (state_ == TrackerState::tracking) do_stop();
  if (state_ != TrackerState::disconnected) do_disconnect();
  state_ = TrackerState::disconnected;
  fault_.reset();
}

Result<TrackingFrame> ScriptedTracker::do_next(std::chrono::milliseconds) {
  if (next_ == frames_.size()) {
    return fail(Errc::device, fmt::format("end of stream: the script's {} frames have all been played", frames_.size()));
  }
  return frames_[next_++];
}

}  // namespace ignav::tracking
