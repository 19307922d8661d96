// SPDX-License-Identifier: BSD-3-Clause
// Tool poses from an OpenIGTLink server (PLUS, or another ignav) behind the Tracker interface.
//
// PLUS sends each pose as its own TRANSFORM message ("StylusToReference"). This tracker keeps the
// latest pose of each configured tool and returns a frame each time new poses arrive; a tool whose
// latest pose is older than the validity window, or was sent as INVALID, is reported missing, never
// with its last pose as if current. A closed connection moves the tracker to fault with the reason.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "ignav/streaming/igtl_server.hpp"
#include "ignav/tracking/tracker.hpp"

namespace ignav::streaming::igtl {

struct IgtlTrackerOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = kDefaultPort;
  FrameId frame{"Reference"};   ///< poses are taken as T_frame_tool: "<Tool>To<frame>"
  std::vector<FrameId> tools;   ///< the tools to report, in order
  std::chrono::milliseconds validity{100};  ///< older poses are not current
  std::chrono::milliseconds connect_timeout{3000};
};

class IgtlTracker final : public tracking::Tracker {
 public:
  explicit IgtlTracker(IgtlTrackerOptions options);
  ~IgtlTracker() override;
  [[nodiscard]] std::vector<FrameId> tools() const override { return options_.tools; }

 protected:
  Result<void> do_connect() override;
  Result<TrackingFrame> do_next(std::chrono::milliseconds timeout) override;
  void do_disconnect() noexcept override;

 private:
  struct State;
  IgtlTrackerOptions options_;
  std::shared_ptr<State> state_;
  std::unique_ptr<Client> client_;
};

}  // namespace ignav::streaming::igtl
