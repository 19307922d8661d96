// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/replay_tracker.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "ignav/core/rigid.hpp"
#include "pacing.hpp"

namespace ignav::tracking {

Result<std::unique_ptr<ReplayTracker>> ReplayTracker::create(io::Sequence recording, const ReplayOptions& options) {
  std::vector<FrameId> tools;
  const std::vector<std::string> names = recording.transform_names();
  for (const std::string& name : names) {
    const auto frames = parse_wire_name(name);
    if (frames && frames->to == options.tracker) tools.push_back(frames->from);
  }
  if (tools.empty()) {
    return fail(Errc::invalid_argument,
                fmt::format("the recording has no '<Tool>To{}' transform; it holds: {}", options.tracker.name,
                            names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
  }
  return std::unique_ptr<ReplayTracker>(new ReplayTracker(std::move(recording), options, std::move(tools)));
}

Result<std::unique_ptr<ReplayTracker>> ReplayTracker::open(const std::filesystem::path& path, const ReplayOptions& options) {
  auto recording = io::read_sequence(path);
  if (!recording) return std::unexpected(recording.error());
  auto tracker = create(std::move(*recording), options);
  if (!tracker) return fail(tracker.error(), path.string() + ": ");
  return tracker;
}

ReplayTracker::ReplayTracker(io::Sequence recording, const ReplayOptions& options, std::vector<FrameId> tools)
    : recording_(std::move(recording)), options_(options), tools_(std::move(tools)) {}

Result<void> ReplayTracker::do_connect() {
  next_ = 0;
  start_ = Clock::now();
  return {};
}

Result<TrackingFrame> ReplayTracker::do_next(std::chrono::milliseconds timeout) {
  if (next_ == recording_.frames.size()) {
    return fail(Errc::device, fmt::format("end of stream: all {} frames of the recording have been replayed{}",
                                          recording_.frames.size(), recording_.complete ? "" : " (it was cut short)"));
  }
  const io::SequenceFrame& f = recording_.frames[next_];
  const double t0 = recording_.frames.front().timestamp_s;
  const auto stamp = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(f.timestamp_s - t0));
  if (options_.realtime) {
    if (auto ok = detail::wait_until(stamp, timeout); !ok) return std::unexpected(ok.error());
  }
  ++next_;
  TrackingFrame out;
  out.stamp = stamp;
  out.tracker = options_.tracker;
  for (const FrameId& tool : tools_) {
    ToolPose pose{tool, Rigid3::Identity(), ToolStatus::missing, 0.0};
    const auto it = f.transforms.find(wire_name(options_.tracker, tool));
    if (it != f.transforms.end()) {
      pose.status = it->second.status;
      if (pose.status == ToolStatus::ok) {
        // Recordings cross a process boundary: validate before the pose enters the system.
        auto rigid = to_rigid(it->second.T);
        if (!rigid) {
          pose.status = ToolStatus::invalid;
        } else {
          pose.T_tracker_tool = *rigid;
        }
      }
    }
    out.tools.push_back(pose);
  }
  return out;
}

SimulatedTrackerSource::SimulatedTrackerSource(std::vector<sim::SimulatedTool> tools,
                                               const sim::SimulatedTrackerOptions& tracker,
                                               const SimulatedSourceOptions& options)
    : tool_models_(std::move(tools)), tracker_options_(tracker), options_(options) {}

std::vector<FrameId> SimulatedTrackerSource::tools() const {
  std::vector<FrameId> out;
  for (const auto& t : tool_models_) out.push_back(t.name);
  return out;
}

Result<void> SimulatedTrackerSource::do_connect() {
  start_ = Clock::now();
  auto tracker = sim::SimulatedTracker::create(tool_models_, tracker_options_, start_);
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
    if (auto ok = detail::wait_until(due, timeout); !ok) return std::unexpected(ok.error());
  }
  last_ = std::move(pending_);
  pending_.reset();
  return last_->measured;
}

}  // namespace ignav::tracking
