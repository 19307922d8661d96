// SPDX-License-Identifier: BSD-3-Clause
// The simulated optical tracker behind the tracking library's Tracker interface.
#pragma once

#include <chrono>
#include <optional>
#include <vector>

#include "ignav/sim/simulated_tracker.hpp"
#include "ignav/tracking/tracker.hpp"

namespace ignav::sim {

struct SimulatedSourceOptions {
  bool realtime = false;                 ///< wait until each frame is emitted (measurement + latency)
  std::optional<double> end_after_s;     ///< end of stream after this much simulated time
};

/// The simulated optical tracker behind the Tracker interface.
class SimulatedTrackerSource final : public tracking::Tracker {
 public:
  SimulatedTrackerSource(std::vector<SimulatedTool> tools, const SimulatedTrackerOptions& tracker,
                         const SimulatedSourceOptions& options = {});
  [[nodiscard]] std::vector<FrameId> tools() const override;
  /// The ground truth of the last frame returned (for tests and evaluation).
  [[nodiscard]] const std::optional<SimulatedFrame>& last_truth() const { return last_; }

 protected:
  Result<void> do_connect() override;
  Result<TrackingFrame> do_next(std::chrono::milliseconds timeout) override;

 private:
  std::vector<SimulatedTool> tool_models_;
  SimulatedTrackerOptions tracker_options_;
  SimulatedSourceOptions options_;
  std::optional<SimulatedTracker> tracker_;
  std::optional<SimulatedFrame> pending_;
  std::optional<SimulatedFrame> last_;
  Clock::time_point start_{};
};

}  // namespace ignav::sim
