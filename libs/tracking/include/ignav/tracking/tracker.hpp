// SPDX-License-Identifier: BSD-3-Clause
// One Tracker interface for every source of tool poses: a camera tracker, the simulated tracker,
// replay of a recording, a scripted list for tests. Its lifecycle is explicit and enforced here,
// once, so no device can skip it:
//
//   disconnected --connect()--> connected --start_tracking()--> tracking
//        ^                        ^   ^                             |
//        |                        |   +------stop_tracking()--------+
//        +----disconnect()--------+                                 | device failure, end of stream
//                                 +-------connect()------- fault <--+
//
// A request that does not fit the state returns Errc::device with a message that names the state
// and the call that would fit. A failure of the device (unplugged, end of stream) moves the tracker
// to fault; next_frame() then keeps returning that error at once, never hanging or crashing.
#pragma once

#include <chrono>
#include <optional>
#include <string_view>
#include <vector>

#include "ignav/core/result.hpp"
#include "ignav/core/tracking_frame.hpp"

namespace ignav::tracking {

enum class TrackerState { disconnected, connected, tracking, fault };
[[nodiscard]] std::string_view to_string(TrackerState state) noexcept;

class Tracker {
 public:
  virtual ~Tracker() = default;
  Tracker() = default;
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  /// disconnected or fault -> connected.
  [[nodiscard]] Result<void> connect();
  /// connected -> tracking.
  [[nodiscard]] Result<void> start_tracking();
  /// The next frame, waiting at most `timeout`. Errc::timeout leaves the tracker tracking; any
  /// other failure moves it to fault and is returned again by every later call until connect().
  [[nodiscard]] Result<TrackingFrame> next_frame(std::chrono::milliseconds timeout);
  /// tracking -> connected.
  [[nodiscard]] Result<void> stop_tracking();
  /// Any state -> disconnected.
  void disconnect() noexcept;

  [[nodiscard]] TrackerState state() const { return state_; }
  /// Why the tracker is in fault (nullopt otherwise).
  [[nodiscard]] const std::optional<Error>& fault() const { return fault_; }
  /// The tools this tracker reports, in the order of TrackingFrame::tools.
  [[nodiscard]] virtual std::vector<FrameId> tools() const = 0;

 protected:
  virtual Result<void> do_connect() = 0;
  virtual Result<void> do_start() { return {}; }
  virtual Result<TrackingFrame> do_next(std::chrono::milliseconds timeout) = 0;
  virtual void do_stop() noexcept {}
  virtual void do_disconnect() noexcept {}

 private:
  [[nodiscard]] std::unexpected<Error> wrong_state(std::string_view call, std::string_view needs) const;
  TrackerState state_ = TrackerState::disconnected;
  std::optional<Error> fault_;
};

/// Replays a fixed list of frames; what unit tests use instead of hardware. The end of the list is
/// the end of stream (a fault).
class ScriptedTracker final : public Tracker {
 public:
  ScriptedTracker(std::vector<FrameId> tools, std::vector<TrackingFrame> frames)
      : tools_(std::move(tools)), frames_(std::move(frames)) {}
  [[nodiscard]] std::vector<FrameId> tools() const override { return tools_; }

 protected:
  Result<void> do_connect() override {
    next_ = 0;
    return {};
  }
  Result<TrackingFrame> do_next(std::chrono::milliseconds) override;

 private:
  std::vector<FrameId> tools_;
  std::vector<TrackingFrame> frames_;
  std::size_t next_ = 0;
};

}  // namespace ignav::tracking
