// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/simulated_tracker_source.hpp"

#include <fmt/format.h>

#include "ignav/tracking/pacing.hpp"

namespace ignav::sim {

SimulatedTrackerSource::SimulatedTrackerSource(std::vector<SimulatedTool> tools,
                                               const SimulatedTrackerOptions& tracker,
                                               const SimulatedSourceOptions& options)
    : tool_models_(std::move(tools)), tracker_options_(tracker), options_(options) {}

std::vector<FrameId> SimulatedTrackerSource::tools() const {
  std::vector<FrameId> out;
  for (const auto& t : tool_models_) out.push_back(t.name);
  return out;
}

Result<void> SimulatedTrackerSource::do_connect() {
  start_ = Clock::now();
  auto tracker = SimulatedTracker::create(tool_models_, tracker_options_, start_);
  if (!tracker) return std::unexpected(tracker.error());
  tracker_.emplace(std::move(*tracker));
  pending_.reset();
  last_.reset();
  return {};
}

Result<TrackingFrame> SimulatedTrackerSource::do_next(std::chrono::milliseconds timeout) {
  if (!pending_) pending_ = tracker_->next();
  if (options_.end_after_s && pending_->t_measured_s > *options_.end_after_s) {
    return fail(Errc::device, fmt::format("end of stream: the simulation ended after {} s", *options_.end_after_s));
  }
  if (options_.realtime) {
    const auto due = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(pending_->t_emitted_s));
    if (auto ok = tracking::wait_until(due, timeout); !ok) return std::unexpected(ok.error());
  }
  last_ = std::move(pending_);
  pending_.reset();
  return last_->measured;
}

}  // namespace ignav::sim
